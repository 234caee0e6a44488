"""Learning quality of a HybridPolicy pair: best and final evaluation return over seeds.

Trains one pair with SB3's defaults on one environment for several seeds (in parallel
processes, one torch thread each), evaluating periodically with the deterministic policy, and
prints the mean ± std and the IQM (with a 95 % stratified-bootstrap interval, Agarwal et al.
2021) of each run's best evaluation (the paper's metric) and final evaluation, with the
success rate (Platform: reaching the right edge; Goal: scoring).

Run: ``python benchmarks/learning.py --env Platform-v0 --pair dqn-sac --seeds 3 --steps 30000``
"""

from __future__ import annotations

import argparse
import multiprocessing
import time

import numpy as np


def train_one(args: tuple) -> dict:
    env_id, pair, seed, steps, eval_freq, n_eval, options = args
    import torch

    torch.set_num_threads(1)
    import pamdp

    discrete, continuous = pair.split("-")
    start = time.perf_counter()
    agent = pamdp.HybridPolicy(env_id, discrete, continuous, seed=seed, **options)
    agent.learn(steps, eval_env=env_id, eval_freq=eval_freq, n_eval_episodes=n_eval)
    wall = time.perf_counter() - start
    curve = [(t, e.mean_return, e.success_rate) for t, e in agent.eval_history]
    return {"seed": seed, "curve": curve, "wall": wall, "steps": agent.num_timesteps}


def iqm(values: np.ndarray) -> float:
    """Interquartile mean (the mean of the middle 50 %, as ``scipy.stats.trim_mean(x, 0.25)``)."""
    values = np.sort(values)
    cut = int(len(values) * 0.25)
    return float(np.mean(values[cut : len(values) - cut]))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--env", default="Platform-v0")
    parser.add_argument("--pair", default="dqn-sac")
    parser.add_argument("--seeds", type=int, default=3)
    parser.add_argument("--steps", type=int, default=30_000)
    parser.add_argument("--eval-freq", type=int, default=2_000)
    parser.add_argument("--eval-episodes", type=int, default=50)
    parser.add_argument("--jobs", type=int, default=2)
    parser.add_argument("--cycle-steps", type=int, default=None)
    parser.add_argument("--stochastic-partner", action="store_true")
    args = parser.parse_args()
    options = {"cycle_steps": args.cycle_steps, "stochastic_partner": args.stochastic_partner}

    jobs = [
        (args.env, args.pair, seed, args.steps, args.eval_freq, args.eval_episodes, options)
        for seed in range(args.seeds)
    ]
    with multiprocessing.get_context("spawn").Pool(args.jobs) as pool:
        runs = pool.map(train_one, jobs)

    best = np.array([max(r for _, r, _ in run["curve"]) for run in runs])
    final = np.array([run["curve"][-1][1] for run in runs])
    best_success = np.array([max(run["curve"], key=lambda c: c[1])[2] for run in runs])
    final_success = np.array([run["curve"][-1][2] for run in runs])
    speed = np.mean([run["steps"] / run["wall"] for run in runs])

    print(f"\n{args.pair.upper()} on {args.env}, {args.steps} PAMDP steps, {args.seeds} seeds, "
          f"{args.eval_episodes} evaluation episodes every {args.eval_freq} steps, "
          f"{speed:.0f} steps/s per run, {options}\n")
    print("| seed | best | final | success (best) | success (final) | wall (min) |")
    print("|---:|---:|---:|---:|---:|---:|")
    for run, b, f, bs, fs in zip(runs, best, final, best_success, final_success):
        print(f"| {run['seed']} | {b:.3f} | {f:.3f} | {bs:.2f} | {fs:.2f} | "
              f"{run['wall'] / 60:.1f} |")
    print()
    print("| metric | mean ± std | IQM |")
    print("|---|---:|---:|")
    for name, values in (("best return", best), ("final return", final),
                         ("success rate (best)", best_success),
                         ("success rate (final)", final_success)):
        std = np.std(values, ddof=1) if len(values) > 1 else float("nan")
        print(f"| {name} | {np.mean(values):.3f} ± {std:.3f} | {iqm(values):.3f} |")


if __name__ == "__main__":
    main()
