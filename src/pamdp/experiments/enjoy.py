"""``pamdp enjoy RUN_DIR``: run a trained agent for a few episodes, and watch or record it."""

from __future__ import annotations

import argparse
import importlib.util
import os
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
from omegaconf import DictConfig, OmegaConf

from pamdp.checks import one_line
from pamdp.experiments.agents import BUILDERS, AgentContext
from pamdp.experiments.config import ConfigError, get_method
from pamdp.experiments.rundir import read_json
from pamdp.save_util import import_object

MODELS = {"best": "best_model.zip", "final": "final_model.zip", "checkpoint": "checkpoint.zip"}
RECORD_FORMATS = (".gif", ".mp4")


class EnjoyError(Exception):
    """A run, model or output that ``pamdp enjoy`` cannot use; the message says why."""


def run_config(run_dir: Path) -> DictConfig:
    """The configuration a run was trained with: ``config.yaml`` (its preset applied), or for
    runs older than presets ``.hydra/config.yaml``.

    :raises EnjoyError: if ``run_dir`` is not a ``pamdp train`` run directory.
    """
    path = run_dir / "config.yaml"
    if not path.exists():
        path = run_dir / ".hydra" / "config.yaml"
    if not path.exists():
        raise EnjoyError(f"{run_dir} is not a pamdp train run directory (no .hydra/config.yaml).")
    return OmegaConf.load(path)


def model_path(run_dir: Path, model: str) -> Path:
    """The model file: ``best``, ``final``, ``checkpoint`` or a path to a saved agent."""
    path = run_dir / MODELS[model] if model in MODELS else Path(model)
    if not path.exists():
        hint = " (the run has not evaluated yet?)" if model in MODELS else ""
        raise EnjoyError(f"No model at {path}{hint}; choose --model from {sorted(MODELS)}.")
    return path


def make_env(cfg: DictConfig, render_mode: str | None) -> gym.Env:
    """One environment of the run, in the run's ``env.wrapper`` (the agent was trained on its
    observations, e.g. Goal's scaled features), rendering in ``render_mode``.

    :raises EnjoyError: if the environment does not support ``render_mode``.
    """
    env_id = cfg.env.id
    kwargs = OmegaConf.to_container(cfg.env.kwargs, resolve=True) or {}
    if render_mode is not None:
        probe = gym.make(env_id, **kwargs)
        modes = list(probe.metadata.get("render_modes", []))
        probe.close()
        if render_mode not in modes:
            action = "recorded" if render_mode == "rgb_array" else "shown"
            raise EnjoyError(
                f"{env_id} cannot render in {render_mode!r} mode (its render modes: "
                f"{modes or 'none'}), so it cannot be {action}."
            )
        kwargs = {**kwargs, "render_mode": render_mode}
    env = gym.make(env_id, **kwargs)
    wrapper = cfg.env.get("wrapper")
    return import_object(wrapper)(env) if wrapper else env


def load_agent(run_dir: Path, model: str) -> tuple[DictConfig, Path, Any]:
    """A run's configuration, the path of its ``model`` (see :func:`model_path`) and that
    model loaded as the run's method (the pair or the baseline its ``summary.json`` names)."""
    cfg = run_config(run_dir)
    path = model_path(run_dir, model)
    algo = (read_json(run_dir / "summary.json") or {}).get("algo", cfg.algo.name)
    return cfg, path, BUILDERS[get_method(algo).kind](AgentContext(cfg, None, path))


def check_output(path: Path) -> None:
    """Fail early on an output file that cannot be written.

    :raises EnjoyError: for an unknown extension, or MP4 without ``imageio-ffmpeg``.
    """
    if path.suffix.lower() not in RECORD_FORMATS:
        raise EnjoyError(f"--record {path}: the file must end in .gif or .mp4.")
    if importlib.util.find_spec("imageio") is None:
        raise EnjoyError("--record needs imageio: pip install 'pamdp[experiments]'.")
    if path.suffix.lower() == ".mp4" and importlib.util.find_spec("imageio_ffmpeg") is None:
        raise EnjoyError(
            "Writing .mp4 needs imageio-ffmpeg, which is not installed (pip install "
            "imageio-ffmpeg); record a .gif instead, e.g. --record "
            f"{path.with_suffix('.gif')}."
        )


