"""Learning quality of a HybridPolicy pair: best and final evaluation return over seeds.

Trains one pair with a preset (:mod:`pamdp.presets`: ``tuned``, ``paper`` or ``none``) on one
environment for several seeds (in parallel processes, one torch thread each), evaluating
periodically with the deterministic policy, then once more for ``--final-episodes`` episodes.
Prints, per run and as mean ± std and IQM over runs, the best periodic evaluation (the paper's
metric) and the final evaluation, each with its success rate (Platform: reaching the right
edge; Goal: scoring, P(goal)), the first step with ≥ 90 % success and the wall time.
``--json PATH`` also writes them as a results file (``benchmarks/records.py``), the format the
docs' results page is generated from.

``--journal PATH`` appends each finished run to a JSON-lines file and skips the runs it
already holds, so a long study resumes where it stopped (``--first-seed 100`` for seeds that no
choice used).

Run: ``python benchmarks/learning.py --env Platform-v0 --pair ppo-sac --seeds 5``
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import multiprocessing
import shlex
import sys
import time
from pathlib import Path

import numpy as np


def train_one(args: tuple) -> dict:
    (env_id, pair, seed, steps, eval_freq, n_eval, n_final, preset_name, preset_file,
     env_wrapper, options, agent_kwargs) = args
    import torch

    torch.set_num_threads(1)
    import pamdp

    start = time.perf_counter()

    def report(policy, timesteps, evaluation) -> bool:
        print(f"seed {seed} step {timesteps} return {evaluation.mean_return:.3f} "
              f"success {evaluation.success_rate:.2f} "
              f"wall {time.perf_counter() - start:.0f}s", file=sys.stderr, flush=True)
        return True

    from pamdp.presets import load_preset

    preset = load_preset(env_id, pair, preset_name, path=preset_file)
    if env_wrapper is not None:
        preset = dataclasses.replace(preset, env_wrapper=env_wrapper or None)
    kwargs = {**preset.policy_kwargs(**agent_kwargs), **options}
    make_env = preset.env_factory()
    agent = pamdp.HybridPolicy(make_env, seed=seed, **kwargs)
    agent.learn(steps, eval_env=make_env, eval_freq=eval_freq, n_eval_episodes=n_eval,
                callback=report)
    wall = time.perf_counter() - start
    final = agent.evaluate_episodes(make_env(), n_final, seed=20_000 + seed)
    curve = [(t, e.mean_return, e.success_rate) for t, e in agent.eval_history]
    return {"seed": seed, "curve": curve, "wall": wall, "steps": agent.num_timesteps,
            "final": (final.mean_return, final.success_rate)}


def read_journal(path: Path, settings: str) -> dict[int, dict]:
    """The runs of ``path`` (``--journal``) trained with ``settings``, by seed."""
    if not path.exists():
        return {}
    runs = {}
    for number, line in enumerate(path.read_text(encoding="utf-8").splitlines(), start=1):
        try:
            run = json.loads(line)
        except json.JSONDecodeError:
            print(f"{path}, line {number}: not JSON (a run cut short while writing?); "
                  "it is trained again", file=sys.stderr)
            continue
        if run.pop("settings", None) == settings:
            runs[run["seed"]] = run
    return runs


def iqm(values: np.ndarray) -> float:
    """Interquartile mean (the mean of the middle 50 %, as ``scipy.stats.trim_mean(x, 0.25)``)."""
    values = np.sort(values)
    cut = int(len(values) * 0.25)
    return float(np.mean(values[cut : len(values) - cut]))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--env", default="Platform-v0")
    parser.add_argument("--pair", default="ppo-sac")
    parser.add_argument("--preset", default="tuned",
                        choices=("tuned", "experimental", "paper", "none"),
                        help="hyperparameters (pamdp.presets); explicit kwargs below win")
    parser.add_argument("--preset-file", default=None,
                        help="read the tuned preset from this file (e.g. a study's best.yaml)")
    parser.add_argument("--seeds", type=int, default=3)
    parser.add_argument("--first-seed", type=int, default=0)
    parser.add_argument("--total-timesteps", "--steps", dest="total_timesteps", type=int,
                        default=None,
                        help="PAMDP steps per run (default: the preset's budget, else 30000)")
    parser.add_argument("--eval-freq", type=int, default=5_000)
    parser.add_argument("--n-eval-episodes", "--eval-episodes", dest="eval_episodes", type=int,
                        default=50)
    parser.add_argument("--final-episodes", type=int, default=100,
                        help="greedy episodes of the final evaluation after training")
    parser.add_argument("--jobs", type=int, default=2)
    parser.add_argument("--env-wrapper", default=None,
                        help="'module:callable' wrapping every environment instead of the "
                             "preset's env_wrapper ('' for none)")
    parser.add_argument("--options", type=json.loads, default={},
                        help='HybridPolicy keyword arguments as JSON, e.g. \'{"n_envs": 2}\'')
    parser.add_argument("--discrete-kwargs", type=json.loads, default={},
                        help="SB3 keyword arguments of the discrete agent, as JSON")
    parser.add_argument("--continuous-kwargs", type=json.loads, default={},
                        help="SB3 keyword arguments of the continuous agent, as JSON")
    parser.add_argument("--json", type=Path, default=None, metavar="PATH",
                        help="also write the runs as a results file (benchmarks/records.py)")
    parser.add_argument("--journal", type=Path, default=None, metavar="PATH",
                        help="append each finished run to this JSON-lines file and skip the "
                             "runs it already holds (same settings and seed): a long study "
                             "resumes where it stopped, across sessions")
    args = parser.parse_args()
    start = time.perf_counter()
    from pamdp.presets import load_preset

    preset = load_preset(args.env, args.pair, args.preset, path=args.preset_file)
    steps = args.total_timesteps or preset.total_timesteps or 30_000
    agent_kwargs = {"discrete": args.discrete_kwargs, "continuous": args.continuous_kwargs}
    jobs = [
        (args.env, args.pair, seed, steps, args.eval_freq, args.eval_episodes,
         args.final_episodes, args.preset, args.preset_file, args.env_wrapper, args.options,
         agent_kwargs)
        for seed in range(args.first_seed, args.first_seed + args.seeds)
    ]
    settings = json.dumps([job[:2] + job[3:] for job in jobs[:1]], sort_keys=True, default=str)
    done = read_journal(args.journal, settings) if args.journal else {}
    todo = [job for job in jobs if job[2] not in done]
    with multiprocessing.get_context("spawn").Pool(args.jobs) as pool:
        for run in pool.imap_unordered(train_one, todo):
            done[run["seed"]] = run
            if args.journal:
                with args.journal.open("a", encoding="utf-8") as journal:
                    journal.write(json.dumps({"settings": settings, **run}) + "\n")
    runs = [done[job[2]] for job in jobs]

    best = np.array([max(r for _, r, _ in run["curve"]) for run in runs])
    best_success = np.array([max(run["curve"], key=lambda c: c[1])[2] for run in runs])
    final = np.array([run["final"][0] for run in runs])
    final_success = np.array([run["final"][1] for run in runs])
    speed = np.mean([run["steps"] / run["wall"] for run in runs])
    explicit = {k: v for k, v in (("options", args.options), *agent_kwargs.items()) if v}
    if args.env_wrapper is not None:
        explicit["env_wrapper"] = args.env_wrapper or None

    source = f" ({args.preset_file})" if args.preset_file and args.preset == "tuned" else ""
    print(f"\n{args.pair.upper()} on {args.env}, preset={args.preset}{source} {explicit or ''}, "
          f"{steps} PAMDP steps, {args.seeds} seeds; best of the periodic evaluations "
          f"({args.eval_episodes} episodes every {args.eval_freq} steps), final = "
          f"{args.final_episodes} greedy episodes after training; {speed:.0f} steps/s per run "
          f"({args.jobs} runs at a time)\n")
    print("| seed | best return | success (best) | final return | final success | "
          "first ≥ 0.9 success at | wall (min) |")
    print("|---:|---:|---:|---:|---:|---:|---:|")
    for run, b, bs, f, fs in zip(runs, best, best_success, final, final_success):
        first = next((f"{t:,}" for t, _, sr in run["curve"] if sr >= 0.9), "—")
        print(f"| {run['seed']} | {b:.3f} | {bs:.2f} | {f:.3f} | {fs:.3f} | {first} | "
              f"{run['wall'] / 60:.1f} |")
    print()
    print("| metric | mean ± std | IQM |")
    print("|---|---:|---:|")
    for name, values in (("best return", best), ("success rate (best)", best_success),
                         ("final return", final), ("final success rate", final_success)):
        std = np.std(values, ddof=1) if len(values) > 1 else float("nan")
        print(f"| {name} | {np.mean(values):.3f} ± {std:.3f} | {iqm(values):.3f} |")
    print(f"\nruns with final success ≥ 0.9: {int(np.sum(final_success >= 0.9))} of {len(runs)}")
    if args.json is not None:
        from records import make_record, write_records

        rows = [{"seed": run["seed"], "best_return": b, "best_success": bs, "final_return": f,
                 "final_success": fs, "wall_seconds": run["wall"]}
                for run, b, bs, f, fs in zip(runs, best, best_success, final, final_success)]
        command = shlex.join(["python", "benchmarks/learning.py", *sys.argv[1:]])
        record = make_record(f"hybrid-{args.pair}", args.env, {"steps": steps}, rows, command,
                             time.perf_counter() - start)
        write_records(args.json, [record])
        print(f"wrote {args.json}")


if __name__ == "__main__":
    main()
