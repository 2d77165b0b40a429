"""Record a video of a shipped agent driving the half car, with Gymnasium's RecordVideo.

pip install 'halfcar-gym[rl,video]'
python record_video.py                     # videos/halfcar-episode-0.mp4, 5 s of driving
HALFCAR_GYM_SMOKE=1 python record_video.py # 0.5 s
"""

import os

import gymnasium as gym
from gymnasium.wrappers import RecordVideo

import halfcar_gym as hg

SMOKE = os.environ.get("HALFCAR_GYM_SMOKE") == "1"
STEPS = 50 if SMOKE else 500

agent = hg.agents.load("ppo-force-road-curriculum")
# The env the agent was trained on (random faults at full severity), as a single env that draws.
env = gym.make(agent.env_id, render_mode="rgb_array", **agent.env_kwargs)
env = RecordVideo(env, "videos", name_prefix="halfcar", episode_trigger=lambda episode: episode == 0)
obs, info = env.reset(seed=3)
for _ in range(STEPS):
    action, _ = agent.predict(obs)
    obs, reward, terminated, truncated, info = env.step(action)
    if terminated or truncated:
        break
env.close()  # writes the file
print(
    "fault:",
    hg.FAULT_KIND_NAMES[int(info["fault_kind"][0])],
    "front,",
    hg.FAULT_KIND_NAMES[int(info["fault_kind"][1])],
    "rear; wrote",
    sorted(os.listdir("videos")),
)
