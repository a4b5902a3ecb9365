algo: her
env_id: polyworld/NavigateGoal-v0
hyperparams_source: /work/main/agents/hyperparams.yml [her][polyworld/NavigateGoal-v0]
overrides: {}
hyperparams:
  n_timesteps: 160000
  n_envs: 4
  normalize: false
  learning_rate: 0.001
  buffer_size: 1000000
  learning_starts: 5000
  batch_size: 256
  gamma: 0.95
  tau: 0.05
  replay_buffer_kwargs:
    n_sampled_goal: 4
    goal_selection_strategy: future
  policy_kwargs:
    net_arch:
    - 256
    - 256
  train_freq: 1
  gradient_steps: 1
  vec_env: native
  env_kwargs: {}
  train_env_kwargs: {}
