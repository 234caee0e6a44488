"""Goal's edge bands: the first kick a trained pair makes, what it is worth, and what its
critic believes it is worth.

Episodes that start with the player near an edge (Goal-v0 starts at ``(0, y0)``, ``y0`` uniform
in ``[-15, 15]``) are where the DQN–SAC pair loses most (``benchmarks/goal_starts.py``). A
kick-to aims at ``(x, x)`` (its second parameter has no effect, as in the original), so the only
choice of a kick is ``x``. For each run's final model this script plays greedy episodes from
starts in a band of ``y0`` (``--band``, default ``10 15``: reset seeds from ``--first-seed``, the
first ``--episodes`` whose ``y0`` falls in it) and prints P(goal), the agent's own first kick,
how much SAC varies it and how many kicks its plays make before they shoot; then, for a grid
of ``x`` (``--grid``) and for the kick the continuous agent would choose itself (whatever the
discrete agent chose), P(goal) when the first action is that kick and the pair plays on
greedily (or, with ``--continuation exploring``, as the continuous agent's turns saw it at the
end of training), beside the continuous agent's critic (the smallest of its Q-values, or TQC's
truncated mean, in learning units: reward / 50) for that first kick, averaged over the same
starts:

    python benchmarks/goal_first_kick.py runs/verify-block/Goal-v0/hybrid-dqn-sac/seed38*
    python benchmarks/goal_first_kick.py RUN --band -15 -10 --grid 2 4 6 8 10 12 14
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

import numpy as np

from critic_opinion import critic_values
from goal_plays import band_seeds

GRID = (0.5, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0)
KICK = 0


def prior_layer(env: Any) -> Any:
    """The run's ``ParameterPrior`` wrapper, or ``None`` if it acts without a prior."""
    from pamdp.wrappers.parameter_prior import ParameterPrior

    while env is not None:
        if isinstance(env, ParameterPrior):
            return env
        env = getattr(env, "env", None)
    return None


def agent_parameters(agent: Any, env: Any, obs: np.ndarray, x: float) -> np.ndarray:
    """The agent's normalised parameters (``[-1, 1]^P``) that execute a kick to ``(x, x)`` in
    ``obs``: its own parameters, with the kick's first one set so that, through the run's
    prior if it has one, the environment receives ``x``."""
    layout, i = agent.layout, agent.layout.slices[KICK].start
    _, params = agent.predict(obs, deterministic=True)[0]
    flat = np.array(layout.join(params), np.float64)
    flat[i] = x
    normalized = np.array(layout.to_normalized(flat), np.float64)
    layer = prior_layer(env)
    if layer is not None:  # the prior executes tanh(atanh(u) + atanh(c)): invert it
        limit = 1 - 1e-6
        centre = np.clip(layer.prior(obs)[i], -limit, limit)
        normalized[i] = np.tanh(np.arctanh(np.clip(normalized[i], -limit, limit))
                                - np.arctanh(centre))
    return normalized


def executed_kick(agent: Any, env: Any, action: Any) -> float:
    """The ``x`` the environment receives for the agent's kick-to ``action`` in its current
    state."""
    layer = prior_layer(env)
    executed = layer.action(action) if layer is not None else action
    return float(agent.layout.join(executed[1])[agent.layout.slices[KICK].start])


def greedy(agent: Any) -> Any:
    """The pair as it is evaluated: both agents greedy."""
    return lambda obs: agent.predict(obs, deterministic=True)[0]


def exploring(agent: Any, seed: int = 0) -> Any:
    """The pair as the continuous agent's turns see it at the end of training: the discrete
    agent's own exploration (DQN's final ε), the run's ``partner_epsilon`` at the end, and the
    continuous agent sampling its parameters."""
    discrete, continuous = agent.models["discrete"], agent.models["continuous"]
    epsilon, layout, rng = agent._partner_epsilon(0.0), agent.layout, np.random.default_rng(seed)

    def act(obs: np.ndarray) -> Any:
        seen = agent._observation_for("discrete", obs[None])
        k = int(np.asarray(discrete.predict(seen, deterministic=False)[0]).reshape(-1)[0])
        if rng.random() < epsilon:
            k = int(rng.integers(layout.n_actions))
        seen = agent._parameter_observation(obs[None], np.array([k]))
        params = np.asarray(continuous.predict(seen, deterministic=False)[0])[0]
        return layout.action(k, layout.to_env(params))

    return act


def play(
    agent: Any, env: Any, seed: int, first: np.ndarray | None, then: Any
) -> tuple[bool, float | None, int]:
    """One episode from reset ``seed`` played by ``then`` (:func:`greedy` or
    :func:`exploring`); ``first``: normalised parameters of a kick-to that replaces the first
    action. Returns whether it scored, the ``x`` of the agent's own greedy first action if
    that is a kick (else ``None``), and how many kicks came before the episode's first shot
    (or its end)."""
    layout = agent.layout
    obs, _ = env.reset(seed=seed)
    own = agent.predict(obs, deterministic=True)[0]
    own_kick = executed_kick(agent, env, own) if int(own[0]) == KICK else None
    action = own if first is None else layout.action(KICK, layout.to_env(first))
    done, info, kicks, shot = False, {}, 0, False
    while not done:
        shot = shot or int(action[0]) != KICK
        kicks += not shot
        obs, _, terminated, truncated, info = env.step(action)
        done = terminated or truncated
        if not done:
            action = then(obs)
    return bool(info["is_success"]), own_kick, kicks


