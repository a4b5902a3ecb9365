# Hyperparameters of agents/train.py, keyed by algorithm, then by environment ID.
# An ID not listed uses its algorithm's `default:`; a listed ID's keys are merged over it.
# (rl-baselines3-zoo keeps one file per algorithm with the same entries.)
#
# Keys read by the script, not the algorithm:
#   n_timesteps  environment steps to train for        n_envs   parallel environments
#   vec_env      native | dummy | subproc (default: native for polyworld IDs, else dummy)
#   policy       SB3 policy (default: MultiInput for Dict observations, Cnn for images, else Mlp;
#                VecNormalize leaves images alone)
#   normalize    false | true | {VecNormalize kwargs}    env_kwargs  keyword arguments of gym.make (the task)
#   train_env_kwargs  keyword arguments of gym.make for training only (evaluate.py and record.py
#                leave them out: reward shaping, termination at a collision)
#   noise_type   normal | ornstein-uhlenbeck (TD3/SAC)   noise_std   its standard deviation
#   goal_curriculum  {start, end: null, fraction: 0.5, stages: 10}: the training envs' cap on the
#                start-goal distance grows from start to end (null: the world's diagonal, then no
#                cap) in equal stages over that fraction of n_timesteps (polyworld IDs)
# Every other key goes to the algorithm's constructor. `lin_<x>` is a linear schedule from x to 0;
# policy_kwargs.activation_fn is a name (tanh, relu, elu, leaky_relu).

