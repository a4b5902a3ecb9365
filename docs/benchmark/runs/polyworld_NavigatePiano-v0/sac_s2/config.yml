algo: sac
env_id: polyworld/NavigatePiano-v0
hyperparams_source: /work/main/agents/hyperparams.yml [sac][polyworld/NavigatePiano-v0]
overrides: {}
hyperparams:
  n_timesteps: 200000
  n_envs: 8
  normalize: false
  learning_rate: 0.001
  buffer_size: 1000000
  learning_starts: 5000
  batch_size: 256
  gamma: 0.999
  tau: 0.02
  train_freq: 1
  gradient_steps: 1
  policy_kwargs:
    net_arch:
    - 256
    - 256
  train_env_kwargs:
    terminate_on_collision: true
    time_penalty: 0.01
    gamma: 0.999
  vec_env: native
  env_kwargs: {}
