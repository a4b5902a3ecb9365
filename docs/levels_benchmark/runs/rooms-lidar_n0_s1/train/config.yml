algo: ppo
env_id: polyworld/NavigateRooms-v0
hyperparams_source: /work/wt/geo/agents/hyperparams.yml [ppo][polyworld/NavigateRooms-v0]
overrides: {}
hyperparams:
  n_timesteps: 4000000
  n_envs: 128
  normalize:
    norm_obs: true
    norm_reward: true
    gamma: 0.99
  n_steps: 64
  batch_size: 2048
  n_epochs: 4
  learning_rate: lin_1.0e-3
  gamma: 0.99
  gae_lambda: 0.95
  ent_coef: 0.0
  clip_range: 0.2
  policy_kwargs:
    net_arch:
    - 64
    - 64
    activation_fn: tanh
    log_std_init: -0.5
  train_env_kwargs:
    terminate_on_collision: true
    time_penalty: 0.01
  vec_env: native
  env_kwargs:
    num_levels: 0
    start_level: 0
    lidar_rays: 32
    lidar_range: 8
