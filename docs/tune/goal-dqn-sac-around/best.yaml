# Tuned by `pamdp tune` (Goal-v0-dqn-sac, trial 0, objective=0.778258, budget 120000, seeds 3)
# env Goal-v0, objective = mean-std of the final success_rate over seeds 0-2
dqn-sac:
  total_timesteps: 120000
  env_wrapper: pamdp.wrappers.goal_features:scaled_goal_features_with_prior
  hybrid:
    partner_exploration: both
    partner_epsilon: 0.3
    turn_steps: [2048, 2048]
    share_experience: true
    reward_scale: 0.02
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
