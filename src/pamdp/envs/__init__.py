"""Benchmark PAMDP environments, registered with Gymnasium on ``import pamdp``."""

from __future__ import annotations

import gymnasium as gym


def register_envs() -> None:
    """Register the benchmark environments (idempotent)."""
    registered = gym.envs.registry
    if "Platform-v0" not in registered:
        # The original registration wraps Platform in a 200-step TimeLimit.
        gym.register(
            id="Platform-v0",
            entry_point="pamdp.envs.platform:PlatformEnv",
            max_episode_steps=200,
        )
    if "Goal-v0" not in registered:
        # No max_episode_steps: Goal ends itself on its 100th step (see GoalEnv).
        gym.register(id="Goal-v0", entry_point="pamdp.envs.goal:GoalEnv")
    # No max_episode_steps: a TimeLimit of 200 would cut the original's 201st (time-out) step.
    if "Moving-v0" not in registered:
        gym.register(id="Moving-v0", entry_point="pamdp.envs.moving:MovingEnv")
    if "Sliding-v0" not in registered:
        gym.register(id="Sliding-v0", entry_point="pamdp.envs.moving:SlidingEnv")
    if "PamdpBandit-v0" not in registered:
        gym.register(id="PamdpBandit-v0", entry_point="pamdp.envs.bandit:ContextualBanditEnv")
