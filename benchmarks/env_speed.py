"""Single-process speed of the benchmark environments under a uniform random policy.

Usage::

    python benchmarks/env_speed.py [--steps N] [--env Platform-v0 Goal-v0 ...] [--seed S]

Each environment is made with ``gym.make`` (so with its registered wrappers), its action space is
seeded, and it is driven by ``action_space.sample()`` with a reset at the end of every episode.
Two rates are reported: the environment's own (time spent in ``step`` and ``reset``) and the whole
loop's (including Gymnasium's ``sample()``, which is slow for nested ``Tuple`` spaces). Frames
are the simulator's sub-steps, read from ``info["frames"]`` (Platform and Goal; Moving and
Sliding have none). The speed-ups compare with the single-process rates of the original
implementations; Moving and Sliding are compared with the floor the project sets for a Python
step of their size instead (their originals need the old ``gym``).
"""

from __future__ import annotations

import argparse
import time
from dataclasses import dataclass

import gymnasium as gym

import pamdp  # noqa: F401  (registers the environments)

#: Steps per second of the original implementations (uniform random policy, single process).
ORIGINAL_STEPS_PER_SECOND = {"Platform-v0": 306.0, "Goal-v0": 602.0}
#: Environment steps per second each port should reach here (uniform random policy).
STEPS_PER_SECOND_FLOOR = {"Moving-v0": 20_000.0, "Sliding-v0": 20_000.0}
DEFAULT_ENVS = ("Platform-v0", "Goal-v0", "Moving-v0", "Sliding-v0")
WARMUP_STEPS = 200


@dataclass
class SpeedResult:
    """Throughput of one environment."""

    env_id: str
    steps: int
    episodes: int
    frames: int | None  # None: the environment reports no frames
    env_seconds: float
    loop_seconds: float

    @property
    def steps_per_second(self) -> float:
        return self.steps / self.env_seconds

    @property
    def frames_per_second(self) -> float | None:
        return None if self.frames is None else self.frames / self.env_seconds

    @property
    def loop_steps_per_second(self) -> float:
        return self.steps / self.loop_seconds


def measure(env_id: str, n_steps: int, seed: int = 0) -> SpeedResult:
    """Run ``n_steps`` uniformly random steps of ``env_id`` and time them.

    :param env_id: a registered environment id.
    :param n_steps: number of timed ``step`` calls (episodes are reset as they end).
    :param seed: seed of the environment's first reset and of its action space.
    :return: the step, episode and frame counts and the elapsed times.
    """
    env = gym.make(env_id)
    env.action_space.seed(seed)
    env.reset(seed=seed)
    for _ in range(WARMUP_STEPS):
        _, _, terminated, truncated, _ = env.step(env.action_space.sample())
        if terminated or truncated:
            env.reset()
    env.reset()

    clock = time.perf_counter
    episodes = frames = 0
    has_frames = False
    env_seconds = 0.0
    loop_start = clock()
    for _ in range(n_steps):
        action = env.action_space.sample()
        start = clock()
        _, _, terminated, truncated, info = env.step(action)
        if terminated or truncated:
            env.reset()
            episodes += 1
        env_seconds += clock() - start
        if "frames" in info:
            frames += info["frames"]
            has_frames = True
    loop_seconds = clock() - loop_start
    env.close()
    return SpeedResult(
        env_id, n_steps, episodes, frames if has_frames else None, env_seconds, loop_seconds
    )


def markdown_table(results: list[SpeedResult]) -> str:
    """The results as a Markdown table, with speed-ups over the originals."""
    lines = [
        "| env | steps/s | frames/s | speed-up | steps/s with sampling | speed-up with sampling |",
        "|---|---:|---:|---:|---:|---:|",
    ]
    for r in results:
        original = ORIGINAL_STEPS_PER_SECOND.get(r.env_id)
        speedup = f"{r.steps_per_second / original:.1f}x" if original else "n/a"
        loop_speedup = f"{r.loop_steps_per_second / original:.1f}x" if original else "n/a"
        fps = "—" if r.frames_per_second is None else f"{r.frames_per_second:,.0f}"
        lines.append(
            f"| {r.env_id} | {r.steps_per_second:,.0f} | {fps} | {speedup} "
            f"| {r.loop_steps_per_second:,.0f} | {loop_speedup} |"
        )
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=20_000, help="timed steps per environment")
    parser.add_argument(
        "--env", nargs="+", default=list(DEFAULT_ENVS), help="environment ids"
    )
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args(argv)

    results = []
    for env_id in args.env:
        if env_id not in gym.envs.registry:
            print(f"skipping {env_id}: not registered")
            continue
        try:
            results.append(measure(env_id, args.steps, args.seed))
        except (ImportError, AttributeError) as e:
            # Registered, but its implementation is not there (yet).
            print(f"skipping {env_id}: cannot be made ({type(e).__name__}: {e})")
    if results:
        print(f"\n{args.steps} uniformly random steps per environment, single process:\n")
        print(markdown_table(results))
        for r in results:
            line = f"\n{r.env_id}: {r.episodes} episodes"
            if r.frames is not None:
                line += f", {r.frames / r.steps:.1f} frames/step"
            floor = STEPS_PER_SECOND_FLOOR.get(r.env_id)
            if floor is not None:
                verdict = "reached" if r.steps_per_second >= floor else "NOT reached"
                line += f"; floor {floor:,.0f} steps/s {verdict}"
            print(line)


if __name__ == "__main__":
    main()
