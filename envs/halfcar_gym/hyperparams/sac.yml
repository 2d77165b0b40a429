# RL Zoo format: one section per env id. halfcar-gym hyperparams --algo sac prints this file's path:
#   python -m rl_zoo3.train --algo sac --env <id> --gym-packages halfcar_gym \
#       -conf "$(halfcar-gym hyperparams --algo sac)" --env-kwargs action_scale:0.25
# (`halfcar-gym train --algo sac` sets that scale itself).
# The benchmark envs: control every 10 ms, 5 s episodes, balanced reward (docs/api.md).
# Force mode trains at action_scale 0.25 (±750 N per unit action): at 1 (±3 kN) the uniform
# warm-up actions cost 25 × passive per step and the default target entropy (−2) is ~270 N of
# noise, more than the useful forces (the optimum's RMS 159 N); at 0.25 warm-up costs 2.5 × and
# the target entropy's noise is ~70 N. gradient_steps 32 per 8 steps of 8 cars: one gradient step
# per two transitions (one per 8 was measured too few: docs/results.md).
# What makes SAC learn the optimum's form is a linear actor on the road history (--road-history 32
# --params gamma:0.95 target_entropy:-4.0 "policy_kwargs:dict(log_std_init=-3, net_arch=dict(pi=[],
# qf=[64, 64]))"): 1.06-1.08 x lqr in 150 k steps, 1.045-1.066 x for the evaluation callback's
# best_model.zip (the shipped sac-force-road-linear-healthy ships seed 0's), docs/results.md.
halfcar_gym/HalfCarBench-v0:
  n_timesteps: !!float 3e5
  policy: 'MlpPolicy'
  n_envs: 8
  normalize: "{'norm_obs': True, 'norm_reward': False}"
  buffer_size: 300000
  batch_size: 256
  learning_starts: 5000
  gamma: 0.99
  train_freq: 8
  gradient_steps: 32
  learning_rate: !!float 7.3e-4
  tau: 0.02
  ent_coef: 'auto'
  use_sde: True
  policy_kwargs: "dict(log_std_init=-3, net_arch=[64, 64])"

halfcar_gym/HalfCarGainBench-v0:
  n_timesteps: !!float 2e5
  policy: 'MlpPolicy'
  n_envs: 8
  normalize: "{'norm_obs': True, 'norm_reward': False}"
  learning_rate: !!float 7.3e-4
  buffer_size: 300000
  batch_size: 256
  learning_starts: 10000
  gamma: 0.99
  tau: 0.02
  train_freq: 8
  gradient_steps: 8
  ent_coef: 'auto'
  use_sde: True
  policy_kwargs: "dict(log_std_init=-3, net_arch=[64, 64])"
