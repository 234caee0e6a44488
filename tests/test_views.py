"""The two views: their transitions are the PAMDP's, under the same seed and actions."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from stable_baselines3.common.env_util import make_vec_env
from stable_baselines3.common.vec_env import SubprocVecEnv

import pamdp
from pamdp.hybrid.targets import TARGET_OBSERVATION
from pamdp.spaces import check_pamdp_action_space

SEED = 3


def base_envs(env_id: str, n: int) -> tuple[list[gym.Env], np.ndarray]:
    """``n`` plain environments, reset as SB3 seeds a VecEnv, and their first observations."""
    envs = [gym.make(env_id) for _ in range(n)]
    return envs, np.stack([env.reset(seed=SEED + i)[0] for i, env in enumerate(envs)])


def step_base(envs, actions):
    """Step plain environments with SB3's auto-reset convention."""
    out = []
    for env, action in zip(envs, actions):
        obs, reward, terminated, truncated, _ = env.step(action)
        terminal = None
        if terminated or truncated:
            terminal = obs
            obs, _ = env.reset()
        out.append((obs, reward, terminated or truncated, terminal))
    return out


@pytest.mark.parametrize("env_id", ["Platform-v0", "Goal-v0", "PamdpBandit-v0"])
def test_discrete_view_transitions_are_the_pamdps(env_id):
    n = 2
    discrete_view, _ = pamdp.make_views(make_vec_env(env_id, n, seed=SEED))
    layout = check_pamdp_action_space(discrete_view.live.venv.action_space)
    rng = np.random.default_rng(0)
    fixed = rng.uniform(-1, 1, layout.dim)
    discrete_view.partner = lambda obs: np.tile(fixed, (len(obs), 1))
    envs, first = base_envs(env_id, n)
    obs = discrete_view.reset()
    np.testing.assert_array_equal(obs, first)
    for _ in range(40):
        ks = rng.integers(0, layout.n_actions, n)
        obs, rewards, dones, infos = discrete_view.step(ks)
        expected = step_base(envs, [layout.action(k, layout.to_env(fixed)) for k in ks])
        for i, (e_obs, e_reward, e_done, e_terminal) in enumerate(expected):
            np.testing.assert_array_equal(obs[i], e_obs)
            assert rewards[i] == pytest.approx(e_reward, rel=1e-6, abs=1e-7)
            assert dones[i] == e_done
            if e_done:
                np.testing.assert_array_equal(infos[i]["terminal_observation"], e_terminal)


@pytest.mark.parametrize("env_id", ["Platform-v0", "PamdpBandit-v0"])
def test_parameter_view_transitions_are_the_pamdps(env_id):
    n = 2
    _, parameter_view = pamdp.make_views(make_vec_env(env_id, n, seed=SEED))
    layout = parameter_view.live.layout
    n_actions = layout.n_actions

    def partner(states):  # a deterministic, state-dependent discrete choice
        return (np.floor(np.abs(states).sum(axis=1) * 7) % n_actions).astype(int)

    parameter_view.partner = partner
    envs, first = base_envs(env_id, n)
    rng = np.random.default_rng(1)
    obs = parameter_view.reset()
    np.testing.assert_array_equal(obs[:, :-n_actions], first)
    assert obs.shape == (n, envs[0].observation_space.shape[0] + n_actions)
    for _ in range(40):
        states = obs[:, :-n_actions]
        ks = partner(states)
        np.testing.assert_array_equal(obs[:, -n_actions:], np.eye(n_actions)[ks])
        thetas = rng.uniform(-1.2, 1.2, (n, layout.normalized_space().shape[0]))
        obs, rewards, dones, infos = parameter_view.step(thetas)
        expected = step_base(envs, [layout.action(k, layout.to_env(t)) for k, t in zip(ks, thetas)])
        for i, (e_obs, e_reward, e_done, e_terminal) in enumerate(expected):
            np.testing.assert_array_equal(obs[i, :-n_actions], e_obs)
            assert rewards[i] == pytest.approx(e_reward, rel=1e-6, abs=1e-7)
            assert dones[i] == e_done
            if e_done:
                terminal = infos[i]["terminal_observation"]
                np.testing.assert_array_equal(terminal[:-n_actions], e_terminal)
                # The next decision's k, as the partner would choose it in the final state.
                k_final = partner(e_terminal[None])[0]
                np.testing.assert_array_equal(terminal[-n_actions:], np.eye(n_actions)[k_final])


def test_parameter_view_puts_the_target_partners_k_in_the_targets_next_observation():
    _, parameter_view = pamdp.make_views(make_vec_env("PamdpBandit-v0", 2, seed=SEED))
    rng = np.random.default_rng(0)
    parameter_view.partner = lambda states: rng.integers(3, size=len(states))  # exploring

    def greedy(states):
        return (np.floor(np.abs(states).sum(axis=1) * 7) % 3).astype(int)

    parameter_view.target_partner = greedy
    obs, ended, explored_differs = parameter_view.reset(), 0, False
    for _ in range(30):
        obs, _, dones, infos = parameter_view.step(rng.uniform(-1, 1, (2, 2)))
        for i, info in enumerate(infos):
            final = info["terminal_observation"] if dones[i] else obs[i]
            target = info[TARGET_OBSERVATION]
            np.testing.assert_array_equal(target[:-3], final[:-3])  # the same next state
            np.testing.assert_array_equal(target[-3:], np.eye(3)[greedy(final[None, :-3])[0]])
            explored_differs |= not np.array_equal(target[-3:], final[-3:])
        ended += int(dones.sum())
    assert ended > 0 and explored_differs  # the view acts on the exploring partner's k