ppo:
  default:
    n_timesteps: 100000
    n_envs: 8
    normalize: true
    n_steps: 256
    batch_size: 256
    n_epochs: 10
    learning_rate: 3.0e-4
    gamma: 0.99
    gae_lambda: 0.95
    ent_coef: 0.0
    clip_range: 0.2
    policy_kwargs: {net_arch: [64, 64], activation_fn: tanh}
  CartPole-v1:
    n_timesteps: 100000
    normalize: false
    n_steps: 32
    batch_size: 256
    n_epochs: 20
    gae_lambda: 0.8
    gamma: 0.98
    learning_rate: lin_1e-3
    clip_range: lin_0.2
  polyworld/Navigate-v0: &ppo_navigate
    # Tuned for `make demo` (agents/demo.py): under a minute of training on 2 cores, on
    # polyworld's native vector env (vec_env: native, the default for polyworld IDs).
    # Every reset draws a fresh task, so the policy learns the task distribution, not a
    # set of tasks. Training ends an episode at a collision and charges a little time, so
    # the policy learns to keep clear and not dawdle; evaluation runs the ID as registered.
    # 128 environments of 64-step rollouts (the same 8,192 steps per update as 64 of 128)
    # step about 1.3x faster than 64 environments, which buys 900k steps in the time of
    # 700k.  Seed 2, held-out / own-task success: 0.95 / 0.89 with 64 x 128 steps and 600k
    # steps, 0.97 / 0.97 with this entry.  The entries below that take this one keep 64
    # environments of 128 steps, as their rows were trained.
    n_timesteps: 900000
    n_envs: 128
    train_env_kwargs: {terminate_on_collision: true, time_penalty: 0.01}
    normalize: {norm_obs: true, norm_reward: true, gamma: 0.99}
    n_steps: 64
    batch_size: 2048
    n_epochs: 4
    learning_rate: lin_1.0e-3
    gamma: 0.99
    gae_lambda: 0.95
    ent_coef: 0.0
    clip_range: 0.2
    policy_kwargs: {net_arch: [64, 64], activation_fn: tanh, log_std_init: -0.5}
  polyworld/NavigateUnicycle-v0:
    # Navigate-v0's entry, longer: turning before driving takes more samples to learn
    # (0.92 held-out at 1.6M steps, 0.98-1.00 from 2M on; seed 0).
    <<: *ppo_navigate
    n_envs: 64
    n_steps: 128
    n_timesteps: 4000000
  polyworld/NavigateDiscrete-v0:
    # Navigate-v0's entry (0.98 held-out at 500k steps, 1.00 at 1M; seed 0)
    <<: *ppo_navigate
    n_envs: 64
    n_steps: 128
    n_timesteps: 1000000
  polyworld/NavigateLidar-v0:
    # Navigate-v0's entry (0.96 held-out at 500k steps, 1.00 from 1M on; seed 0)
    <<: *ppo_navigate
    n_envs: 64
    n_steps: 128
    n_timesteps: 1500000
  polyworld/NavigateGoal-v0:
    # Navigate-v0's entry on the Dict observation (MultiInputPolicy) and the ID's sparse
    # reward (-1 a step until success): training keeps going after a collision, since
    # ending the episode there would pay under a -1-a-step reward.  Trial (seed 0): 0.03
    # held-out at 500k steps, 0.10-0.17 over 1-3M (5.5 minutes): PPO explores this sparse
    # reward poorly; SAC + HER (below) is the ID's algorithm.
    <<: *ppo_navigate
    n_envs: 64
    n_steps: 128
    n_timesteps: 3000000
    train_env_kwargs: {}
  polyworld/NavigateDynamic-v0:
    # Navigate-v0's entry, longer: four moving obstacles among the static ones.
    <<: *ppo_navigate
    n_envs: 64
    n_steps: 128
    n_timesteps: 2000000
  polyworld/NavigateLevels-v0:
    # Navigate-v0's entry, longer: a new clutter world every episode (agents/levels_benchmark.py), untuned.
    <<: *ppo_navigate
    n_timesteps: 2000000
  polyworld/NavigateMazes-v0:
    # Navigate-v0's entry on maze levels (Euclidean shaping: the geodesic tables cost too much per world), untuned.
    <<: *ppo_navigate
    n_timesteps: 4000000
  polyworld/NavigateRooms-v0:
    # Navigate-v0's entry on room levels, untuned.
    <<: *ppo_navigate
    n_timesteps: 4000000
  polyworld/NavigateCorridor-v0: &ppo_geodesic
    # Walls between start and goal: paths of 10-30 units, episodes of up to 400 steps.
    # A far-sighted discount (0.999, for the learner, the return normalization and the
    # env's shaping potential alike), longer rollouts and a wider network: with
    # Navigate-v0's entry 0.00 held-out at 2.4M steps; gamma 0.999 with [256, 256]
    # 0.5-0.6 at 3-6M; this entry 0.70-0.78 from 5M on (seed 0).  This entry at 20M steps
    # (its learning rate decaying over 20M; seed 0, a trial outside the table): 0.95
    # held-out, the training success 0.93 from 11M on (the 12M run's: 0.79 at its end), in
    # 63 minutes at load 5 (about 13 idle): the corridor's rows train 20M steps, 0.88 +-
    # 0.06 over 3 seeds (0.95, 0.80, 0.89; at 12M 0.87 +- 0.06), 21-27 minutes per seed on
    # a slow day beside a second training.
    <<: *ppo_navigate
    n_envs: 64
    n_timesteps: 20000000
    train_env_kwargs: {terminate_on_collision: true, time_penalty: 0.01, gamma: 0.999}
    normalize: {norm_obs: true, norm_reward: true, gamma: 0.999}
    n_steps: 256
    batch_size: 4096
    gamma: 0.999
    gae_lambda: 0.98
    policy_kwargs: {net_arch: [128, 128], activation_fn: tanh, log_std_init: -0.5}
  polyworld/NavigateMaze-v0:
    # The corridor's entry: 0.82 +- 0.04 held-out over 3 seeds at 12M steps (17-19 minutes
    # each, under load); its training success still rises at the end (0.91 for seed 0).
    # Trials (seed 0): Navigate-v0's entry with gamma 0.999 and [256, 256] reached 0.50-0.58
    # held-out at 8-10M steps (23 minutes); this entry at 20M steps (its learning rate
    # decaying over 20M) 0.35 held-out, the training success flat at 0.38 from 5M on.
    <<: *ppo_geodesic
    n_timesteps: 12000000
  polyworld/NavigateCorridor-v1:
    # The corridor's entry on the ID that observes the pose (x, y in the world's bounds, cos and
    # sin of the heading), which tells a memoryless policy which way leads round a wall: a
    # quarter of v0's steps, its learning rate decaying over them.
    <<: *ppo_geodesic
    n_timesteps: 5000000
  polyworld/NavigateMaze-v1:
    # The corridor-v1 entry on the maze, twice as long: at 5M steps 0.90, 0.90 and 0.89
    # held-out over 3 seeds, the training success still rising at the end.
    <<: *ppo_geodesic
    n_timesteps: 10000000
  polyworld/NavigatePiano-v0:
    # The corridor's entry: 0.45 +- 0.00 held-out over 3 seeds at 12M steps, the training
    # success flat at about 0.42 from the first million steps on.  In seed 0's trial every
    # task on the start's side of the wall succeeded (29 of 29) and none through the gap
    # (0 of 31): the rod never learned to turn through it.  8M-step trials without the end
    # at a collision, and with that plus ent_coef 0.005 and log_std_init 0: 0.42 each.
    # A goal-distance curriculum solves it: the cap on the start-goal distance grows from
    # 2.5 units to the diagonal over the first 6M steps (tasks across the wall start near
    # the gap first), 0.98 held-out (seed 0 trial, SPL 0.83), the training success 0.99
    # from 8M on.  The rows: 0.98, 0.91, 0.98 over 3 seeds (0.96 +- 0.03), 12-13 minutes
    # each.  The same curriculum on the maze: 0.84 held-out (seed 0; 0.88 without), on the
    # corridor (start 3.0, 12M steps): 0.80 (seed 0; 0.84 without).
    <<: *ppo_geodesic
    n_timesteps: 12000000
    goal_curriculum: {start: 2.5}

