algo: ppo
env_id: polyworld/NavigateUnicycle-v0
hyperparams_source: /work/main/agents/hyperparams.yml [ppo][default]
overrides: {}
hyperparams:
  n_timesteps: 100000
  n_envs: 8
  normalize: true
  n_steps: 256
  batch_size: 256
  n_epochs: 10
  learning_rate: 0.0003
  gamma: 0.99
  gae_lambda: 0.95
  ent_coef: 0.0
  clip_range: 0.2
  policy_kwargs:
    net_arch:
    - 64
    - 64
    activation_fn: tanh
  vec_env: native
  env_kwargs: {}
  train_env_kwargs: {}
