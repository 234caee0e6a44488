"""Does a trained pair leave value that its own critic sees? A pair played three ways.

The discrete agent chooses ``k`` and the continuous agent its parameters, each by its own
estimate. The continuous agent's critic (SAC's or TQC's) values ``(s, k, parameters)``, so it
has an opinion on both halves. This script plays each run's model (``--model final`` by
default) greedily on ``--episodes`` episodes that no evaluation during training saw (reset
seeds from ``--first-seed`` on), three ways:

- **as trained**: what :meth:`pamdp.HybridPolicy.predict` plays;
- **critic's choice**: ``k`` is the one whose greedy parameters the critic values most,
  ``argmax_k Q(s, k, mu(s, k))``, instead of the discrete agent's;
- **critic's parameters**: the discrete agent's ``k``, with the parameters the critic values
  most among the actor's mean and ``--samples`` draws from its policy.

If either beats the trained play, one half of the pair is behind what the other has learned; if
neither does, the two agree, and what the pair lacks is a better play that neither has seen::

    python benchmarks/critic_opinion.py runs/verify-block/Goal-v0/hybrid-dqn-sac/seed38*

A critic's value is the smallest of SAC's Q-values, or TQC's truncated mean. Pairs whose
continuous agent has no such critic, or whose critic does not see ``k``
(``include_action=False``), are skipped.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path
from typing import Any

import numpy as np

from greedy_gap import discrete_choice, load_pair, pair_parser, pair_runs, success_rate

WAYS = ("as trained", "critic's choice", "critic's parameters")


def critic_values(model: Any, seen: np.ndarray, normalized: np.ndarray) -> np.ndarray:
    """The critic of a SAC or TQC ``model`` for each row of ``seen`` (its observations) and
    ``normalized`` (its actions, in ``[-1, 1]``): the smallest Q-value, or TQC's truncated
    mean (in the units it learned in)."""
    import torch

    with torch.no_grad():
        values = model.critic(torch.as_tensor(seen, dtype=torch.float32),
                              torch.as_tensor(normalized, dtype=torch.float32))
    if isinstance(values, torch.Tensor):  # TQC: (n, critics, quantiles)
        pooled = torch.sort(values.reshape(len(seen), -1), dim=1).values
        kept = pooled.shape[1] - model.top_quantiles_to_drop_per_net * values.shape[1]
        return pooled[:, :kept].mean(dim=1).numpy()
    return torch.min(torch.cat(values, dim=1), dim=1).values.numpy()


def has_opinion(agent: Any) -> bool:
    """Whether ``agent``'s continuous agent has a critic that sees ``k`` and an actor that
    samples (SAC, TQC)."""
    model = agent.models["continuous"]
    return agent.include_action and hasattr(model, "critic") and hasattr(
        getattr(model, "actor", None), "action_dist")


def act(agent: Any, obs: np.ndarray, way: str, samples: int) -> Any:
    """One greedy PAMDP action of ``agent`` in ``obs``, played ``way`` (one of :data:`WAYS`)."""
    import torch

    if way == WAYS[0]:
        return agent.predict(obs, deterministic=True)[0]
    batch, _ = agent._observation_batch(obs)
    model, n_actions = agent.models["continuous"], agent.layout.n_actions
    if way == WAYS[1]:
        seen = agent._parameter_observation(np.repeat(batch, n_actions, 0), np.arange(n_actions))
        means = model.policy.scale_action(model.predict(seen, deterministic=True)[0])
        k = int(np.argmax(critic_values(model, seen, means)))
        normalized = means[k]
    else:
        k = discrete_choice(agent, batch, deterministic=True)
        seen = agent._parameter_observation(batch, np.array([k]))
        mean = model.policy.scale_action(model.predict(seen, deterministic=True)[0])
        with torch.no_grad():
            drawn = model.actor(torch.as_tensor(np.repeat(seen, samples, 0), dtype=torch.float32),
                                deterministic=False).numpy()
        candidates = np.concatenate([mean, drawn])
        values = critic_values(model, np.repeat(seen, len(candidates), 0), candidates)
        normalized = candidates[int(np.argmax(values))]
    parameters = agent.layout.to_env(model.policy.unscale_action(normalized[None]))
    agent.layout.check_finite(k, parameters[0], "the continuous agent")
    return agent.layout.action(k, parameters[0])


def success_rates(run_dir: Path, model: str, episodes: int, first_seed: int,
                  samples: int) -> list[float]:
    import torch

    agent, env = load_pair(run_dir, model)
    torch.manual_seed(first_seed)  # the actor's draws: the same figures every time
    try:
        if not has_opinion(agent):
            raise LookupError(f"{type(agent.models['continuous']).__name__} has no critic of "
                              "(s, k, parameters) and sampling actor")
        return [success_rate(env, lambda obs, way=way: act(agent, obs, way, samples), episodes,
                             first_seed) for way in WAYS]
    finally:
        env.close()


def main(argv: list[str] | None = None) -> None:
    parser = pair_parser(__doc__.splitlines()[0], 1000, 1_000_000)
    parser.add_argument("--samples", type=int, default=16)
    args = parser.parse_args(argv)
    if args.samples < 1:
        parser.error(f"--samples must be at least 1, got {args.samples}")
    print(f"Success over {args.episodes} episodes from seed {args.first_seed}, {args.model} "
          f"model; the critic's parameters are the best of the mean and {args.samples} draws")
    print("| run | seed | " + " | ".join(WAYS) + " |")
    print("|---|---:|" + "---:|" * len(WAYS))
    rows = []
    for run_dir, summary in pair_runs(args.run_dirs):
        try:
            rates = success_rates(run_dir, args.model, args.episodes, args.first_seed,
                                  args.samples)
        except LookupError as error:
            print(f"{run_dir}: {error}, skipped", file=sys.stderr)
            continue
        rows.append({"run_dir": str(run_dir), "seed": summary["seed"],
                     **dict(zip(WAYS, rates))})
        print(f"| {run_dir} | {summary['seed']} | " + " | ".join(f"{r:.3f}" for r in rates)
              + " |", flush=True)
    if args.json is not None:
        args.json.write_text(json.dumps({"model": args.model, "episodes": args.episodes,
                                         "first_seed": args.first_seed,
                                         "samples": args.samples, "runs": rows},
                                        indent=1) + "\n")


if __name__ == "__main__":
    main()
