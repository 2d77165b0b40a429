# The fast preset (halfcar-gym train --preset fast; halfcar_gym.presets): ARS with a linear policy on
# lqr's information (the state and 32 front-road points), every candidate on its own cars and each
# direction's two candidates on the same roads (halfcar_gym.ars.VectorARS), RL Zoo format:
#   python -m rl_zoo3.train --algo ars --env halfcar_gym/HalfCarBench-v0 --gym-packages halfcar_gym \
#       -conf "$(halfcar-gym hyperparams)/ars_fast.yml" \
#       --env-kwargs road_history:32 action_scale:0.25 max_episode_steps:200
# (RL Zoo runs sb3-contrib's ARS, which evaluates the candidates one after another: slower).
# Chosen by measurement (docs/performance.md, "Time to a good agent"): 64 directions, the best 32
# kept, 2 s episodes (max_episode_steps 200 in the preset's env settings), one car per candidate.
halfcar_gym/HalfCarBench-v0:
  n_timesteps: !!float 2e6
  policy: 'LinearPolicy'
  n_envs: 128
  normalize: "{'norm_obs': True, 'norm_reward': False}"
  n_delta: 64
  n_top: 32
  learning_rate: 0.02
  delta_std: 0.03
  zero_policy: true
