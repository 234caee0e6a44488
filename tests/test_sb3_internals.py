"""The Stable-Baselines3 internals :class:`pamdp.HybridPolicy` relies on, tested on SB3 alone.

``HybridPolicy`` hands the live environments over between turns by setting ``_last_obs``,
``_last_original_obs`` and ``_last_episode_starts``, and runs schedules over the whole run by
replacing ``_update_current_progress_remaining`` (which sets ``_current_progress_remaining``).
If an SB3 release changes any of them, a test here fails and names the internal, so that the
``stable-baselines3<2.10`` pin can be lifted with confidence (or the code adapted).
"""

from __future__ import annotations

import inspect
import io

import numpy as np
import pytest
import stable_baselines3
from stable_baselines3 import DQN, PPO, SAC

SB3 = f"stable-baselines3 {stable_baselines3.__version__}"


def relied_on(internal: str, what: str) -> str:
    return f"{SB3}: HybridPolicy relies on {internal} ({what}), which has changed."


@pytest.mark.slow
def test_the_progress_hook_keeps_its_signature_and_feeds_the_schedules() -> None:
    hook = "BaseAlgorithm._update_current_progress_remaining"
    signature = inspect.signature(DQN._update_current_progress_remaining)
    assert list(signature.parameters) == ["self", "num_timesteps", "total_timesteps"], (
        relied_on(hook, "called as (num_timesteps, total_timesteps)")
    )
    model = DQN("MlpPolicy", "CartPole-v1", learning_starts=1_000, seed=0)
    calls = []

    def hold_at_start(num_timesteps: int, total_timesteps: int) -> None:
        calls.append(num_timesteps)
        model._current_progress_remaining = 1.0

    model._update_current_progress_remaining = hold_at_start
    model.learn(64)
    assert calls, relied_on(hook, "called by learn as an instance attribute")
    assert model.exploration_rate == model.exploration_initial_eps, relied_on(
        "BaseAlgorithm._current_progress_remaining", "what DQN's exploration schedule reads"
    )
    try:
        model.save(io.BytesIO(), exclude=["_update_current_progress_remaining"])
    except Exception as e:  # pragma: no cover - only on an SB3 change
        pytest.fail(relied_on(hook, f"excluded from save: {e}"))


@pytest.mark.slow
@pytest.mark.parametrize(("cls", "env"), [(DQN, "CartPole-v1"), (SAC, "Pendulum-v1")])
def test_off_policy_learn_continues_from_last_obs(cls: type, env: str) -> None:
    model = cls("MlpPolicy", env, learning_starts=1_000, seed=0)
    model.learn(1)
    handed_over = np.full_like(model._last_obs, 0.125)
    model._last_obs = handed_over.copy()
    model._last_original_obs = handed_over.copy()
    position = model.replay_buffer.pos
    model.learn(1, reset_num_timesteps=False)
    stored = model.replay_buffer.observations[position]
    assert np.array_equal(stored, handed_over), relied_on(
        f"{cls.__name__}._last_obs / _last_original_obs",
        "learn(reset_num_timesteps=False) steps on from them and stores them",
    )


@pytest.mark.slow
def test_on_policy_learn_continues_from_last_obs_and_episode_starts() -> None:
    model = PPO("MlpPolicy", "CartPole-v1", n_steps=32, batch_size=32, n_epochs=1, seed=0)
    model.learn(32)
    handed_over = np.full_like(model._last_obs, 0.125)
    model._last_obs = handed_over.copy()
    model._last_episode_starts = np.zeros_like(model._last_episode_starts)
    model.learn(32, reset_num_timesteps=False)
    buffer = model.rollout_buffer  # flattened by training: row 0 is the first step of env 0
    assert np.array_equal(buffer.observations[0], handed_over[0]), relied_on(
        "PPO._last_obs", "learn(reset_num_timesteps=False) collects from it"
    )
    assert np.ravel(buffer.episode_starts[0]).tolist() == [0.0], relied_on(
        "PPO._last_episode_starts", "the first step's episode start in the rollout"
    )