def test_parameter_view_without_the_action_one_hot():
    _, parameter_view = pamdp.make_views(make_vec_env("Platform-v0", 1), include_action=False)
    parameter_view.partner = lambda obs: np.zeros(len(obs), int)
    assert parameter_view.observation_space == gym.make("Platform-v0").observation_space
    assert parameter_view.reset().shape == (1, 9)


def test_views_share_the_live_environments_and_hand_over_without_reset():
    discrete_view, parameter_view = pamdp.make_views(make_vec_env("Platform-v0", 1, seed=0))
    discrete_view.partner = lambda obs: np.zeros((len(obs), 3))
    choices = []

    def partner(states):
        choices.append(states.copy())
        return np.full(len(states), 1)

    parameter_view.partner = partner
    discrete_view.reset()
    discrete_view.step(np.array([0]))  # run: 20 frames, the player moves right
    version = discrete_view.live.version
    obs = parameter_view.current_obs()
    assert discrete_view.live.version == version, "taking over must not reset or step"
    np.testing.assert_array_equal(obs[0, :9], discrete_view.current_obs()[0])
    assert obs[0, 9:].tolist() == [0.0, 1.0, 0.0]
    parameter_view.current_obs()
    assert len(choices) == 1, "the pending choice is kept until the environment moves"


def test_pamdp_episode_statistics_are_recorded_once_at_the_pamdp_level():
    discrete_view, _ = pamdp.make_views(make_vec_env("PamdpBandit-v0", 1, seed=0))
    discrete_view.partner = lambda obs: np.zeros((len(obs), 2))
    discrete_view.reset()
    rewards, episodes = [], []
    for _ in range(9):
        _, reward, done, infos = discrete_view.step(np.array([2]))
        rewards.append(reward[0])
        if done[0]:
            episodes.append(infos[0]["episode"])
    assert [e["l"] for e in episodes] == [3, 3, 3]
    assert [e["r"] for e in episodes] == pytest.approx([0.75, 0.75, 0.75], abs=1e-5)


def test_non_finite_parameters_are_rejected_naming_who_produced_them():
    discrete_view, parameter_view = pamdp.make_views(make_vec_env("Platform-v0", 1))
    discrete_view.partner = lambda obs: np.full((len(obs), 3), np.nan)
    parameter_view.partner = lambda obs: np.zeros(len(obs), int)
    discrete_view.reset()
    with pytest.raises(ValueError, match="continuous partner produced non-finite"):
        discrete_view.step(np.array([1]))
    parameter_view.reset()
    with pytest.raises(ValueError, match="continuous agent produced non-finite"):
        parameter_view.step(np.array([[np.inf, 0.0, 0.0]]))


def test_a_view_without_partner_says_what_is_missing():
    discrete_view, _ = pamdp.make_views(make_vec_env("Platform-v0", 1))
    discrete_view.reset()
    with pytest.raises(RuntimeError, match="no partner"):
        discrete_view.step(np.array([0]))


def test_views_need_a_pamdp():
    with pytest.raises(TypeError, match="PAMDP action space"):
        pamdp.make_views(make_vec_env("CartPole-v1", 1))


@pytest.mark.slow
def test_views_over_subprocess_environments():
    # "pamdp:" makes each worker process import pamdp, which registers the environment.
    venv = make_vec_env("pamdp:Platform-v0", 2, seed=SEED, vec_env_cls=SubprocVecEnv)
    discrete_view, _ = pamdp.make_views(venv)
    try:
        discrete_view.partner = lambda obs: np.zeros((len(obs), 3))
        envs, first = base_envs("Platform-v0", 2)
        np.testing.assert_array_equal(discrete_view.reset(), first)
        layout = discrete_view.live.layout
        for ks in ([0, 1], [2, 0], [1, 1]):
            obs, rewards, _, _ = discrete_view.step(np.array(ks))
            expected = step_base(envs, [layout.action(k, layout.to_env(np.zeros(3))) for k in ks])
            np.testing.assert_array_equal(obs, np.stack([e[0] for e in expected]))
            np.testing.assert_allclose(rewards, [e[1] for e in expected], rtol=1e-6)
        assert discrete_view.get_attr("spec")[0].id == "Platform-v0"
    finally:
        discrete_view.close()


def test_reward_scale_scales_what_the_learners_see_and_not_the_episode_logs():
    """Both views pass on ``reward · reward_scale``; the Monitor under them records the
    environment's own returns."""
    layout = check_pamdp_action_space(gym.make("Goal-v0").action_space)
    fixed = np.random.default_rng(0).uniform(-1, 1, layout.dim)
    rewards, episodes = {}, {}
    for scale in (1.0, 0.02):
        discrete_view, parameter_view = pamdp.make_views(
            make_vec_env("Goal-v0", 2, seed=SEED), reward_scale=scale
        )
        discrete_view.partner = lambda obs: np.tile(fixed, (len(obs), 1))
        parameter_view.partner = lambda obs: np.ones(len(obs), np.int64)
        discrete_view.reset()
        seen, logged = [], []
        for t in range(30):
            if t % 2:
                view, action = discrete_view, np.array([t % 3, 0])
            else:
                view, action = parameter_view, np.tile(fixed, (2, 1))
            _, r, _, infos = view.step(action)
            seen.append(r)
            logged += [info["episode"]["r"] for info in infos if "episode" in info]
        rewards[scale], episodes[scale] = np.array(seen), logged
    assert np.any(rewards[1.0] != 0)
    np.testing.assert_allclose(rewards[0.02], 0.02 * rewards[1.0], rtol=1e-6)
    assert episodes[0.02] == episodes[1.0] and len(episodes[1.0]) > 0
