"""Train the bespoke baselines on Platform and Goal with the published settings and report the
final greedy evaluation.

Usage::

    python benchmarks/baselines.py [--algos pdqn mpdqn paddpg qpamdp] [--envs Platform-v0 Goal-v0]
        [--seeds 3 | --seed-list 1 2 3] [--episodes 20000 | --total-timesteps N]
        [--eval-episodes 1000] [--eval-freq N] [--vanilla] [--preset reference|sarl] [--jobs 1]
        [--out runs/baselines_results.jsonl] [--json PATH]

Each run builds ``make_baseline(algo, env, seed=seed)`` (the reference hyperparameters of
``published_hyperparameters``; ``--vanilla`` drops the Goal features and the hand-made initial
parameters), trains for the episode (default: the published 20000) or step budget, and then
evaluates the greedy policy (ε = 0, no noise, T = 0) for ``--eval-episodes`` episodes on a fresh
environment. Printed per run and aggregated over seeds (mean ± std): the mean evaluation return,
P(goal) on Goal (the fraction of evaluation returns equal to 50, as in the reference), the best
periodic evaluation if ``--eval-freq`` is given, the training steps and the speed (training
steps per wall-clock second and per CPU second; the latter is the fairer number on a shared
machine). Every finished run is appended to ``--out`` as one JSON line, so an interrupted
benchmark keeps its results, and runs already in ``--out`` are skipped. ``--json PATH`` also
writes one record per algorithm and environment as a results file (``benchmarks/records.py``),
the format the docs' results page is generated from.

H-PPO's floor on Moving (the return over 5 seeds, DI-engine's settings)::

    python benchmarks/baselines.py --algos hppo --envs Moving-v0 --total-timesteps 1024000 \\
        --seeds 5 --eval-freq 32000 --eval-episodes 100 --jobs 2 --out runs/hppo_moving.jsonl

Published numbers (mean evaluation return on Platform, P(goal) on Goal): MP-DQN 0.987 / 0.789
(Bester et al. 2019); re-runs in the seed paper (mean best return): P-DQN 0.97 / 22.75, Q-PAMDP
0.76 / -6.72.
"""

from __future__ import annotations

import argparse
import json
import math
import shlex
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path
from typing import Any

import numpy as np
import torch

import pamdp  # noqa: F401  (registers the environments)
from pamdp.baselines import make_baseline
from records import write_records

PUBLISHED = {
    ("mpdqn", "Platform-v0"): "0.987 (Bester et al. 2019)",
    ("mpdqn", "Goal-v0"): "P(goal) 0.789 (Bester et al. 2019)",
    ("pdqn", "Platform-v0"): "0.97 (seed paper, best)",
    ("pdqn", "Goal-v0"): "22.75 (seed paper, best)",
    ("qpamdp", "Platform-v0"): "0.76 (seed paper, best)",
    ("qpamdp", "Goal-v0"): "-6.72 (seed paper, best)",
    ("hppo", "Moving-v0"): "stops at 1.8 (DI-engine's H-PPO configuration)",
}


def run_one(job: dict[str, Any]) -> dict[str, Any]:
    """Train and evaluate one (algorithm, environment, seed)."""
    torch.set_num_threads(1)
    algo, env_id, seed = job["algo"], job["env"], job["seed"]
    agent = make_baseline(
        algo,
        env_id,
        seed=seed,
        device="cpu",
        domain_specific=not job["vanilla"],
        preset=job.get("preset", "reference"),
    )
    kwargs: dict[str, Any] = {}
    if job["eval_freq"]:
        kwargs = {"eval_env": env_id, "eval_freq": job["eval_freq"], "n_eval_episodes": 100}
    start, cpu_start = time.perf_counter(), time.process_time()
    agent.learn(total_timesteps=job["timesteps"], total_episodes=job["episodes"], **kwargs)
    train_seconds = time.perf_counter() - start
    cpu_seconds = time.process_time() - cpu_start
    result = agent.evaluate_episodes(env_id, job["eval_episodes"], seed=seed + 1_000_000)
    returns = result.returns
    best = max((e for _, e in agent.eval_history), key=lambda e: e.mean_return, default=None)
    return {
        **job,
        "steps": agent.num_timesteps,
        "train_episodes": agent.num_episodes,
        "train_seconds": train_seconds,
        "steps_per_second": agent.num_timesteps / train_seconds,
        "steps_per_cpu_second": agent.num_timesteps / max(cpu_seconds, 1e-9),
        "mean_return": float(np.mean(returns)),
        "p_goal": float(np.mean(returns == 50.0)) if env_id.startswith("Goal") else math.nan,
        "success_rate": result.success_rate,
        "best_periodic_return": math.nan if best is None else best.mean_return,
        "best_periodic_success": math.nan if best is None else best.success_rate,
        "last100_train_return": float(np.mean(agent.episode_returns[-100:])),
    }


def _key(row: dict[str, Any]) -> tuple:
    return (
        row["algo"],
        row["env"],
        row["seed"],
        row["episodes"],
        row["timesteps"],
        row["vanilla"],
        row.get("preset", "reference"),
    )


