"""How well fixed plays score on Goal, by where the episode starts: a yardstick for learners.

A trained Goal agent loses most of its episodes near the edges of the start line
(``benchmarks/goal_starts.py``). This script asks what is possible there without learning:
for each band of ``y0`` it plays every *open-loop* play of one to three actions (shoot; kick-to
then shoot; kick-to, kick-to, then shoot) over a grid of parameters from the same starts, and
prints the best plays' P(goal). The best of many plays on the same starts is partly luck, so the
best play of three actions is scored again on ``--check-starts`` other starts of the band. A
play does not look at the state after its first action, so these figures are floors under what
a closed-loop policy can reach, not ceilings:

    python benchmarks/goal_plays.py --starts 30 --check-starts 200

Kick-to's target is ``(x, x)`` (Goal reads only its first parameter, as the original does), so
the grids run over ``x`` and the shot's height ``h``. Every play of a band replays the same
reset seeds, so plays are compared on the same starts.
"""

from __future__ import annotations

import argparse
import itertools
from collections.abc import Sequence

import numpy as np

BANDS = ((-15.0, -10.0), (-10.0, -5.0), (-5.0, 0.0), (0.0, 5.0), (5.0, 10.0), (10.0, 13.5),
         (13.5, 15.0))
KICK, SHOOT = 0, 1


def band_seeds(low: float, high: float, n: int, first_seed: int) -> list[int]:
    """The first ``n`` reset seeds from ``first_seed`` on whose ``y0`` is in ``[low, high)``."""
    from pamdp.envs.goal import GoalEnv

    env, seeds, seed = GoalEnv(), [], first_seed
    while len(seeds) < n:
        env.reset(seed=seed)
        if low <= env.state_vector()[1] < high:
            seeds.append(seed)
        seed += 1
    return seeds


def scores(seed: int, play: Sequence[tuple[int, float]]) -> bool:
    """Whether ``play``, a list of ``(action, parameter)`` ending in a shot, scores from the
    start of ``seed``."""
    from pamdp.envs.goal import GoalEnv

    env = GoalEnv()
    env.reset(seed=seed)
    for action, value in play:
        params = [np.zeros(2, np.float32), np.zeros(1, np.float32), np.zeros(1, np.float32)]
        params[action][0] = value
        _, _, terminated, truncated, info = env.step((action, tuple(params)))
        if terminated or truncated:
            return bool(info["is_success"])
    raise ValueError(f"the play {play} did not end its episode: a play must end in a shot")


def plays(kicks: np.ndarray, shots: np.ndarray) -> list[tuple[tuple[int, float], ...]]:
    """Every play of one to three actions, ending in a shot, over the grids."""
    out: list[tuple[tuple[int, float], ...]] = [((SHOOT, h),) for h in shots]
    out += [((KICK, x), (SHOOT, h)) for x, h in itertools.product(kicks, shots)]
    out += [((KICK, x1), (KICK, x2), (SHOOT, h))
            for x1, x2, h in itertools.product(kicks, kicks, shots)]
    return out


def describe(play: Sequence[tuple[int, float]]) -> str:
    return ", ".join(f"kick-to {v:g}" if a == KICK else f"shoot {v:g}" for a, v in play)


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--starts", type=int, default=30, help="starts per band")
    parser.add_argument("--check-starts", type=int, default=200,
                        help="other starts a band on which the best play is scored again")
    parser.add_argument("--first-seed", type=int, default=0)
    parser.add_argument("--kick-step", type=float, default=1.0, help="grid step of kick-to's x")
    parser.add_argument("--kick-max", type=float, default=12.0)
    parser.add_argument("--shot-step", type=float, default=2.0, help="grid step of the shot's h")
    args = parser.parse_args(argv)
    kicks = np.arange(0.0, args.kick_max + 1e-9, args.kick_step)
    shots = np.arange(-7.0, 7.0 + 1e-9, args.shot_step)
    candidates = plays(kicks, shots)
    print(f"Goal-v0: the best of {len(candidates)} open-loop plays, {args.starts} starts a band")
    print("| y0 | best shot at once | best of two actions | best of three actions | that play | "
          "that play, other starts |")
    print("|---|---:|---:|---:|---|---:|")
    for low, high in BANDS:
        seeds = band_seeds(low, high, args.starts, args.first_seed)
        best: dict[int, tuple[float, tuple[tuple[int, float], ...]]] = {}
        for play in candidates:
            p = float(np.mean([scores(seed, play) for seed in seeds]))
            if p > best.get(len(play), (-1.0, ()))[0]:
                best[len(play)] = (p, play)
        others = band_seeds(low, high, args.check_starts, args.first_seed + 1_000_000)
        check = float(np.mean([scores(seed, best[3][1]) for seed in others]))
        print(f"| [{low:g}, {high:g}) | {best[1][0]:.2f} | {best[2][0]:.2f} | {best[3][0]:.2f} | "
              f"{describe(best[3][1])} | {check:.2f} |", flush=True)


if __name__ == "__main__":
    main()
