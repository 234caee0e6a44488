# The generic preset (pamdp.presets): what `preset=tuned` reads for an environment that has no
# preset file of its own, such as one of yours. Its blocks are meant to work across domains and
# are checked on domains they were not chosen on (docs, Results). Check a block with
#   python benchmarks/learning.py --env Navigation-v0 --pair ppo-sac --first-seed 100 --seeds 5
default_pair: ppo-sac
default:
  hybrid:
    partner_exploration: discrete
    partner_epsilon: 0.1
    turn_steps: [512, 1024]
# ppo-sac: Platform's ppo-sac block without its budget. SAC's entropy coefficient starts at 0.05
# instead of SB3's 1.0, which would drown rewards of order 1 for the first ~10,000 updates.
ppo-sac:
  total_timesteps: 50000
  discrete:
    n_steps: 512
    batch_size: 64
    ent_coef: 0.01
  continuous:
    ent_coef: auto_0.05
    policy_kwargs:
      net_arch: [64, 64]
