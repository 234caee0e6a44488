# Presets for Platform-v0 (pamdp.presets). Figures of every block: docs, Results. Check a block with
#   python benchmarks/learning.py --env Platform-v0 --pair PAIR --first-seed 100 --seeds 10
default_pair: dqn-sac
default:
  hybrid:
    partner_exploration: discrete
    partner_epsilon: 0.1
    turn_steps: [512, 1024]
# dqn-sac: hand-set (DQN's ε kept at 0.1, learning rates annealed, shared replay, SAC updating
# every second step), docs/platform-last-gap.md.
dqn-sac:
  total_timesteps: 60000
  hybrid:
    share_experience: true
  discrete:
    learning_rate: anneal_1e-3_0.5
    buffer_size: 50000
    learning_starts: 500
    batch_size: 64
    train_freq: 4
    gradient_steps: 2
    target_update_interval: 500
    exploration_fraction: 0.5
    exploration_final_eps: 0.1
    policy_kwargs:
      net_arch: [64, 64]
  continuous:
    learning_rate: anneal_3e-4_0.5
    ent_coef: auto_0.05
    train_freq: 2
    policy_kwargs:
      net_arch: [64, 64]
# Blocks that have not met a floor on fresh seeds (preset=experimental).
experimental:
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
