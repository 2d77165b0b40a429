# RL Zoo format. halfcar-gym hyperparams --algo ars prints this file's path. halfcar-gym train --algo
# ars runs halfcar_gym.ars.VectorARS: sb3-contrib's ARS with every candidate on its own cars in one
# rollout and each direction's two candidates on the same roads, so n_envs is a multiple of
# 2 x n_delta (each candidate drives n_envs / (2 n_delta) cars for one episode per iteration).
# RL Zoo's `--algo ars` reads the same file and runs sb3-contrib's ARS, which evaluates the
# candidates one after another (the same algorithm, slower per step).
# A linear policy on normalised observations (ARS V2), from zero (passive); the settings were
# measured on the state and 32 front-road points (docs/performance.md, "Time to a good agent").
halfcar_gym/HalfCarBench-v0:
  n_timesteps: !!float 5e6
  policy: 'LinearPolicy'
  n_envs: 128
  normalize: "{'norm_obs': True, 'norm_reward': False}"
  n_delta: 64
  n_top: 32
  learning_rate: 0.02
  delta_std: 0.03
  zero_policy: true

# Gain mode (the two switching gains of the fractional sliding law): the force section's settings,
# not tuned for this action; with 2 s episodes, 2 M steps reached what ppo-gain-healthy reaches
# (docs/performance.md, "Time to a good agent").
halfcar_gym/HalfCarGainBench-v0:
  n_timesteps: !!float 5e6
  policy: 'LinearPolicy'
  n_envs: 128
  normalize: "{'norm_obs': True, 'norm_reward': False}"
  n_delta: 64
  n_top: 32
  learning_rate: 0.02
  delta_std: 0.03
  zero_policy: true