def _fmt(values: list[float]) -> str:
    values = [v for v in values if not math.isnan(v)]
    if not values:
        return "-"
    return f"{np.mean(values):.3f} ± {np.std(values):.3f}"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--algos", nargs="+", default=["pdqn", "mpdqn", "paddpg", "qpamdp"])
    parser.add_argument("--envs", nargs="+", default=["Platform-v0", "Goal-v0"])
    parser.add_argument("--seeds", type=int, default=3, help="seeds 0..N-1")
    parser.add_argument("--seed-list", type=int, nargs="+", help="explicit seeds")
    parser.add_argument("--episodes", type=int, default=None, help="episode budget (20000)")
    parser.add_argument("--total-timesteps", "--timesteps", dest="total_timesteps", type=int,
                        default=None, help="step budget")
    parser.add_argument("--n-eval-episodes", "--eval-episodes", dest="eval_episodes", type=int,
                        default=1000)
    parser.add_argument("--eval-freq", type=int, default=0, help="periodic evaluation (steps)")
    parser.add_argument("--vanilla", action="store_true", help="no domain-specific pieces")
    parser.add_argument("--preset", default="reference", choices=["reference", "sarl"])
    parser.add_argument("--jobs", type=int, default=1, help="parallel processes")
    parser.add_argument("--out", type=Path, default=Path("runs/baselines_results.jsonl"))
    parser.add_argument("--json", type=Path, default=None, metavar="PATH",
                        help="also write the results as a results file (benchmarks/records.py)")
    args = parser.parse_args()
    start = time.perf_counter()
    if args.episodes is None and args.total_timesteps is None:
        args.episodes = 20_000
    seeds = args.seed_list if args.seed_list else list(range(args.seeds))
    done: dict[tuple, dict[str, Any]] = {}
    if args.out.exists():
        for line in args.out.read_text().splitlines():
            if line.strip():
                row = json.loads(line)
                done[_key(row)] = row
    jobs = [
        {
            "algo": a,
            "env": e,
            "seed": s,
            "episodes": args.episodes,
            "timesteps": args.total_timesteps,
            "eval_episodes": args.eval_episodes,
            "eval_freq": args.eval_freq,
            "vanilla": args.vanilla,
            "preset": args.preset,
        }
        for e in args.envs
        for a in args.algos
        for s in seeds
    ]
    todo = [j for j in jobs if _key(j) not in done]
    print(f"{len(jobs)} runs, {len(jobs) - len(todo)} already in {args.out}", flush=True)

    def record(row: dict[str, Any]) -> None:
        done[_key(row)] = row
        args.out.parent.mkdir(parents=True, exist_ok=True)
        with open(args.out, "a", encoding="utf-8") as f:
            f.write(json.dumps(row) + "\n")
        print(
            f"{row['algo']:7s} {row['env']:12s} seed {row['seed']}: return {row['mean_return']:.3f}"
            f" P(goal) {row['p_goal']:.3f}  {row['steps']} steps, {row['train_episodes']} "
            f"episodes, {row['steps_per_second']:.0f} steps/s "
            f"({row.get('steps_per_cpu_second', math.nan):.0f} per CPU second)",
            flush=True,
        )

    if args.jobs > 1:
        with ProcessPoolExecutor(args.jobs) as pool:
            for row in pool.map(run_one, todo):
                record(row)
    else:
        for job in todo:
            record(run_one(job))

    budget = f"{args.episodes} episodes" if args.episodes else f"{args.total_timesteps} steps"
    print(
        f"\nSummary ({budget}, {len(seeds)} seeds, {args.eval_episodes} evaluation episodes"
        f"{', vanilla' if args.vanilla else ''}, {args.preset} settings): mean ± std over seeds"
    )
    print(
        f"{'algo':7s} {'env':12s} {'return':>16s} {'P(goal)':>16s} {'best periodic':>16s} "
        f"{'steps/s':>8s} {'/CPU-s':>7s}  published"
    )
    for e in args.envs:
        for a in args.algos:
            rows = [done[_key(j)] for j in jobs if j["algo"] == a and j["env"] == e]
            print(
                f"{a:7s} {e:12s} {_fmt([r['mean_return'] for r in rows]):>16s} "
                f"{_fmt([r['p_goal'] for r in rows]):>16s} "
                f"{_fmt([r['best_periodic_return'] for r in rows]):>16s} "
                f"{np.mean([r['steps_per_second'] for r in rows]):8.0f} "
                f"{np.mean([r.get('steps_per_cpu_second', math.nan) for r in rows]):7.0f}  "
                f"{PUBLISHED.get((a, e), '')}"
            )
    if args.json is not None:
        write_records(args.json, to_records(args, jobs, done, time.perf_counter() - start))
        print(f"wrote {args.json}")


def to_records(args: argparse.Namespace, jobs: list[dict[str, Any]],
               done: dict[tuple, dict[str, Any]], wall: float) -> list[dict[str, Any]]:
    """One results record per (algorithm, environment) of this benchmark."""
    from records import make_record

    budget = {"episodes": args.episodes} if args.episodes else {"steps": args.total_timesteps}
    command = shlex.join(["python", "benchmarks/baselines.py", *sys.argv[1:]])
    records = []
    for e in args.envs:
        for a in args.algos:
            rows = [done[_key(j)] for j in jobs if j["algo"] == a and j["env"] == e]
            runs = [{"seed": r["seed"], "best_return": r["best_periodic_return"],
                     "best_success": r.get("best_periodic_success"),
                     "final_return": r["mean_return"], "final_success": r.get("success_rate"),
                     "wall_seconds": r["train_seconds"]} for r in rows]
            method = f"{a}-vanilla" if args.vanilla else a
            records.append(make_record(method, e, budget, runs, command, wall))
    return records


if __name__ == "__main__":
    main()
