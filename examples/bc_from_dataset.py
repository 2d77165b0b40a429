"""Offline RL's first step: record `lqr` as a Minari dataset, fit a policy to it offline (behaviour
cloning by least squares), and score the clone on cars the dataset never saw.

    python bc_from_dataset.py                       # 64 episodes; HALFCAR_GYM_SMOKE=1: 4
    halfcar-gym dataset --policy lqr --episodes 64 --observe state --road-history 32 --out minari

`lqr` is linear in the plant state and the front road over the wheelbase, which the observation
`observe="state"` with 32 road-history points holds (normalised), so a linear policy on it can
imitate `lqr` closely; the clone is then as good as the dataset lets it be.
"""

import os

import gymnasium as gym
import minari
import numpy as np

from halfcar_gym import datasets
from halfcar_gym.policies import ReferencePolicy

SMOKE = os.environ.get("HALFCAR_GYM_SMOKE") == "1"
EPISODES = 4 if SMOKE else 64
ENV_KW = {"observe": "state", "road_history": 32}

# 1. Record: one episode per car (500 steps of 10 ms), road seeds 0..EPISODES-1.
ds = datasets.record("lqr", episodes=EPISODES, out="minari", env_kwargs=ENV_KW)
os.environ["MINARI_DATASETS_PATH"] = os.path.abspath("minari")
ds = minari.load_dataset(ds.spec.dataset_id)  # as anyone would, from disk
print(f"dataset {ds.spec.dataset_id}: {ds.total_episodes} episodes, {ds.total_steps} steps")

# 2. Fit offline: least squares from the observation (and a constant) to the action.
obs = np.concatenate([ep.observations[:-1] for ep in ds.iterate_episodes()])
act = np.concatenate([ep.actions for ep in ds.iterate_episodes()])
x = np.hstack([obs, np.ones((len(obs), 1))])
w, *_ = np.linalg.lstsq(x, act, rcond=None)
print(f"fit: {len(obs)} samples, RMS error {np.sqrt(np.mean((x @ w - act) ** 2)) * 3000:.0f} N")


class Clone:
    """The fitted linear policy, SB3-style."""

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        o = np.atleast_2d(observation)
        return np.clip(np.hstack([o, np.ones((len(o), 1))]) @ w, -1, 1).astype(np.float32), state


# 3. Score on held-out cars (seeds 880000+), beside passive and lqr on the same cars.
cars = 4 if SMOKE else 16
returns = {}
for label in ("passive", "lqr", "clone"):
    env = gym.make_vec(
        "halfcar_gym/HalfCarBench-v0", num_envs=cars, vectorization_mode="vector_entry_point", **ENV_KW
    )
    o, _ = env.reset(seed=[880_000 + i for i in range(cars)])
    policy = Clone() if label == "clone" else ReferencePolicy(env, label)
    total = np.zeros(cars)
    for _ in range(500):
        a, _ = policy.predict(o)
        o, r, *_ = env.step(a)
        total += r
    returns[label] = total
    env.close()
# The score: 0 = passive, 100 = lqr, on these cars (the dataset's own ref_min_score and
# ref_max_score, for minari.get_normalized_score, are passive and lqr on its recording cars).
low, high = returns["passive"].mean(), returns["lqr"].mean()
for label, r in returns.items():
    score = 100 * (r.mean() - low) / (high - low)
    print(f"{label}: cost / lqr {np.mean(r / returns['lqr']):.3f}, score {score:.1f}")
recorded = np.array([ep.rewards.sum() for ep in ds.iterate_episodes()])
own = 100 * float(np.mean(minari.get_normalized_score(ds, recorded)))
print(f"the recording's own normalised score: {own:.1f}")