def write_video(path: Path, frames: Sequence[np.ndarray], fps: float) -> None:
    """Write ``frames`` as a GIF or MP4 (atomically: aside, then renamed)."""
    import imageio.v3 as iio

    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.stem}.tmp{path.suffix}")
    if path.suffix.lower() == ".gif":
        iio.imwrite(tmp, np.stack(frames), duration=1000.0 / fps, loop=0)
    else:
        iio.imwrite(tmp, np.stack(frames), fps=fps, macro_block_size=1)
    os.replace(tmp, path)


def play(
    agent: Any,
    env: gym.Env,
    episodes: int,
    seed: int | None,
    deterministic: bool,
    record: bool,
) -> tuple[list[float], list[bool | None], list[np.ndarray]]:
    """Run ``episodes`` episodes; returns their returns, successes (``None`` if the
    environment does not say) and, if ``record``, the ``rgb_array`` frames."""
    returns: list[float] = []
    successes: list[bool | None] = []
    frames: list[np.ndarray] = []
    for episode in range(episodes):
        obs, info = env.reset(seed=None if seed is None else seed + episode)
        if record:
            frames.append(np.asarray(env.render()))
        total, done = 0.0, False
        while not done:
            action, _ = agent.predict(obs, deterministic=deterministic)
            obs, reward, terminated, truncated, info = env.step(action)
            total += float(reward)
            done = terminated or truncated
            if record:
                frames.append(np.asarray(env.render()))
        returns.append(total)
        successes.append(bool(info["is_success"]) if "is_success" in info else None)
    return returns, successes, frames


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="pamdp enjoy",
        description="Run a trained agent of a `pamdp train` run directory for a few episodes, "
        "print the returns, and optionally show (--render human) or record (--record) them.",
    )
    parser.add_argument("run_dir", type=Path, help="the run directory (holds .hydra/ and models)")
    parser.add_argument(
        "--model",
        default="best",
        help="best (default), final, checkpoint, or the path of a saved agent",
    )
    parser.add_argument("--episodes", type=int, default=5, help="number of episodes (default 5)")
    parser.add_argument("--seed", type=int, default=0, help="seed of the first episode's reset")
    parser.add_argument(
        "--stochastic", action="store_true", help="sample actions instead of acting greedily"
    )
    parser.add_argument("--render", choices=["human"], help="show the episodes in a window")
    parser.add_argument(
        "--record", type=Path, metavar="OUT.gif|OUT.mp4", help="record the episodes to a file"
    )
    parser.add_argument("--fps", type=float, default=None, help="frames per second of --record")
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """``pamdp enjoy``; returns the exit status."""
    parser = _parser()
    args = parser.parse_args(argv)
    if args.episodes < 1:
        parser.error(f"--episodes must be at least 1, got {args.episodes}")
    if args.render and args.record:
        parser.error("choose one of --render and --record")
    try:
        if args.record is not None:
            check_output(args.record)
        cfg, path, agent = load_agent(args.run_dir, args.model)
        render_mode = "rgb_array" if args.record is not None else args.render
        env = make_env(cfg, render_mode)
        try:
            returns, successes, frames = play(
                agent, env, args.episodes, args.seed, not args.stochastic, args.record is not None
            )
        finally:
            env.close()
        if args.record is not None:
            fps = args.fps or env.metadata.get("render_fps") or 30
            write_video(args.record, frames, float(fps))
    except (EnjoyError, ConfigError, ValueError, gym.error.Error) as e:
        print(f"pamdp enjoy: error: {one_line(e, with_type=False)}", file=sys.stderr)
        return 1
    print(f"{cfg.env.id}, {path.name}, {len(returns)} episodes:")
    for i, (ret, success) in enumerate(zip(returns, successes)):
        note = "" if success is None else ("  success" if success else "  no success")
        print(f"  episode {i}: return {ret:.3f}{note}")
    known = [s for s in successes if s is not None]
    rate = f", success rate {np.mean(known):.0%}" if known else ""
    print(f"mean return {np.mean(returns):.3f} ± {np.std(returns):.3f}{rate}")
    if args.record is not None:
        print(f"Recorded {len(frames)} frames to {args.record}")
    return 0
