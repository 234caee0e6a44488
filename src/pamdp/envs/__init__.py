"""Benchmark PAMDP environments, registered with Gymnasium on ``import pamdp``."""

from __future__ import annotations

import importlib

import gymnasium as gym

#: The paper's benchmark domains, in its order (reports list them first).
BENCHMARKS = ("Platform-v0", "Goal-v0")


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
    # Our own task, without a preset: the check of the defaults on a domain nobody tuned for.
    # The smallest PAMDP with Platform's last-gap failure, for learning tests of coordination.
    if "LastGap-v0" not in registered:
        gym.register(id="LastGap-v0", entry_point="pamdp.envs.last_gap:LastGapEnv")
    if "Navigation-v0" not in registered:
        gym.register(id="Navigation-v0", entry_point="pamdp.envs.navigation:NavigationEnv")


def find_spec(env_id: str) -> gym.envs.registration.EnvSpec:
    """``gym.spec(env_id)``, also for the ``"module:EnvId"`` ids ``gym.make`` accepts: the
    module is imported first, so that an environment it registers is found.

    :raises gymnasium.error.Error: if no such environment is registered.
    :raises ImportError: if the module cannot be imported.
    """
    module, _, name = env_id.rpartition(":")
    if module:
        importlib.import_module(module)
    return gym.spec(name)


def success_name(env_id: str) -> str | None:
    """What an environment calls the rate of its ``info["is_success"]`` (Goal-v0:
    ``"P(goal)"``), read from its class's ``metadata["success_name"]`` without making it;
    ``None`` if it does not say or ``env_id`` is not registered."""
    try:
        creator = gym.envs.registration.load_env_creator(find_spec(env_id).entry_point)
    except (gym.error.Error, ImportError, AttributeError, ValueError):
        return None
    name = getattr(creator, "metadata", {}).get("success_name")
    return name if isinstance(name, str) else None
