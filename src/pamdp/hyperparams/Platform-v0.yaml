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
# dqn-sac: the best trial of `pamdp tune` (docs/tune/platform-dqn-sac/, 9 trials of 30,000 steps,
# final mean return, seed 0: 1.000, 100 %). Checked on two more seeds: 0.952 (93 %) and 0.751
# (0 %), so 2 of 3 seeds succeed at this budget. The block the study replaced (hand-set) was at
# 0.912 and 24 % after 60,000 steps on its one seed.
dqn-sac:
  n_timesteps: 30000
  hybrid:
    cycle_steps: [1024, 2048]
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
