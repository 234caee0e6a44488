"""Which half of a pair loses success when it acts greedily: a trained pair played four ways.

A pair is trained with both agents sampling (or one, by ``partner_exploration``) and evaluated
greedily. When its greedy success falls below its sampled success, the question is which half
is to blame. This script plays each run's model (``--model final`` by default) on
``--episodes`` episodes that no evaluation during training saw (reset seeds from
``--first-seed`` on), four ways: both halves greedy, the discrete choice sampled, the parameters
sampled, and both sampled. It prints one row per run::

    python benchmarks/greedy_gap.py multirun/race-moving/Moving-v0/hybrid/seed31*

Only pairs (``algo=hybrid``) have two halves to tell apart; other runs are skipped.
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import numpy as np

#: (discrete choice greedy, parameters greedy), in the order of the printed columns.
WAYS = ((True, True), (False, True), (True, False), (False, False))


def load_pair(run_dir: Path, model: str) -> tuple[Any, Any]:
    """The run's :class:`pamdp.HybridPolicy` ``model`` and one environment as it trained in."""
    import torch

    from pamdp.experiments.enjoy import load_agent, make_env

    torch.set_num_threads(1)
    cfg, _, agent = load_agent(run_dir, model)
    return agent, make_env(cfg, None)


def discrete_choice(agent: Any, batch: np.ndarray, deterministic: bool) -> int:
    """The discrete agent's ``k`` for a batch of one observation, greedy or sampled."""
    seen = agent._observation_for("discrete", batch)
    return int(np.asarray(agent.models["discrete"].predict(seen, deterministic)[0]).reshape(-1)[0])


def act(agent: Any, obs: np.ndarray, greedy_choice: bool, greedy_parameters: bool) -> Any:
    """One PAMDP action of ``agent``, each half greedy or sampled (as :meth:`predict` does with
    one flag for both)."""
    batch, _ = agent._observation_batch(obs)
    k = discrete_choice(agent, batch, greedy_choice)
    normalized = agent.models["continuous"].predict(
        agent._parameter_observation(batch, np.array([k])), deterministic=greedy_parameters)
    parameters = agent.layout.to_env(np.asarray(normalized[0]).reshape(1, -1))
    return agent.layout.action(k, parameters[0])


def success_rate(env: Any, policy: Callable[[np.ndarray], Any], episodes: int,
                 first_seed: int) -> float:
    """The success rate of ``policy`` (an observation to a PAMDP action) in ``env`` over
    ``episodes`` episodes reset from ``first_seed``, ``first_seed + 1``, ..."""
    successes = []
    for episode in range(episodes):
        obs, info = env.reset(seed=first_seed + episode)
        done = False
        while not done:
            obs, _, terminated, truncated, info = env.step(policy(obs))
            done = terminated or truncated
        successes.append(bool(info.get("is_success", False)))
    return float(np.mean(successes))


def success_rates(run_dir: Path, model: str, episodes: int, first_seed: int) -> list[float]:
    agent, env = load_pair(run_dir, model)
    try:
        return [success_rate(env, lambda obs, c=c, p=p: act(agent, obs, c, p), episodes,
                             first_seed) for c, p in WAYS]
    finally:
        env.close()


def pair_parser(description: str, episodes: int, first_seed: int) -> argparse.ArgumentParser:
    """The command line of a script that plays the pairs of run directories."""
    parser = argparse.ArgumentParser(description=description)
    parser.add_argument("run_dirs", nargs="+", type=Path)
    parser.add_argument("--model", default="final", choices=["final", "best"])
    parser.add_argument("--episodes", type=int, default=episodes)
    parser.add_argument("--first-seed", type=int, default=first_seed)
    parser.add_argument("--json", type=Path, default=None)
    return parser


def pair_runs(run_dirs: list[Path]) -> Iterator[tuple[Path, dict[str, Any]]]:
    """Each run directory of a pair with its summary; other runs are skipped, with a word."""
    for run_dir in run_dirs:
        summary = json.loads((run_dir / "summary.json").read_text())
        if summary.get("discrete") is None:
            print(f"{run_dir}: not a pair ({summary.get('algo')}), skipped", file=sys.stderr)
            continue
        yield run_dir, summary


def main(argv: list[str] | None = None) -> None:
    args = pair_parser(__doc__.splitlines()[0], 200, 3_000_000).parse_args(argv)
    print(f"Success over {args.episodes} episodes from seed {args.first_seed}, {args.model} model")
    print("| run | seed | both greedy | choice sampled | parameters sampled | both sampled |")
    print("|---|---:|---:|---:|---:|---:|")
    rows = []
    for run_dir, summary in pair_runs(args.run_dirs):
        rates = success_rates(run_dir, args.model, args.episodes, args.first_seed)
        rows.append({"run_dir": str(run_dir), "seed": summary["seed"],
                     **{f"choice_{'greedy' if c else 'sampled'}_parameters_"
                        f"{'greedy' if p else 'sampled'}": r for (c, p), r in zip(WAYS, rates)}})
        print(f"| {run_dir} | {summary['seed']} | "
              + " | ".join(f"{r:.0%}" for r in rates) + " |", flush=True)
    if args.json is not None:
        args.json.write_text(json.dumps({"model": args.model, "episodes": args.episodes,
                                         "first_seed": args.first_seed, "runs": rows},
                                        indent=1) + "\n")


if __name__ == "__main__":
    main()
