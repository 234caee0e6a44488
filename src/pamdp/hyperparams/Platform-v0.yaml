# Presets for Platform-v0 (pamdp.presets). Figures of every block: docs, Results. Check a block with
#   python benchmarks/learning.py --env Platform-v0 --pair PAIR --first-seed 100 --seeds 10
default_pair: ppo-sac
default:
  hybrid:
    partner_exploration: discrete
    partner_epsilon: 0.1
    turn_steps: [512, 1024]
# ppo-sac: hand-set (SAC's entropy coefficient starts at 0.05: a whole episode returns at most 1).
ppo-sac:
  total_timesteps: 45000
  discrete:
    n_steps: 512
    batch_size: 64
    ent_coef: 0.01
  continuous:
    ent_coef: auto_0.05
    policy_kwargs:
      net_arch: [64, 64]
# Blocks that have not met a floor on fresh seeds (preset=experimental).
experimental:
  # dqn-sac: the best trial of the pamdp tune study docs/tune/platform-dqn-sac/.
  dqn-sac:
    total_timesteps: 30000
    hybrid:
      turn_steps: [1024, 2048]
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
  # ppo-ppo: the best trial of the pamdp tune study docs/tune/platform-ppo-ppo/.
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