sac:
  default:
    n_timesteps: 50000
    n_envs: 1
    normalize: false
    learning_rate: 1.0e-3
    buffer_size: 200000
    learning_starts: 1000
    batch_size: 256
    gamma: 0.99
    tau: 0.02
    train_freq: 1
    gradient_steps: 1
    policy_kwargs: {net_arch: [64, 64]}
  polyworld/Navigate-v0: &sac_navigate
    # Eight native environments, one gradient step per vector step (the budget is
    # gradient steps: SB3's SAC update costs 10-17 ms on one CPU thread here, more under
    # load), the training rules of PPO's entry (end at a collision, a small time
    # penalty).  Trial (seed 0): 0.47 held-out at 80k steps, 0.95 at 160k;
    # 1.00 over 3 seeds at 200k.
    n_timesteps: 200000
    n_envs: 8
    buffer_size: 1000000
    learning_starts: 5000
    policy_kwargs: {net_arch: [256, 256]}
    train_env_kwargs: {terminate_on_collision: true, time_penalty: 0.01}
  polyworld/NavigateUnicycle-v0:
    # Navigate-v0's entry as it is: 0.97 +- 0.01 held-out over 3 seeds at 200k steps.
    <<: *sac_navigate
  polyworld/NavigateLidar-v0:
    # Navigate-v0's entry as it is: 0.98 +- 0.02 held-out over 3 seeds at 200k steps.
    <<: *sac_navigate
  polyworld/NavigateDynamic-v0:
    # Navigate-v0's entry as it is.  (SAC's default entry, 50k steps on one env, gave 0.61
    # and 0.37 held-out on seeds 0 and 1.)
    <<: *sac_navigate
  polyworld/NavigateCorridor-v0: &sac_geodesic
    # Navigate-v0's entry with PPO's far-sighted discount for the long paths of the walled
    # IDs (0.999, for the learner and the env's shaping potential alike).
    <<: *sac_navigate
    gamma: 0.999
    train_env_kwargs: {terminate_on_collision: true, time_penalty: 0.01, gamma: 0.999}
  polyworld/NavigateMaze-v0:
    # The corridor's entry.
    <<: *sac_geodesic
  polyworld/NavigatePiano-v0:
    # The corridor's entry.
    <<: *sac_geodesic

ppo_lstm:
  # sb3-contrib's RecurrentPPO: PPO with an LSTM between the features and the heads (actor
  # and critic each), for tasks whose observation does not tell the whole state.  Too slow
  # for the walled IDs' budget here: PPO's corridor entry with a 128-unit LSTM trained the
  # maze at 266 steps/s (200k steps in 13 minutes, three other jobs on the 2 cores), where
  # PPO needs millions of steps.
  default:
    n_timesteps: 100000
    n_envs: 8
    normalize: true
    n_steps: 128
    batch_size: 128
    n_epochs: 10
    learning_rate: 3.0e-4
    gamma: 0.99
    gae_lambda: 0.95
    ent_coef: 0.0
    clip_range: 0.2
    policy_kwargs: {net_arch: [64, 64], activation_fn: tanh, lstm_hidden_size: 64}

