# The discrete agent: A2C.
# `kwargs` go to its constructor unchanged (e.g. learning_rate, policy_kwargs); {} = SB3 defaults.
name: a2c
kwargs: {}
