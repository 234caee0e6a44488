# Baseline hppo (pamdp.baselines.HPPO: H-PPO on SB3's PPO) with the published hyperparameters
# for the environment (DI-engine's on Moving/Sliding, SB3's PPO defaults elsewhere).
# kwargs override them; `domain_specific: false` gives the vanilla variant.
name: hppo
label: hppo
kwargs: {}
