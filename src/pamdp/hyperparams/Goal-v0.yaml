# Presets for Goal-v0 (pamdp.presets). Figures of every block: docs, Results. Check a block with
#   python benchmarks/learning.py --env Goal-v0 --pair PAIR --first-seed 100 --seeds 5 \
#       --final-episodes 1000
# Every block learns as the published Goal agents (MP-DQN, Hybrid-SAC) do: from the 17 features
# scaled to [-1, 1] and from reward / 50 (a goal pays 50; evaluations stay unscaled).
default_pair: dqn-sac
default:
  env_wrapper: pamdp.wrappers.goal_features:scaled_goal_features
  hybrid:
    partner_exploration: discrete
    partner_epsilon: 0.1
    turn_steps: [512, 1024]
    reward_scale: 0.02
# dqn-sac: the best trial of the pamdp tune study docs/tune/goal-dqn-sac/, with both learning rates
# annealed over the second half of 120,000 steps, shared replay and the published agents'
# parameter prior (hand-set).
dqn-sac:
  total_timesteps: 120000
  env_wrapper: pamdp.wrappers.goal_features:scaled_goal_features_with_prior
  hybrid:
    share_experience: true
    turn_steps: [2048, 2048]
    partner_exploration: both
    partner_epsilon: 0.3
  discrete:
    learning_rate: anneal_0.0026423737287021394_0.5
    gamma: 0.9
    batch_size: 128
    buffer_size: 10000
    learning_starts: 0
    train_freq: 16
    gradient_steps: 2
    exploration_fraction: 0.30229420906571713
    exploration_final_eps: 0.10225200545222864
    target_update_interval: 10000
    policy_kwargs:
      net_arch: [256, 256]
  continuous:
    learning_rate: anneal_0.0008128214058112336_0.5
    gamma: 0.995
    batch_size: 512
    buffer_size: 100000
    learning_starts: 5000
    train_freq: 8
    gradient_steps: 8
    tau: 0.02
    ent_coef: 0.01
    policy_kwargs:
      net_arch: [64, 64]
# Blocks that have not met a floor on fresh seeds (preset=experimental).
experimental:
  # ppo-sac: hand-set, the SAC settings of the public single-file Hybrid-SAC for Goal.
  ppo-sac:
    total_timesteps: 150000
    discrete:
      gamma: 0.95
      n_steps: 512
      batch_size: 64
      ent_coef: 0.01
    continuous:
      gamma: 0.95
      learning_rate: 0.001
      batch_size: 128
      buffer_size: 20000
      learning_starts: 5000
      tau: 0.1
      ent_coef: auto_0.1
      policy_kwargs:
        net_arch: [256]
  # ppo-ppo: hand-set (SB3 defaults, discrete entropy bonus).
  ppo-ppo:
    total_timesteps: 400000
    discrete:
      ent_coef: 0.01
