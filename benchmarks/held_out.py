"""Evaluate the models that finished runs kept on episodes that no evaluation during training saw.

A run's "best" figure is the best of its periodic evaluations, so it is biased upwards: it was
chosen on those very episodes. The best model (``best_model.zip``, what ``pamdp enjoy`` plays by
default) deserves an unbiased figure of its own, and so does the final one. This script plays
each kept model greedily on ``--episodes`` episodes, each reset with its own seed from
``--first-seed`` on (one million by default; the evaluations during training continue one
stream of the evaluation environment instead), and prints one row per run:

    python benchmarks/held_out.py multirun/race-moving/Moving-v0/*/seed*

With ``--json OUT`` it also writes the rows as JSON. The default of 1,000 episodes is there
because 100 are too few for a mean return: on Moving the return of a success is about the
starting distance plus 1, and the mean starting distance of 100 episodes has a standard error of
about 0.05.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any

import numpy as np


def held_out(run_dir: Path, model: str, episodes: int, first_seed: int) -> dict[str, Any]:
    """Mean return and success rate of ``run_dir``'s ``model`` (best or final) over
    ``episodes`` greedy episodes reset from ``first_seed``, ``first_seed + 1``, ..."""
    import torch

    from pamdp.experiments.enjoy import load_agent, make_env, play

    torch.set_num_threads(1)
    cfg, _, agent = load_agent(run_dir, model)
    env = make_env(cfg, None)
    try:
        returns, successes, _ = play(agent, env, episodes, first_seed, True, False)
    finally:
        env.close()
    known = [s for s in successes if s is not None]
    return {"mean_return": float(np.mean(returns)),
            "success_rate": float(np.mean(known)) if known else None}


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("run_dirs", nargs="+", type=Path)
    parser.add_argument("--episodes", type=int, default=1000)
    parser.add_argument("--first-seed", type=int, default=1_000_000)
    parser.add_argument("--json", type=Path, default=None)
    args = parser.parse_args(argv)
    rows = []
    print("| run | seed | last evaluation (success) | best evaluation (success) | "
          "best model, held out (success) | final model, held out (success) |")
    print("|---|---:|---:|---:|---:|---:|")
    for run_dir in args.run_dirs:
        summary = json.loads((run_dir / "summary.json").read_text())
        if summary.get("status") != "finished":
            print(f"{run_dir}: not finished ({summary.get('status')}), skipped", file=sys.stderr)
            continue
        row = {"run_dir": str(run_dir), "env": summary["env"], "seed": summary["seed"],
               "final_return": summary["final_mean_return"],
               "final_success": summary["final_success_rate"],
               "best_return": summary["best_mean_return"],
               "best_success": summary["best_success_rate"],
               **{f"{model}_model_held_out": held_out(run_dir, model, args.episodes,
                                                      args.first_seed)
                  for model in ("best", "final")}}
        rows.append(row)

        def cell(ret: float, success: float | None) -> str:
            return f"{ret:.3f} ({'—' if success is None else f'{success:.0%}'})"

        print(f"| {run_dir} | {row['seed']} | {cell(row['final_return'], row['final_success'])} "
              f"| {cell(row['best_return'], row['best_success'])} | "
              + " | ".join(cell(row[f"{m}_model_held_out"]["mean_return"],
                                row[f"{m}_model_held_out"]["success_rate"])
                           for m in ("best", "final")) + " |", flush=True)
    if args.json is not None:
        args.json.write_text(json.dumps({"episodes": args.episodes, "first_seed": args.first_seed,
                                         "command": "python benchmarks/held_out.py "
                                         + " ".join(sys.argv[1:] if argv is None else argv),
                                         "runs": rows}, indent=1) + "\n")


if __name__ == "__main__":
    main()
