# The fast-sensors preset (halfcar-gym train --preset fast-sensors; halfcar_gym.presets): the fast
# preset's ARS on the sensors and their last 15 frames (lqg's information), RL Zoo format:
#   python -m rl_zoo3.train --algo ars --env halfcar_gym/HalfCarBench-v0 --gym-packages halfcar_gym \
#       -conf "$(halfcar-gym hyperparams)/ars_fast_sensors.yml" \
#       --env-kwargs observe:"'sensors'" history:15 action_scale:0.25 max_episode_steps:200
# Chosen by measurement (docs/performance.md, "Time to a good agent"): as the fast preset, with
# six times smaller exploration (delta_std 0.005): the 384 weights on 16 frames of 12 sensors, many of them nearly
# repeated, do not tolerate the fast preset's 0.03 (1.09 x lqg where 0.005 reaches 1.01).
halfcar_gym/HalfCarBench-v0:
  n_timesteps: !!float 4e6
  policy: 'LinearPolicy'
  n_envs: 128
  normalize: "{'norm_obs': True, 'norm_reward': False}"
  n_delta: 64
  n_top: 32
  learning_rate: 0.02
  delta_std: 0.005
  zero_policy: true
