# The fast preset (halfcar-gym train --preset fast; halfcar_gym.presets): PPO with a linear actor on
# lqr's information, RL Zoo format, so RL Zoo reads it too:
#   python -m rl_zoo3.train --algo ppo --env halfcar_gym/HalfCarBench-v0 --gym-packages halfcar_gym \
#       -conf "$(halfcar-gym hyperparams)/ppo_fast.yml" --env-kwargs road_history:32 action_scale:0.25
# Chosen by measurement (docs/performance.md, "Time to a good agent"): 256 cars of 32 steps per
# rollout (collecting costs one Python call per 256 env steps), 5 epochs at a 4e-3 learning rate
# (the learner's passes over the data cost most of the time; fewer epochs at a larger rate reach
# the same cost), the shipped linear actor and 64-64 tanh critic (a ReLU or smaller critic trained
# faster and ended 1.19-1.23 x lqr).
halfcar_gym/HalfCarBench-v0:
  n_timesteps: !!float 1.2e6
  policy: 'MlpPolicy'
  n_envs: 256
  normalize: "{'norm_obs': True, 'norm_reward': True}"
  n_steps: 32
  batch_size: 2048
  gamma: 0.99
  gae_lambda: 0.95
  n_epochs: 5
  ent_coef: 0.0
  learning_rate: lin_4e-3
  clip_range: 0.2
  max_grad_norm: 0.5
  vf_coef: 0.5
  policy_kwargs: "dict(log_std_init=-2, ortho_init=True, activation_fn=nn.Tanh, net_arch=dict(pi=[], vf=[64, 64]))"
