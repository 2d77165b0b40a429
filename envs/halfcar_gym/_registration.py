"""Registers the halfcar_gym environments with Gymnasium when :mod:`halfcar_gym` is imported.

* ``halfcar_gym/HalfCar-v0``: the env with its keyword defaults (force mode, control every 10 ms,
  1000-step episodes).
* ``halfcar_gym/HalfCarBench-v0`` and ``halfcar_gym/HalfCarGainBench-v0``: the benchmark setting
  in force and gain mode, :data:`BENCHMARK_KWARGS` (control every 10 ms, 5 s episodes, balanced
  reward); docs/api.md says why.
* ``halfcar_gym/HalfCarRoughBench-v0``: the benchmark setting (force mode) on the rough-road
  tier's training roads, :data:`ROUGH_CLASSES` at :data:`ROUGH_SPEED_KMH`, class and speed drawn
  per car and episode (a :class:`~halfcar_gym.DomainRandomisation` of the road only).
"""

import gymnasium

from ._core import DomainRandomisation

ENV_ID = "halfcar_gym/HalfCar-v0"
BENCHMARK_ENV_ID = "halfcar_gym/HalfCarBench-v0"
BENCHMARK_GAIN_ENV_ID = "halfcar_gym/HalfCarGainBench-v0"
ROUGH_ENV_ID = "halfcar_gym/HalfCarRoughBench-v0"

#: ISO 8608 classes the rough tier trains on: its own C-E and the nominal B (an agent for the
#: rough tier must not trade the nominal road away).
ROUGH_CLASSES = ("B", "C", "D", "E")
#: Speed range of the rough tier, km/h (the ``rough-roads`` suite's speeds).
ROUGH_SPEED_KMH = (40.0, 120.0)

#: Reward weights of the benchmark: each term normalised by the passive car's RMS on ISO 8608
#: class B at 60 km/h (body 0.62 m/s², pitch 0.25 rad/s², deflection 5 mm, tire load 830 N), then
#: weighted 0.3 body, 0.2 pitch, 0.1 per deflection, 0.15 per tire load (the GA/PSO tuning
#: objective's weights), so the passive car costs about 1 per step and comfort cannot be bought
#: with road holding. docs/api.md, "Benchmark env", gives the measurements behind the choice.
BENCHMARK_REWARD_WEIGHTS = {
    "body_acc": 0.78,
    "pitch_acc": 3.2,
    "deflection": 40.0,
    "tire_load": 2.57,
    "effort": 0.01,
}

#: The benchmark's main setting: control every 10 ms (under this reward the full-state LQR is as
#: good at 10 ms as at 2 ms, 0.852 vs 0.849 × passive, and PPO learns at 10 ms but not at 2 ms),
#: 5 s episodes of 500 control periods, the balanced reward above, and no termination at the bump
#: stop (beyond the travel limit the deflection term costs ≥ 40 per step, ×40 the passive car's
#: whole cost, and an evaluation run reports travel hits).
BENCHMARK_KWARGS = {
    "control_period": 0.01,
    "max_episode_steps": 500,
    "reward_weights": BENCHMARK_REWARD_WEIGHTS,
    "terminate_on_travel": False,
}


def rough_road_sampler() -> DomainRandomisation:
    """The rough tier's training roads: class uniform on :data:`ROUGH_CLASSES`, speed uniform on
    :data:`ROUGH_SPEED_KMH`, per car and episode; the car's parameters unchanged."""
    low, high = ROUGH_SPEED_KMH
    return DomainRandomisation(list(ROUGH_CLASSES), (low / 3.6, high / 3.6))


_ENTRY = "halfcar_gym.envs.half_car:HalfCarEnv"
_VECTOR_ENTRY = "halfcar_gym.envs.vector:HalfCarVectorEnv"

# No max_episode_steps here: the environment truncates itself (kwarg max_episode_steps), so
# make() adds no TimeLimit wrapper; make(..., max_episode_steps=n) still adds one, and the env
# then takes n over as its own limit (HalfCarEnv.spec). No OrderEnforcing wrapper either
# (order_enforce=False): the env raises ResetNeeded itself, and its "has reset" flag is in its
# snapshots, so that unwrapped.set_state into a fresh make() env can step at once.
for _id, _kwargs in (
    (ENV_ID, {}),
    (BENCHMARK_ENV_ID, {**BENCHMARK_KWARGS, "action_mode": "force"}),
    (BENCHMARK_GAIN_ENV_ID, {**BENCHMARK_KWARGS, "action_mode": "gain"}),
    (ROUGH_ENV_ID, {**BENCHMARK_KWARGS, "action_mode": "force", "randomisation": rough_road_sampler()}),
):
    if _id not in gymnasium.registry:
        gymnasium.register(
            _id, entry_point=_ENTRY, vector_entry_point=_VECTOR_ENTRY, kwargs=_kwargs, order_enforce=False
        )