def plays(episodes: list[tuple[bool, float | None, int]]) -> str:
    """How many of ``episodes`` (of :func:`play`) made 0, 1, 2 and 3 or more kicks before their
    first shot, and how many of those scored."""
    counts = []
    for n, name in enumerate(("a shot at once", "one kick", "two kicks", "three or more")):
        scored = [goal for goal, _, kicks in episodes if min(kicks, 3) == n]
        counts.append(f"{name} {len(scored)} ({sum(scored)} scored)")
    return ", ".join(counts)


def kick_observation(agent: Any, obs: np.ndarray) -> np.ndarray:
    """The continuous agent's observation of ``obs`` with a kick-to chosen, as it sees it."""
    return agent._parameter_observation(obs[None], np.array([KICK]))


def own_kick(agent: Any, obs: np.ndarray) -> np.ndarray:
    """The continuous agent's normalised parameters for a kick-to in ``obs`` (greedy)."""
    seen = kick_observation(agent, obs)
    return np.asarray(agent.models["continuous"].predict(seen, deterministic=True)[0][0],
                      np.float64)


def kick_spread(agent: Any, obs: np.ndarray) -> float:
    """The pre-tanh standard deviation of a SAC (or TQC) agent's kick ``x`` in ``obs``, the
    spread of the kicks it tries there; NaN for other agents."""
    import torch

    actor = getattr(agent.models["continuous"], "actor", None)
    if not hasattr(actor, "get_action_dist_params"):
        return float("nan")
    seen = kick_observation(agent, obs)
    with torch.no_grad():
        _, log_std, _ = actor.get_action_dist_params(torch.as_tensor(seen, dtype=torch.float32))
    return float(log_std[0, agent.layout.slices[KICK].start].exp())


def critic_value(agent: Any, obs: np.ndarray, normalized: np.ndarray) -> float:
    """The continuous agent's critic for the kick-to parameters ``normalized`` in ``obs``: the
    smallest of its Q-values, or TQC's truncated mean."""
    return float(critic_values(agent.models["continuous"], kick_observation(agent, obs),
                               normalized[None])[0])


def main(argv: list[str] | None = None) -> None:
    import torch

    from pamdp.envs.goal import HALF_PITCH_WIDTH
    from pamdp.experiments.enjoy import load_agent, make_env

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("run_dirs", nargs="+", type=Path)
    parser.add_argument("--episodes", type=int, default=100)
    parser.add_argument("--first-seed", type=int, default=3_000_000)
    parser.add_argument("--band", nargs=2, type=float, default=(10.0, 15.0),
                        metavar=("LOW", "HIGH"), help="starts with LOW <= y0 < HIGH")
    parser.add_argument("--grid", nargs="+", type=float, default=list(GRID),
                        help="the x of the forced first kicks")
    parser.add_argument("--continuation", choices=("greedy", "exploring"), default="greedy",
                        help="how the pair plays on after the first kick (default: greedy, as "
                             "evaluated; exploring: as the continuous agent's turns see it)")
    args = parser.parse_args(argv)
    low, high = args.band
    if not -HALF_PITCH_WIDTH <= low < high <= HALF_PITCH_WIDTH:
        parser.error(f"--band needs -{HALF_PITCH_WIDTH:g} <= LOW < HIGH <= {HALF_PITCH_WIDTH:g} "
                     f"(where Goal-v0 starts), got {low:g} {high:g}")
    band = f"{low:g} <= y0 < {high:g}"
    torch.set_num_threads(1)
    for run_dir in args.run_dirs:
        cfg, _, agent = load_agent(run_dir, "final")
        env = make_env(cfg, None)
        seeds = band_seeds(low, high, args.episodes, args.first_seed)
        as_evaluated = greedy(agent)
        then = as_evaluated if args.continuation == "greedy" else exploring(agent)
        own_play = [play(agent, env, s, None, as_evaluated) for s in seeds]
        kicks = [x for _, x, _ in own_play if x is not None]
        spread = np.mean([kick_spread(agent, env.reset(seed=s)[0]) for s in seeds])
        print(f"\n{run_dir}: {len(seeds)} starts with {band}, P(goal) "
              f"{np.mean([scored for scored, _, _ in own_play]):.2f}, shoots first "
              f"{1 - len(kicks) / len(seeds):.0%}, first kick x "
              f"{np.mean(kicks) if kicks else float('nan'):.2f} (mean), its pre-tanh standard "
              f"deviation {spread:.2f}")
        print(f"Kicks before the first shot: {plays(own_play)}")
        print(f"| first kick to (x, x) | P(goal), then {args.continuation} | critic |")
        print("|---:|---:|---:|")
        for x in args.grid:
            scored, values = [], []
            for s in seeds:
                obs, _ = env.reset(seed=s)
                first = agent_parameters(agent, env, obs, x)
                values.append(critic_value(agent, obs, first))
                scored.append(play(agent, env, s, first, then)[0])
            print(f"| {x:g} | {np.mean(scored):.2f} | {np.mean(values):+.3f} |", flush=True)
        scored, values, xs = [], [], []
        for s in seeds:
            obs, _ = env.reset(seed=s)
            first = own_kick(agent, obs)
            values.append(critic_value(agent, obs, first))
            xs.append(executed_kick(agent, env, agent.layout.action(
                KICK, agent.layout.to_env(first))))
            scored.append(play(agent, env, s, first, then)[0])
        print(f"| its own (x {np.mean(xs):.2f}, {np.min(xs):.2f}–{np.max(xs):.2f}) | "
              f"{np.mean(scored):.2f} | {np.mean(values):+.3f} |", flush=True)
        env.close()


if __name__ == "__main__":
    main()
