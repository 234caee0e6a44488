# Tuned by `pamdp tune` (Platform-v0-dqn-sac, trial 0, objective=1, budget 30000, seeds 1)
# env Platform-v0, objective = final mean_return
dqn-sac:
  total_timesteps: 30000
  hybrid:
    turn_steps: [1024, 2048]
    partner_exploration: both
    partner_epsilon: 0.3
  discrete:
    learning_rate: 0.0015703271020854363
    gamma: 0.99
    batch_size: 64
    buffer_size: 100000
    learning_starts: 0
    train_freq: 16
    gradient_steps: 4
    exploration_fraction: 0.45672439283510774
    exploration_final_eps: 0.13117093223147822
    target_update_interval: 10000
    policy_kwargs:
      net_arch: [256, 256]
  continuous:
    learning_rate: 0.00033949722422667934
    gamma: 0.99
    batch_size: 512
    buffer_size: 1000000
    learning_starts: 5000
    train_freq: 16
    gradient_steps: 16
    tau: 0.02
    ent_coef: 0.01
    policy_kwargs:
      net_arch: [256, 256]
