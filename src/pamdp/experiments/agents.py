"""Building the agent of a run from its configuration, or restoring it from a checkpoint: one
builder per kind of method (:data:`pamdp.experiments.methods.METHODS`)."""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from pathlib import Path
from typing import Any, Protocol

from omegaconf import DictConfig, OmegaConf

from pamdp.experiments.config import ConfigError, get_method, sb3_kwargs
from pamdp.experiments.methods import Kind


class Agent(Protocol):
    """What the runner needs from an agent (:class:`pamdp.HybridPolicy` is one)."""

    @property
    def num_timesteps(self) -> int: ...

    def learn(self, total_timesteps: int, **kwargs: Any) -> Any: ...

    def save(self, path: str | Path) -> None: ...

    def predict(self, observation: Any, deterministic: bool = True) -> tuple[Any, Any]: ...

    def close(self) -> None: ...


@dataclasses.dataclass(frozen=True)
class AgentContext:
    """Everything a builder (:data:`BUILDERS`) may use.

    :param cfg: the run's configuration (:class:`~pamdp.experiments.config.TrainConfig`).
    :param env: a function making one environment of the run, or ``None`` when the agent is
        only loaded to act (``pamdp enjoy``).
    :param checkpoint: a file written by the agent's ``save`` to restore from, or ``None`` to
        build a new agent.
    :param tensorboard_log: directory for TensorBoard logs, or ``None``.
    :param monitor_dir: directory for the training episodes' ``Monitor`` CSVs, or ``None``.
    """

    cfg: DictConfig
    env: Callable[[], Any] | None
    checkpoint: Path | None
    tensorboard_log: str | None = None
    monitor_dir: str | None = None


def make_hybrid(ctx: AgentContext) -> Agent:
    """Build or restore a :class:`pamdp.HybridPolicy` from the run's configuration."""
    from pamdp.hybrid import HybridPolicy

    cfg = ctx.cfg
    if ctx.env is None:
        return HybridPolicy.load(ctx.checkpoint, device=cfg.device)
    common = {
        "n_envs": cfg.n_envs,
        "seed": cfg.seed,
        "device": cfg.device,
        "tensorboard_log": ctx.tensorboard_log,
        "verbose": cfg.verbose,
    }
    if ctx.checkpoint is not None:
        return HybridPolicy.load(ctx.checkpoint, env=ctx.env, monitor_dir=ctx.monitor_dir, **common)
    turn_steps = cfg.turn_steps
    if turn_steps is not None and not isinstance(turn_steps, int):
        turn_steps = tuple(turn_steps)
    coordination = {
        key: OmegaConf.to_container(cfg[key]) if OmegaConf.is_config(cfg[key]) else cfg[key]
        for key in ("partner_exploration", "partner_epsilon", "reward_scale", "normalize",
                    "share_experience", "greedy_targets")
        if cfg[key] is not None
    }
    return HybridPolicy(
        ctx.env,
        discrete=(cfg.discrete.name, sb3_kwargs(cfg.discrete.kwargs)),
        continuous=(cfg.continuous.name, sb3_kwargs(cfg.continuous.kwargs)),
        turn_steps=turn_steps,
        include_action=cfg.include_action,
        monitor_dir=ctx.monitor_dir,
        **coordination,
        **common,
    )


def make_baseline(ctx: AgentContext) -> Agent:
    """Build or restore a baseline (:mod:`pamdp.baselines`) with the published
    hyperparameters for the run's environment, updated by ``algo.kwargs``
    (``domain_specific: false`` selects the vanilla variant)."""
    from pamdp.baselines import BASELINES, BaselineAgent, published_hyperparameters

    cfg = ctx.cfg
    if ctx.checkpoint is not None:
        return BaselineAgent.load(ctx.checkpoint, env=ctx.env, device=cfg.device)
    overrides = sb3_kwargs(cfg.algo.kwargs)
    domain_specific = bool(overrides.pop("domain_specific", True))
    hyperparameters = published_hyperparameters(
        cfg.algo.name, cfg.env.id, domain_specific=domain_specific
    )
    hyperparameters.update(overrides)
    cls = BASELINES[cfg.algo.name]
    try:
        return cls(ctx.env, seed=cfg.seed, device=cfg.device, verbose=cfg.verbose,
                   **hyperparameters)
    except TypeError as e:
        raise ConfigError(f"algo.kwargs: invalid argument for {cls.__name__}: {e}") from e


#: How each kind of method is built.
BUILDERS: dict[Kind, Callable[[AgentContext], Agent]] = {
    "hybrid": make_hybrid,
    "baseline": make_baseline,
}


def build_agent(ctx: AgentContext) -> Agent:
    """The agent of the run ``ctx.cfg``: new, or restored from ``ctx.checkpoint``.

    :raises ConfigError: for an unknown method or an invalid argument of a baseline.
    """
    return BUILDERS[get_method(ctx.cfg.algo.name).kind](ctx)
