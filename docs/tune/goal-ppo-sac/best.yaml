# Tuned by `pamdp tune` (Goal-v0-ppo-sac, trial 0, objective=0, budget 40000, seeds 1)
# env Goal-v0, objective = final success_rate
ppo-sac:
  total_timesteps: 40000
  env_wrapper: pamdp.wrappers.goal_features:scaled_goal_features
  hybrid:
    turn_steps: [1024, 2048]
    partner_exploration: both
    partner_epsilon: 0.3
    reward_scale: 0.02
  discrete:
    n_steps: 256
    batch_size: 32
    learning_rate: 0.0017987945906259655
    gamma: 0.999
    gae_lambda: 0.98
    n_epochs: 5
    clip_range: 0.3
    ent_coef: 0.00038992638920219485
    max_grad_norm: 0.3
    policy_kwargs:
      net_arch: [64, 64]
  continuous:
    learning_rate: 0.0011624806754721461
    gamma: 0.995
    batch_size: 128
    buffer_size: 10000
    learning_starts: 0
    train_freq: 32
    gradient_steps: 32
    tau: 0.05
    ent_coef: 0.001
    policy_kwargs:
      net_arch: [400, 300]
