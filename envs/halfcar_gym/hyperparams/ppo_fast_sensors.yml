# The fast-sensors preset (halfcar-gym train --preset fast-sensors; halfcar_gym.presets): PPO with a
# linear actor on the sensors and their last 15 frames (lqg's information), RL Zoo format:
#   python -m rl_zoo3.train --algo ppo --env halfcar_gym/HalfCarBench-v0 --gym-packages halfcar_gym \
#       -conf "$(halfcar-gym hyperparams)/ppo_fast_sensors.yml" \
#       --env-kwargs observe:"'sensors'" history:15 action_scale:0.25
# The fast preset's settings (ppo_fast.yml; docs/performance.md, "Time to a good agent"), for
# longer: the sensors' frames stand in for the state and the road, and take more steps to learn.
halfcar_gym/HalfCarBench-v0:
  n_timesteps: !!float 2e6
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
