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
# 5 of 5 at >= 95 % after 60,000 (docs, Results). 45,000 steps fit in 5 minutes on one core.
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
# final mean return; 1.000 and 100 % on seed 0 in the study, which ran on an earlier state of
# the code). Five seeds with the code it was adopted with: final 0.416 / 0.418 / 0.749 / 0.901
# / 0.876, success 0-10 %: 0 of 5 succeed (docs, Results). A lucky single-seed trial; not a
# good preset yet. The hand-set block it replaced was at 0.912 and 24 % after 60,000 steps.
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
# ppo-ppo: the best trial of `pamdp tune` (docs/tune/platform-ppo-ppo/, 16 trials of 60,000 steps,
# final mean return, seed 0: 0.986 and 95 % over its 20 episodes). Five seeds, final over 100
# episodes: 0.949 / 0.247 / 0.967 / 0.731 / 0.246, success 81 / 0 / 88 / 0 / 0 %: 0 of 5 reach
# 90 %, two come close (docs, Results). Fast (4 min a run), not reliable.
ppo-ppo:
  n_timesteps: 60000
  hybrid:
    cycle_steps: [1024, 2048]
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
