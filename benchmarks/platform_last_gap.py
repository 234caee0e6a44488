"""Where a Platform seed that stops at the last gap goes wrong: every action from its state.

Replays the first six actions of the final greedy policy of a failing seed of the main job
(seed 7: run, hop, run, hop, hop, run, as recorded in ``docs/platform-last-gap.md``), then tries
each action with a grid of parameters from the state it reaches (x ≈ 0.646), and from the state
one more run reaches (x ≈ 0.712), printing where each ends (``T``: the episode ended there, ``G``:
at the goal).

Run: ``python benchmarks/platform_last_gap.py``
"""

from __future__ import annotations

import copy

import gymnasium as gym
import numpy as np

import pamdp  # noqa: F401  (registers Platform-v0)

NAMES = ("run", "hop", "leap")
GRIDS = (np.linspace(0, 30, 7), np.linspace(0, 720, 13), np.linspace(0, 430, 9))
#: The failing policy's first six actions (seed 7 of `pamdp train seed=S`).
FAILING = ((0, 7.2), (1, 3.7), (0, 5.7), (1, 685.0), (1, 526.0), (0, 6.1))


def action(k: int, value: float) -> tuple:
    params = [np.zeros(1, np.float32) for _ in NAMES]
    params[k] = np.array([value], np.float32)
    return k, tuple(params)


def outcomes(env: gym.Env) -> None:
    for k, grid in enumerate(GRIDS):
        cells = []
        for value in grid:
            trial = copy.deepcopy(env)
            obs, _, terminated, _, info = trial.step(action(k, value))
            mark = "G" if info.get("is_success") else ("T" if terminated else "")
            cells.append(f"{value:.0f}→{obs[0]:.3f}{mark}")
        print(f"  {NAMES[k]:4s} " + "  ".join(cells))


def main() -> None:
    env = gym.make("Platform-v0").unwrapped
    obs, _ = env.reset(seed=0)
    for k, value in FAILING:
        obs, *_ = env.step(action(k, value))
    print(f"from x = {obs[0]:.3f} (the failing policy hops here):")
    outcomes(env)
    obs, *_ = env.step(action(0, 6.0))
    print(f"from x = {obs[0]:.3f} (after one more run):")
    outcomes(env)


if __name__ == "__main__":
    main()
