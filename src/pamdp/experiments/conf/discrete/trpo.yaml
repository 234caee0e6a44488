# The discrete agent: TRPO (sb3-contrib).
# `kwargs` go to its constructor unchanged (e.g. learning_rate, policy_kwargs); {} = SB3 defaults.
name: trpo
kwargs: {}
