# Presets for Goal-v0 (see pamdp.presets): the `default` block applies to every pair, each
# pair's block is merged over it. Regenerate the figures with
#   python benchmarks/learning.py --env Goal-v0 --pair PAIR --seeds 5 --final-episodes 1000
# Every preset learns as the published Goal agents (MP-DQN, Hybrid-SAC) do: from the 17
# features scaled to [-1, 1] and from reward / 50 (a goal pays 50; evaluations stay unscaled).
# No parameter priors.
default:
  env_wrapper: pamdp.wrappers.goal_features:scaled_goal_features
  hybrid:
    partner_exploration: discrete
    partner_epsilon: 0.1
    cycle_steps: [512, 1024]
    reward_scale: 0.02
# dqn-sac: the best trial of `pamdp tune` (docs/tune/goal-dqn-sac/, 10 trials of 40,000 steps,
# P(goal) 0.64 on seed 0), trained for 150,000 steps. Five seeds, final P(goal) over 1,000
# episodes: 0.806 / 0.78 / 0.78 / 0.79 / 0.61, mean 0.754 (docs, Results); better on every
# seed than the hand-set block it replaced (the SAC settings of the public single-file
# Hybrid-SAC, below for ppo-sac), which ended at 0.714 +- 0.072.
dqn-sac:
  n_timesteps: 150000
  hybrid:
    cycle_steps: [2048, 2048]
    partner_exploration: both
    partner_epsilon: 0.3
  discrete:
    learning_rate: 0.0026423737287021394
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
    learning_rate: 0.0008128214058112336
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
# ppo-sac: one exploratory seed (the same settings), stopped at 130,000 steps: P(goal) 0.31 in
# its periodic evaluation, rising slowly.
ppo-sac:
  n_timesteps: 150000
  discrete:
    gamma: 0.95
    n_steps: 512
    batch_size: 64
    ent_coef: 0.01
  # The SAC settings of the public single-file Hybrid-SAC for Goal: discount 0.95, a small
  # replay buffer, fast target updates, 5,000 warm-up steps, one hidden layer of 256.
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
# ppo-ppo: with the scaled features and rewards, one exploratory seed stayed at -6.2 (always
# shooting from the start) until it was stopped at 80,000 steps; unscaled, 0.028 after 400,000.
ppo-ppo:
  n_timesteps: 400000
  discrete:
    ent_coef: 0.01
