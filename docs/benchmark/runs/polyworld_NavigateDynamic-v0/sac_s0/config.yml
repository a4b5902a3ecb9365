algo: sac
env_id: polyworld/NavigateDynamic-v0
hyperparams_source: /work/main/agents/hyperparams.yml [sac][default]
overrides: {}
hyperparams:
  n_timesteps: 50000
  n_envs: 1
  normalize: false
  learning_rate: 0.001
  buffer_size: 200000
  learning_starts: 1000
  batch_size: 256
  gamma: 0.99
  tau: 0.02
  train_freq: 1
  gradient_steps: 1
  policy_kwargs:
    net_arch:
    - 64
    - 64
  vec_env: native
  env_kwargs: {}
  train_env_kwargs: {}
