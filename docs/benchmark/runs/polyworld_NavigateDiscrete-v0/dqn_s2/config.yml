algo: dqn
env_id: polyworld/NavigateDiscrete-v0
hyperparams_source: /work/main/agents/hyperparams.yml [dqn][polyworld/NavigateDiscrete-v0]
overrides: {}
hyperparams:
  n_timesteps: 1000000
  n_envs: 8
  normalize: false
  learning_rate: 0.00063
  batch_size: 128
  buffer_size: 200000
  learning_starts: 5000
  gamma: 0.99
  target_update_interval: 1000
  train_freq: 1
  gradient_steps: 1
  exploration_fraction: 0.1
  exploration_final_eps: 0.05
  policy_kwargs:
    net_arch:
    - 256
    - 256
  train_env_kwargs:
    terminate_on_collision: true
    time_penalty: 0.01
  vec_env: native
  env_kwargs: {}
