"""Where a trained Goal agent loses: P(goal) by where the episode starts.

Goal-v0 starts every episode with the player at ``(0, y0)``, ``y0`` uniform in ``[-15, 15]``,
and the ball at its feet. This script plays each run's final model greedily on held-out
episodes (reset seeds from ``--first-seed``, as ``benchmarks/held_out.py`` does) and prints its
P(goal) over all of them and, per band of ``y0``, P(goal) and how often the first action is a
shot (a shot from the start line is always caught):

    python benchmarks/goal_starts.py multirun/race-goal/Goal-v0/hybrid/seed31*
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

BANDS = ((-15, -10), (-10, -5), (-5, 0), (0, 5), (5, 10), (10, 15))


def starts(run_dir: Path, model: str, episodes: int, first_seed: int) -> np.ndarray:
    """Rows ``(y0, first action is a shot, scored)`` of ``episodes`` greedy episodes."""
    import torch

    from pamdp.experiments.enjoy import load_agent, make_env

    torch.set_num_threads(1)
    cfg, _, agent = load_agent(run_dir, model)
    env = make_env(cfg, None)
    rows = []
    try:
        for episode in range(episodes):
            obs, _ = env.reset(seed=first_seed + episode)
            y0 = float(env.unwrapped.state_vector()[1])
            first, done, info = None, False, {}
            while not done:
                action, _ = agent.predict(obs, deterministic=True)
                first = int(action[0]) if first is None else first
                obs, _, terminated, truncated, info = env.step(action)
                done = terminated or truncated
            rows.append((y0, first != 0, bool(info["is_success"])))
    finally:
        env.close()
    return np.array(rows, float)


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("run_dirs", nargs="+", type=Path)
    parser.add_argument("--model", choices=("final", "best"), default="final")
    parser.add_argument("--episodes", type=int, default=1000)
    parser.add_argument("--first-seed", type=int, default=1_000_000)
    args = parser.parse_args(argv)
    header = " | ".join(f"y0 in [{lo}, {hi})" for lo, hi in BANDS)
    print(f"| run | P(goal) | {header} |")
    print("|---|---:|" + "---:|" * len(BANDS))
    for run_dir in args.run_dirs:
        rows = starts(run_dir, args.model, args.episodes, args.first_seed)
        cells = []
        for lo, hi in BANDS:
            band = rows[(rows[:, 0] >= lo) & (rows[:, 0] < hi)]
            cells.append(f"{band[:, 2].mean():.2f} (shot first {band[:, 1].mean():.0%})"
                         if len(band) else "—")
        print(f"| {run_dir} | {rows[:, 2].mean():.3f} | " + " | ".join(cells) + " |", flush=True)


if __name__ == "__main__":
    main()
