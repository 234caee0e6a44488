"""Platform's last-gap failure in small: DQN–SAC and PPO–SAC, with Platform's blocks, on LastGap-v0.

On Platform some PPO–SAC seeds stopped at the last gap: PPO gave up the one choice (*run* once
more) that its partner's jump needed, and a discrete agent that keeps exploring (DQN's
ε-greedy) fixed it (docs/platform-last-gap.md). ``LastGap-v0`` has the same trap in two steps:
jumping at once is a near miss worth up to 0.9, walking to the edge first and then jumping far
is worth 1.0. This script trains both pairs with Platform's blocks (DQN–SAC: the ``dqn-sac``
block; PPO–SAC: the same coordination with PPO from the experimental ``ppo-sac`` block) on
``--seeds`` seeds from ``--first-seed``, evaluates each greedily every ``--eval-freq`` steps
(``--eval-episodes`` episodes), and prints per seed the final success and the first step at
which success reached 90 %::

    python benchmarks/last_gap.py --first-seed 2 --seeds 5

With ``--json OUT`` it writes one record per pair (``benchmarks/records.py``; best = the best
evaluation, final = the last one).
"""

from __future__ import annotations

import argparse
import shlex
import sys
import time
from pathlib import Path
from typing import Any

PAIRS = ("dqn-sac", "ppo-sac")


def pair_kwargs(pair: str) -> dict[str, Any]:
    """:class:`pamdp.HybridPolicy` keyword arguments of ``pair`` with Platform's blocks."""
    import pamdp

    kwargs = pamdp.load_preset("Platform-v0", "dqn-sac").policy_kwargs()
    if pair == "ppo-sac":
        ppo = pamdp.load_preset("Platform-v0", "ppo-sac", "experimental").policy_kwargs()
        kwargs["discrete"] = ppo["discrete"]
    return kwargs


def train(pair: str, seed: int, steps: int, eval_freq: int, episodes: int) -> dict[str, Any]:
    """One run: its evaluations ``[(step, mean return, success)]`` and wall time."""
    import gymnasium as gym
    import torch

    import pamdp

    torch.set_num_threads(1)
    agent = pamdp.HybridPolicy("LastGap-v0", **pair_kwargs(pair), seed=seed)
    start = time.perf_counter()
    agent.learn(steps, eval_env=gym.make("LastGap-v0"), eval_freq=eval_freq,
                n_eval_episodes=episodes)
    curve = [(t, e.mean_return, e.success_rate) for t, e in agent.eval_history]
    return {"curve": curve, "wall": time.perf_counter() - start}


def first_at(curve: list[tuple[int, float, float]], rate: float) -> int | None:
    """The first evaluated step whose success is at least ``rate``, or ``None``."""
    return next((t for t, _, success in curve if success >= rate), None)


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--first-seed", type=int, default=2)
    parser.add_argument("--seeds", type=int, default=5)
    parser.add_argument("--total-timesteps", type=int, default=16_384)
    parser.add_argument("--eval-freq", type=int, default=2_048)
    parser.add_argument("--eval-episodes", type=int, default=100)
    parser.add_argument("--pairs", nargs="+", choices=PAIRS, default=list(PAIRS))
    parser.add_argument("--json", type=Path, default=None)
    args = parser.parse_args(argv)
    seeds = range(args.first_seed, args.first_seed + args.seeds)
    print(f"LastGap-v0, {args.total_timesteps} steps, greedy evaluations of "
          f"{args.eval_episodes} episodes every {args.eval_freq} steps")
    print("| pair | seed | final return | final success | first step at ≥ 90 % | wall |")
    print("|---|---:|---:|---:|---:|---:|")
    runs: dict[str, list[dict[str, Any]]] = {pair: [] for pair in args.pairs}
    for seed in seeds:
        for pair in args.pairs:
            result = train(pair, seed, args.total_timesteps, args.eval_freq, args.eval_episodes)
            curve = result["curve"]
            step = first_at(curve, 0.9)
            best = max(curve, key=lambda point: (point[2], point[1]))
            runs[pair].append({"seed": seed, "best_return": best[1], "best_success": best[2],
                               "final_return": curve[-1][1], "final_success": curve[-1][2],
                               "wall_seconds": result["wall"]})
            print(f"| {pair} | {seed} | {curve[-1][1]:.3f} | {curve[-1][2]:.0%} | "
                  f"{'never' if step is None else f'{step:,}'} | {result['wall']:.0f} s |",
                  flush=True)
    if args.json is not None:
        sys.path.insert(0, str(Path(__file__).resolve().parent))
        from records import make_record, write_records

        command = "python benchmarks/last_gap.py " + shlex.join(argv or sys.argv[1:])
        write_records(args.json, [
            make_record(f"hybrid-{pair}", "LastGap-v0", {"steps": args.total_timesteps}, rows,
                        command, None,
                        title=f"{pair.upper().replace('-', '–')} with Platform's blocks on "
                              "LastGap-v0",
                        notes="Best = the best greedy evaluation, final = the last one "
                              f"({args.eval_episodes} episodes every {args.eval_freq} steps).")
            for pair, rows in runs.items()])


if __name__ == "__main__":
    main()
