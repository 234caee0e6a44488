# The continuous agent: TQC (sb3-contrib).
# `kwargs` go to its constructor unchanged (e.g. learning_rate, policy_kwargs); {} = SB3 defaults.
name: tqc
kwargs: {}
