# Baseline hsac (pamdp.baselines) with the published hyperparameters for the environment.
# kwargs override them; `domain_specific: false` gives the vanilla variant.
name: hsac
label: hsac
kwargs: {}
