# Presets for Moving-v0 (pamdp.presets). No block has met a floor here yet: the default block and the
# experimental one are Platform's PPO-SAC settings, untuned. Figures: docs, Results. Check with
#   python benchmarks/learning.py --env Moving-v0 --pair ppo-sac --preset experimental --seeds 5
default_pair: ppo-sac
default:
  hybrid:
    partner_exploration: discrete
    partner_epsilon: 0.1
    turn_steps: [512, 1024]
experimental:
  # ppo-sac: hand-set, Platform's ppo-sac block.
  ppo-sac:
    total_timesteps: 30000
    discrete:
      n_steps: 512
      batch_size: 64
      ent_coef: 0.01
    continuous:
      ent_coef: auto_0.05
      policy_kwargs:
        net_arch: [64, 64]
