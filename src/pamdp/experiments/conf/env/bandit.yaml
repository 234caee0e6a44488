# A three-step contextual-bandit PAMDP: trains in seconds, for smoke tests.
id: PamdpBandit-v0
kwargs: {}
wrapper: null
