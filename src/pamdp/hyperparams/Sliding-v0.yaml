# Presets for Sliding-v0 (pamdp.presets). Figures of every block: docs, Results. Check a block with
#   pamdp train env=sliding -m seed='range(300,305)'
# Every block observes the target and the velocity in the agent's frame
# (pamdp.wrappers.target_frame), computed from the observations the agent has seen.
default_pair: ppo-ppo
default:
  env_wrapper: pamdp.wrappers.target_frame:TargetFrameObservation
  hybrid:
    partner_exploration: discrete
    partner_epsilon: 0.1
    turn_steps: [512, 1024]
# ppo-ppo: hand-set, DI-engine's H-PPO settings for gym-hybrid given to each PPO of the pair, both
# learning rates and the discrete entropy bonus annealed over the second half, docs/moving-sliding.md.
ppo-ppo:
  total_timesteps: 300000
  hybrid:
    turn_steps: [3200, 3200]
    partner_exploration: both
    partner_epsilon: 0.0
  discrete:
    learning_rate: anneal_0.0003_0.5
    n_steps: 3200
    batch_size: 320
    n_epochs: 10
    ent_coef: anneal_0.03_0.5
    policy_kwargs:
      net_arch: [256, 128, 64, 64]
  continuous:
    learning_rate: anneal_0.0003_0.5
    n_steps: 3200
    batch_size: 320
    n_epochs: 10
    policy_kwargs:
      net_arch: [256, 128, 64, 64]
      log_std_init: -1.2
# Blocks that have not met a floor on fresh seeds (preset=experimental).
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
