# Presets for Platform-v0 (see pamdp.presets): the `default` block applies to every pair, each
# pair's block is merged over it. Regenerate the figures with
#   python benchmarks/learning.py --env Platform-v0 --pair PAIR --preset tuned --seeds 5
default:
  hybrid:
    partner_exploration: discrete
    partner_epsilon: 0.1
    cycle_steps: [512, 1024]
# Platform's rewards are small (a whole episode returns at most 1), so SAC's entropy
# coefficient starts at 0.05 instead of 1.0, which would drown them for thousands of steps.
# ppo-sac: 4 of 5 seeds end at >= 97 % success after 45,000 steps (seed 1 at 0.88, 0 %), and
# 5 of 5 at >= 95 % after 60,000 (README, Results). 45,000 steps fit in 5 minutes on one core.
ppo-sac:
  n_timesteps: 45000
  discrete:
    n_steps: 512
    batch_size: 64
    ent_coef: 0.01
  continuous:
    ent_coef: auto_0.05
    policy_kwargs:
      net_arch: [64, 64]
# dqn-sac: one seed measured, stopped at 60,000 steps with return 0.912 and 24 % success.
dqn-sac:
  n_timesteps: 100000
  hybrid:
    cycle_steps: [500, 1000]
  discrete:
    learning_rate: 0.0005
    learning_starts: 500
    target_update_interval: 500
    exploration_fraction: 0.3
    policy_kwargs:
      net_arch: [64, 64]
  continuous:
    ent_coef: auto_0.05
    policy_kwargs:
      net_arch: [64, 64]
