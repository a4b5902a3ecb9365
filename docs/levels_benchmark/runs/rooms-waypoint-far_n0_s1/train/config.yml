algo: ppo
env_id: polyworld/NavigateRooms-v0
hyperparams_source: /work/wt/geo/agents/hyperparams.yml [ppo][polyworld/NavigateRooms-v0]
overrides:
  gamma: 0.999
  n_envs: 64
  n_steps: 256
  batch_size: 4096
  gae_lambda: 0.98
  normalize:
    norm_obs: true
    norm_reward: true
    gamma: 0.999
  train_env_kwargs:
    terminate_on_collision: true
    time_penalty: 0.01
    gamma: 0.999
  policy_kwargs:
    net_arch:
    - 128
    - 128
    activation_fn: tanh
    log_std_init: -0.5
hyperparams:
  n_timesteps: 12000000
  n_envs: 64
  normalize:
    norm_obs: true
    norm_reward: true
    gamma: 0.999
  n_steps: 256
  batch_size: 4096
  n_epochs: 4
  learning_rate: lin_1.0e-3
  gamma: 0.999
  gae_lambda: 0.98
  ent_coef: 0.0
  clip_range: 0.2
  policy_kwargs:
    net_arch:
    - 128
    - 128
    activation_fn: tanh
    log_std_init: -0.5
  train_env_kwargs:
    terminate_on_collision: true
    time_penalty: 0.01
    gamma: 0.999
  vec_env: native
  env_kwargs:
    num_levels: 0
    start_level: 0
    shaping: geodesic
    observe_waypoint: true
