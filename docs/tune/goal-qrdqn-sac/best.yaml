# Tuned by `pamdp tune` (Goal-v0-qrdqn-sac, trial 0, objective=0.58, budget 40000, seeds 1)
# env Goal-v0, objective = final success_rate
qrdqn-sac:
  total_timesteps: 40000
  env_wrapper: pamdp.wrappers.goal_features:scaled_goal_features
  hybrid:
    turn_steps: [1024, 2048]
    partner_exploration: both
    partner_epsilon: 0.3
    reward_scale: 0.02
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
      n_quantiles: 100
  continuous:
    learning_rate: 0.0006110256772363908
    gamma: 0.999
    batch_size: 256
    buffer_size: 1000000
    learning_starts: 5000
    train_freq: 32
    gradient_steps: 32
    tau: 0.02
    ent_coef: 0.001
    policy_kwargs:
      net_arch: [400, 300]
