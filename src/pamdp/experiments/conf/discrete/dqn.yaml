# The discrete agent: DQN.
# `kwargs` go to its constructor unchanged (e.g. learning_rate, policy_kwargs); {} = SB3 defaults.
name: dqn
kwargs: {}
