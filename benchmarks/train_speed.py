"""Training speed of HybridPolicy: PAMDP steps per second and where the time goes.

For each pair and number of environments, trains for a fixed budget with a preset
(:mod:`pamdp.presets`; ``--preset none`` for SB3's defaults), optionally with some SB3 keyword
arguments changed (``--continuous-kwargs '{"train_freq": 2}'``), and splits the wall time into

- **env**: inside the PAMDP environments' ``step``/``reset``;
- **SB3**: inside the two SB3 learners (rollout collection, gradient steps) and the
  partners' ``predict`` calls, i.e. the agents' own cost;
- **framework**: everything else: the views (building actions, one-hot, caching) and the
  hand-overs between turns. This is pamdp's overhead.

Run: ``python benchmarks/train_speed.py [--total-timesteps 4096] [--pairs ppo-sac dqn-sac]
[--n-envs 1 4] [--preset tuned|paper|none] [--discrete-kwargs JSON] [--continuous-kwargs JSON]``
"""

from __future__ import annotations

import argparse
import json
import time
from collections.abc import Callable
from typing import Any

import gymnasium as gym
import torch

import pamdp
from pamdp.hybrid.views import DiscreteView, LivePamdp, ParameterView


class Timer:
    def __init__(self) -> None:
        self.seconds = 0.0

    def wrap(self, fn: Callable[..., Any]) -> Callable[..., Any]:
        def timed(*args: Any, **kwargs: Any) -> Any:
            start = time.perf_counter()
            try:
                return fn(*args, **kwargs)
            finally:
                self.seconds += time.perf_counter() - start

        return timed


class TimedEnv(gym.Wrapper):
    timer = Timer()

    def step(self, action):
        return self.timer.wrap(self.env.step)(action)

    def reset(self, **kwargs):
        return self.timer.wrap(self.env.reset)(**kwargs)


def measure(
    env_id: str,
    pair: str,
    n_envs: int,
    steps: int,
    seed: int,
    preset: str = "tuned",
    overrides: dict[str, dict[str, Any]] | None = None,
) -> dict[str, float]:
    from pamdp.presets import load_preset

    settings = load_preset(env_id, pair, preset)
    kwargs = settings.policy_kwargs(**(overrides or {}))
    make_env = settings.env_factory()
    TimedEnv.timer = Timer()
    agent = pamdp.HybridPolicy(
        lambda: TimedEnv(make_env()), n_envs=n_envs, seed=seed, **kwargs
    )
    views, partners, learn = Timer(), Timer(), Timer()
    for view in agent.views.values():
        view.partner = partners.wrap(view.partner)
    originals = (DiscreteView.step_wait, ParameterView.step_wait, LivePamdp.step)
    DiscreteView.step_wait = views.wrap(DiscreteView.step_wait)
    ParameterView.step_wait = views.wrap(ParameterView.step_wait)
    for model in agent.models.values():
        model.learn = learn.wrap(model.learn)
    try:
        start = time.perf_counter()
        agent.learn(steps)
        wall = time.perf_counter() - start
    finally:
        DiscreteView.step_wait, ParameterView.step_wait, LivePamdp.step = originals
        agent.close()
    env = TimedEnv.timer.seconds
    view_overhead = views.seconds - env - partners.seconds
    framework = view_overhead + (wall - learn.seconds)
    return {
        "steps/s": agent.num_timesteps / wall,
        "env": env / wall,
        "sb3": (learn.seconds - views.seconds + partners.seconds) / wall,
        "framework": framework / wall,
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--env", default="Platform-v0")
    parser.add_argument("--pairs", nargs="+", default=["ppo-sac", "dqn-sac"])
    parser.add_argument("--preset", default="tuned", choices=("tuned", "paper", "none"))
    parser.add_argument("--discrete-kwargs", type=json.loads, default={})
    parser.add_argument("--continuous-kwargs", type=json.loads, default={})
    parser.add_argument("--n-envs", nargs="+", type=int, default=[1, 4])
    parser.add_argument("--total-timesteps", "--steps", dest="total_timesteps", type=int,
                        default=4096)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--threads", type=int, default=1)
    args = parser.parse_args()
    torch.set_num_threads(args.threads)
    overrides = {"discrete": args.discrete_kwargs, "continuous": args.continuous_kwargs}
    changed = {k: v for k, v in overrides.items() if v}
    print(f"{args.env}, preset={args.preset} {changed or ''}, {args.total_timesteps} PAMDP steps "
          "per row, "
          f"{args.threads} torch thread(s)\n")
    print("| pair | n_envs | PAMDP steps/s | env | SB3 agents | framework |")
    print("|---|---:|---:|---:|---:|---:|")
    for pair in args.pairs:
        for n_envs in args.n_envs:
            r = measure(args.env, pair, n_envs, args.total_timesteps, args.seed, args.preset,
                        overrides)
            print(
                f"| {pair.upper()} | {n_envs} | {r['steps/s']:.0f} | {r['env']:.0%} | "
                f"{r['sb3']:.0%} | {r['framework']:.1%} |",
                flush=True,
            )


if __name__ == "__main__":
    main()