td3:
  default:
    n_timesteps: 50000
    n_envs: 1
    normalize: false
    learning_rate: 1.0e-3
    buffer_size: 200000
    learning_starts: 1000
    batch_size: 256
    gamma: 0.98
    train_freq: 1
    gradient_steps: 1
    noise_type: normal
    noise_std: 0.1
    policy_kwargs: {net_arch: [64, 64]}

dqn:
  # for the discrete-action variants (e.g. CartPole-v1, polyworld/NavigateDiscrete-v0)
  default:
    n_timesteps: 100000
    n_envs: 1
    normalize: false
    learning_rate: 6.3e-4
    batch_size: 128
    buffer_size: 50000
    learning_starts: 1000
    gamma: 0.99
    target_update_interval: 250
    train_freq: 4
    gradient_steps: -1
    exploration_fraction: 0.12
    exploration_final_eps: 0.1
    policy_kwargs: {net_arch: [256, 256]}
  polyworld/NavigateDiscrete-v0:
    # Eight native environments, one gradient step per vector step, the training rules of
    # PPO's entry (end at a collision, a small time penalty): held-out success of seed 0
    # 0.62 at 100k steps, 0.86-0.96 from 500k on, with dips (0.64 at 700k).
    n_timesteps: 1000000
    n_envs: 8
    buffer_size: 200000
    learning_starts: 5000
    target_update_interval: 1000
    train_freq: 1
    gradient_steps: 1
    exploration_fraction: 0.1
    exploration_final_eps: 0.05
    train_env_kwargs: {terminate_on_collision: true, time_penalty: 0.01}

her:
  # SAC with a HER replay buffer, for goal-conditioned IDs (Dict observations with
  # observation / achieved_goal / desired_goal and env.compute_reward)
  default:
    n_timesteps: 50000
    n_envs: 1
    normalize: false
    learning_rate: 1.0e-3
    buffer_size: 200000
    learning_starts: 1000
    batch_size: 256
    gamma: 0.95
    tau: 0.05
    replay_buffer_kwargs: {n_sampled_goal: 4, goal_selection_strategy: future}
    policy_kwargs: {net_arch: [256, 256]}
  polyworld/NavigateGoal-v0:
    # Four environments of the native vector env, one gradient step per vector step
    # (a replay ratio of 1/4): a SAC update costs 10-17 ms on one CPU thread here, so
    # the budget is gradient steps: 0.50 held-out at 50k steps, 0.80 at 100k and 150k
    # (seed 0, about 18 minutes for 150k).
    n_timesteps: 160000
    n_envs: 4
    buffer_size: 1000000
    learning_starts: 5000
    train_freq: 1
    gradient_steps: 1

rllib_ppo:
  # agents/rllib_train.py (Ray RLlib's PPO, new API stack). Keys read by the script:
  #   iterations  training iterations          num_envs_per_env_runner  envs of each runner's vector env
  #   env_kwargs / train_env_kwargs  as above   model  DefaultModelConfig fields
  #   lr_end      lr falls linearly from lr to lr_end over the run
  # Every other key goes to PPOConfig.training (RLlib's names: lambda_, num_epochs, ...).
  default:
    iterations: 20
    num_envs_per_env_runner: 64
    train_batch_size_per_learner: 8192
    minibatch_size: 512
    num_epochs: 10
    lr: 3.0e-4
    gamma: 0.99
    lambda_: 0.95
    clip_param: 0.2
    vf_clip_param: 100.0
    entropy_coeff: 0.0
    model: {fcnet_hiddens: [64, 64], fcnet_activation: tanh, vf_share_layers: false}
  polyworld/Navigate-v0:
    iterations: 40
    train_env_kwargs: {terminate_on_collision: true, time_penalty: 0.01}
    lr: 6.0e-4
    lr_end: 0.0
