# The continuous agent: DDPG.
# `kwargs` go to its constructor unchanged (e.g. learning_rate, policy_kwargs); {} = SB3 defaults.
name: ddpg
kwargs: {}
