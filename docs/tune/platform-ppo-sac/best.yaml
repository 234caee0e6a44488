# Tuned by `pamdp tune` (Platform-v0-ppo-sac, trial 5, objective=0.877371, budget 20000, seeds 1)
# env Platform-v0, objective = final mean_return
ppo-sac:
  total_timesteps: 20000
  hybrid:
    turn_steps: [512, 1536]
    partner_exploration: discrete
    partner_epsilon: 0.3
  discrete:
    n_steps: 256
    batch_size: 64
    learning_rate: 0.0002374778760929119
    gamma: 0.999
    gae_lambda: 0.95
    n_epochs: 10
    clip_range: 0.2
    ent_coef: 6.114715678482688e-08
    max_grad_norm: 0.3
    policy_kwargs:
      net_arch: [256, 256]
  continuous:
    learning_rate: 0.00016157154320845508
    gamma: 0.99
    batch_size: 512
    buffer_size: 10000
    learning_starts: 100
    train_freq: 32
    gradient_steps: 32
    tau: 0.001
    ent_coef: 0.01
    policy_kwargs:
      net_arch: [400, 300]
