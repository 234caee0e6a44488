# Tuned by `pamdp tune` (Platform-v0-ppo-ppo, trial 9, objective=0.986444, budget 60000, seeds 1)
# env Platform-v0, objective = final mean_return
ppo-ppo:
  total_timesteps: 60000
  hybrid:
    turn_steps: [1024, 2048]
    partner_exploration: both
    partner_epsilon: 0.25
  discrete:
    n_steps: 256
    batch_size: 32
    learning_rate: 0.0008681714908017432
    gamma: 0.98
    gae_lambda: 0.98
    n_epochs: 10
    clip_range: 0.3
    ent_coef: 0.00044273447567952406
    max_grad_norm: 1.0
    policy_kwargs:
      net_arch: [64, 64]
  continuous:
    n_steps: 256
    batch_size: 64
    learning_rate: 0.0008534985494991494
    gamma: 0.95
    gae_lambda: 0.98
    n_epochs: 20
    clip_range: 0.3
    ent_coef: 8.144261470458165e-06
    max_grad_norm: 5.0
    policy_kwargs:
      net_arch: [64, 64]
