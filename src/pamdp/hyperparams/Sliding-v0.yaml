# Presets for Sliding-v0 (see pamdp.presets). NOT TUNED: no pair solves Sliding-v0 yet. The
# blocks are Platform's PPO-SAC settings (also in the default block, so every pair gets the
# coordination Platform learns with), which reach 0-4 % success after 30,000 steps (docs,
# Results):
#   python benchmarks/learning.py --env Sliding-v0 --pair ppo-sac --seeds 1 --steps 30000
# A tuned block from `pamdp tune --env Sliding-v0 --pair PAIR` belongs here.
default:
  hybrid:
    partner_exploration: discrete
    partner_epsilon: 0.1
    cycle_steps: [512, 1024]
ppo-sac:
  n_timesteps: 30000
  discrete:
    n_steps: 512
    batch_size: 64
    ent_coef: 0.01
  continuous:
    ent_coef: auto_0.05
    policy_kwargs:
      net_arch: [64, 64]
