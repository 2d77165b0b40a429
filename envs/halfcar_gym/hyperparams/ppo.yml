# RL Zoo format: one section per env id. halfcar-gym hyperparams --algo ppo prints this file's path:
#   python -m rl_zoo3.train --algo ppo --env halfcar_gym/HalfCarBench-v0 --gym-packages halfcar_gym \
#       -conf "$(halfcar-gym hyperparams --algo ppo)" --env-kwargs observe:"'state'"
# The benchmark envs (control every 10 ms, 5 s = 500-step episodes, balanced reward; docs/api.md).
# gamma 0.99 = a 1 s horizon at 10 ms, longer than the body's periods (0.74 s heave, 1.04 s pitch);
# the discounted LQR is as good at gamma 0.98 as undiscounted (docs/results.md).
# ortho_init keeps the initial mean action near 0 (passive), log_std_init -2 explores with ~400 N.
halfcar_gym/HalfCarBench-v0:
  n_timesteps: !!float 3e6
  policy: 'MlpPolicy'
  n_envs: 32
  normalize: "{'norm_obs': True, 'norm_reward': True}"
  n_steps: 256
  batch_size: 2048
  gamma: 0.99
  gae_lambda: 0.95
  n_epochs: 10
  ent_coef: 0.0
  learning_rate: lin_3e-4
  clip_range: 0.2
  max_grad_norm: 0.5
  vf_coef: 0.5
  policy_kwargs: "dict(log_std_init=-2, ortho_init=True, activation_fn=nn.Tanh, net_arch=dict(pi=[64, 64], vf=[64, 64]))"

halfcar_gym/HalfCarGainBench-v0:
  n_timesteps: !!float 2e6
  policy: 'MlpPolicy'
  n_envs: 32
  normalize: "{'norm_obs': True, 'norm_reward': True}"
  n_steps: 256
  batch_size: 2048
  gamma: 0.99
  gae_lambda: 0.95
  n_epochs: 10
  ent_coef: 0.0
  learning_rate: lin_3e-4
  clip_range: 0.2
  max_grad_norm: 0.5
  vf_coef: 0.5
  policy_kwargs: "dict(log_std_init=-1, ortho_init=True, activation_fn=nn.Tanh, net_arch=dict(pi=[64, 64], vf=[64, 64]))"

# The rough-road tier's training roads (classes B-E at 40-120 km/h drawn per episode, force mode):
# the nominal section's settings, longer (the roads vary from episode to episode).
halfcar_gym/HalfCarRoughBench-v0:
  n_timesteps: !!float 5e6
  policy: 'MlpPolicy'
  n_envs: 32
  normalize: "{'norm_obs': True, 'norm_reward': True}"
  n_steps: 256
  batch_size: 2048
  gamma: 0.99
  gae_lambda: 0.95
  n_epochs: 10
  ent_coef: 0.0
  learning_rate: lin_3e-4
  clip_range: 0.2
  max_grad_norm: 0.5
  vf_coef: 0.5
  policy_kwargs: "dict(log_std_init=-2, ortho_init=True, activation_fn=nn.Tanh, net_arch=dict(pi=[64, 64], vf=[64, 64]))"
