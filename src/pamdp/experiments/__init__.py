"""Experiment tooling: the Hydra training app, sweeps and ``pamdp report``."""
