# The continuous agent: TD3.
# `kwargs` go to its constructor unchanged (e.g. learning_rate, policy_kwargs); {} = SB3 defaults.
name: td3
kwargs: {}
