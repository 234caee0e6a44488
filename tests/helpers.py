"""What several test modules share: the bandit everything small trains on, the small-budget SB3
settings of the hybrid agents, small baselines, and the runner of the ``pamdp`` command in a
fresh process (``from helpers import BANDIT``)."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path
from typing import Any

#: The 3-step contextual bandit (``pamdp.envs.bandit``) every small run trains on.
BANDIT = "PamdpBandit-v0"

#: Small budgets need a few non-default settings; the library itself uses SB3's defaults.
FAST = {
    "dqn": ("dqn", {"learning_starts": 50, "buffer_size": 5_000}),
    "qrdqn": ("qrdqn", {"learning_starts": 50, "buffer_size": 5_000}),
    "ppo": ("ppo", {"n_steps": 64, "batch_size": 32}),
    "a2c": ("a2c", {}),
    "sac": ("sac", {"learning_starts": 50, "buffer_size": 5_000}),
    "td3": ("td3", {"learning_starts": 50, "buffer_size": 5_000}),
    "ddpg": ("ddpg", {"learning_starts": 50, "buffer_size": 5_000}),
    "tqc": ("tqc", {"learning_starts": 50, "buffer_size": 5_000}),
    "crossq": ("crossq", {"learning_starts": 50, "buffer_size": 5_000}),
}


#: Q-PAMDP with alternations short enough for a few hundred steps.
SMALL_QPAMDP = {
    "basis_order": 3,
    "initial_episodes": 20,
    "parameter_updates": 2,
    "relearn_episodes": 300,
    "rollouts": 5,
    "exploration": (1.0, 0.2, 0.1),
    "enac_alpha": 1.0,
    "normalize_gradient": True,
}


def small_baseline(algo: str, seed: int = 0, **overrides: Any) -> Any:
    """A baseline on the bandit with small networks (Q-PAMDP: short alternations; H-PPO: short
    rollouts), for mechanics tests."""
    from pamdp.baselines import BASELINES, QPAMDP

    if algo == "qpamdp":
        return QPAMDP(BANDIT, seed=seed, **{**SMALL_QPAMDP, **overrides})
    if algo == "hppo":  # SB3's PPO: short rollouts instead of a replay buffer
        small_ppo = {"policy_layers": (16,), "value_layers": (16,), "n_steps": 32, "batch_size": 16}
        return BASELINES[algo](BANDIT, seed=seed, **{**small_ppo, **overrides})
    small = {"hidden_layers": (16,), "batch_size": 16, "learning_starts": 16}
    return BASELINES[algo](BANDIT, seed=seed, **{**small, **overrides})


def pamdp_cli(*args: str, cwd: Path, timeout: float = 180) -> subprocess.CompletedProcess:
    """``python -m pamdp.cli ARGS`` in a fresh process, its output captured as text."""
    return subprocess.run(
        [sys.executable, "-m", "pamdp.cli", *args],
        cwd=cwd,
        capture_output=True,
        text=True,
        timeout=timeout,
        check=False,
    )
