# Presets for PamdpBandit-v0 (see pamdp.presets): a `default` block for every pair, then one
# block per pair merged over it. The bandit trains in seconds; nothing here was tuned.
default:
  hybrid:
    partner_exploration: discrete
