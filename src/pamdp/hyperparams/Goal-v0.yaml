# Presets for Goal-v0 (see pamdp.presets): the `default` block applies to every pair, each
# pair's block is merged over it. Every preset here observes the published 17 features
# (the 14 of Goal-v0 plus three keeper features; MP-DQN uses the same), not raw Goal-v0.
default:
  env_wrapper: pamdp.wrappers.goal_features:GoalObservationWrapper
  hybrid:
    partner_exploration: discrete
    partner_epsilon: 0.1
    cycle_steps: [512, 1024]
# Not solved yet: no pair has scored here (README, Results); these are starting points.
# ppo-sac: one seed, stopped at 70,000 steps with return -6.35 and P(goal) 0.
ppo-sac:
  n_timesteps: 150000
  discrete:
    n_steps: 512
    batch_size: 64
    ent_coef: 0.01
  continuous:
    policy_kwargs:
      net_arch: [64, 64]
ppo-ppo:
  n_timesteps: 400000
  discrete:
    ent_coef: 0.01
