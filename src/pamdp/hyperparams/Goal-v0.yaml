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
# The SAC settings follow the public single-file Hybrid-SAC for Goal: discount 0.95, a small
# replay buffer, fast target updates, 5,000 warm-up steps, one hidden layer of 256.
dqn-sac:
  n_timesteps: 150000
  discrete:
    gamma: 0.95
    learning_rate: 0.0005
    buffer_size: 100000
    learning_starts: 1000
    exploration_fraction: 0.5
    target_update_interval: 1000
  continuous: &sac
    gamma: 0.95
    learning_rate: 0.001
    batch_size: 128
    buffer_size: 20000
    learning_starts: 5000
    tau: 0.1
    ent_coef: auto_0.1
    policy_kwargs:
      net_arch: [256]
# ppo-sac: one exploratory seed (the same settings), stopped at 130,000 steps: P(goal) 0.31 in
# its periodic evaluation, rising slowly.
ppo-sac:
  n_timesteps: 150000
  discrete:
    gamma: 0.95
    n_steps: 512
    batch_size: 64
    ent_coef: 0.01
  continuous: *sac
# ppo-ppo: with the scaled features and rewards, one exploratory seed stayed at -6.2 (always
# shooting from the start) until it was stopped at 80,000 steps; unscaled, 0.028 after 400,000.
ppo-ppo:
  n_timesteps: 400000
  discrete:
    ent_coef: 0.01
