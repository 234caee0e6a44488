"""Presets as data: the packaged files, merging, the runner's resolution, and bad files."""

from __future__ import annotations

import itertools
import pickle
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
import yaml
from hydra import compose, initialize_config_dir

import pamdp
from pamdp.experiments import config, train
from pamdp.presets import (
    DEFAULT_PAIR,
    PRESETS,
    default_pair,
    env_preset_file,
    experimental_blocks,
    generic_preset_file,
    load_preset,
    preset_directory,
    read_preset_file,
    sb3_arguments,
)
from pamdp.wrappers.parameter_prior import ParameterPrior

PACKAGED = sorted(preset_directory().glob("*.yaml"))
#: The environment a packaged file's blocks are built on: its own, or for the generic file one
#: without a file of its own.
PRESET_ENVS = {path: "Navigation-v0" if path == generic_preset_file() else path.stem
               for path in PACKAGED}
PAIRS = [
    (PRESET_ENVS[path], pair, name)
    for path in PACKAGED
    for name, blocks in (("tuned", read_preset_file(path)), ("experimental",
                                                              experimental_blocks(path)))
    for pair in blocks
    if pair != "default"
]


def compose_train(*overrides: str):
    with initialize_config_dir(str(train.CONFIG_DIR), version_base="1.3"):
        return compose("train", overrides=list(overrides))


def test_every_benchmark_has_a_preset_file_and_the_others_the_generic_one():
    registered = {"Platform-v0", "Goal-v0", "Moving-v0", "Sliding-v0", "PamdpBandit-v0"}
    assert {p.stem for p in PACKAGED} == registered | {"generic"}
    for env_id in registered:
        assert env_preset_file(env_id) == env_preset_file(f"pamdp.envs:{env_id}")
        assert env_preset_file(env_id).stem == env_id
    for env_id in ("Navigation-v0", "mypackage.envs:Mine-v0"):
        assert env_preset_file(env_id) == generic_preset_file()
        preset = load_preset(env_id, default_pair(env_id))
        assert preset.source == generic_preset_file() and preset.tuned_pair
        assert preset.continuous["ent_coef"] == "auto_0.05"


@pytest.mark.parametrize(("env_id", "pair", "name"), PAIRS)
def test_every_packaged_block_builds_its_pair(env_id, pair, name):
    preset = load_preset(env_id, pair, name)
    assert preset.tuned_pair and preset.total_timesteps and preset.total_timesteps > 0
    agent = pamdp.HybridPolicy(preset.env_factory(), **preset.policy_kwargs(), seed=0)
    assert agent.observation_space == preset.make_env().observation_space
    for role in ("discrete", "continuous"):
        model = agent.models[role]
        for key, value in getattr(preset, role).items():
            if key == "policy_kwargs":
                for name, v in value.items():
                    assert model.policy_kwargs[name] == v
            elif key in ("learning_rate", "ent_coef", "clip_range"):
                continue  # SB3 turns these into schedules and tensors
            elif key == "train_freq" and isinstance(value, int):
                assert model.train_freq.frequency == value  # SB3 makes it a TrainFreq
            else:
                assert getattr(model, key) == (tuple(v) if isinstance((v := value), list) else v)
    agent.close()


def test_pair_blocks_merge_over_the_default_block(tmp_path):
    path = tmp_path / "Mine-v0.yaml"
    path.write_text(
        yaml.safe_dump(
            {
                "default": {"hybrid": {"partner_epsilon": 0.1, "turn_steps": [8, 16]},
                            "continuous": {"gamma": 0.9}},
                "dqn-sac": {"total_timesteps": 500, "hybrid": {"turn_steps": [4, 4]},
                            "continuous": {"batch_size": 32}},
            }
        )
    )
    preset = load_preset("Mine-v0", "dqn-sac", path=path)
    assert preset.hybrid == {"partner_epsilon": 0.1, "turn_steps": [4, 4]}
    assert preset.continuous == {"gamma": 0.9, "batch_size": 32}
    assert preset.total_timesteps == 500 and preset.tuned_pair
    kwargs = preset.policy_kwargs()
    assert kwargs["turn_steps"] == (4, 4)
    assert kwargs["continuous"] == ("sac", {"gamma": 0.9, "batch_size": 32})
    replaced = preset.policy_kwargs(continuous={"batch_size": 8, "train_freq": [2, "step"]})
    assert replaced["continuous"] == ("sac", {"gamma": 0.9, "batch_size": 8,
                                              "train_freq": (2, "step")})
    assert replaced["discrete"] == kwargs["discrete"] == ("dqn", {})

    other = load_preset("Mine-v0", "ppo-td3", path=path)
    assert not other.tuned_pair and other.hybrid["turn_steps"] == [8, 16]


def test_experimental_blocks_are_apart_from_the_tuned_ones(tmp_path):
    path = tmp_path / "Mine-v0.yaml"
    path.write_text(
        yaml.safe_dump(
            {
                "default_pair": "dqn-sac",
                "default": {"hybrid": {"partner_epsilon": 0.1}},
                "dqn-sac": {"total_timesteps": 500},
                "experimental": {"ppo-sac": {"total_timesteps": 900, "discrete": {"n_steps": 8}},
                                 "dqn-sac": {"total_timesteps": 700}},
            }
        )
    )
    assert set(read_preset_file(path)) == {"default", "dqn-sac"}
    tuned = load_preset("Mine-v0", "ppo-sac", path=path)
    assert not tuned.tuned_pair and tuned.total_timesteps is None and tuned.discrete == {}
    trial = load_preset("Mine-v0", "ppo-sac", "experimental", path=path)
    assert trial.tuned_pair and trial.total_timesteps == 900 and trial.discrete == {"n_steps": 8}
    assert trial.hybrid == {"partner_epsilon": 0.1}  # the default block applies to both
    assert load_preset("Mine-v0", "dqn-sac", "experimental", path=path).total_timesteps == 700
    assert load_preset("Mine-v0", "dqn-sac", path=path).total_timesteps == 500
    # a pair with only a tuned block: experimental falls back to it
    path.write_text(yaml.safe_dump({"dqn-sac": {"total_timesteps": 500}}))
    assert load_preset("Mine-v0", "dqn-sac", "experimental", path=path).total_timesteps == 500


def test_every_environment_names_its_default_pair():
    assert default_pair("Platform-v0") == default_pair("Goal-v0") == "dqn-sac"
    assert default_pair("Navigation-v0") == "ppo-sac"  # the generic preset's
    assert default_pair("mypackage:Unknown-v0") == default_pair("Unknown-v0") == DEFAULT_PAIR
    for path in PACKAGED:
        discrete, continuous = default_pair(path.stem).split("-")
        load_preset(path.stem, f"{discrete}-{continuous}")  # a pair the file can load


def test_paper_and_none_presets():
    paper = load_preset("Anything-v0", "dqn-sac", "paper")
    assert paper.hybrid == {"partner_exploration": "both", "turn_steps": 2048}
    assert paper.discrete == paper.continuous == {}
    none = load_preset("Anything-v0", "dqn-sac", "none")
    assert none.policy_kwargs() == {"discrete": ("dqn", {}), "continuous": ("sac", {})}


@pytest.mark.parametrize("pair", ["dqn-sac", "ppo-sac", "ppo-ppo"])
def test_the_goal_presets_learn_as_the_published_agents(pair):
    """The 17 published features, scaled from their bounds to [-1, 1], and reward / 50."""
    preset = load_preset("Goal-v0", pair)
    env = preset.make_env()
    features = pamdp.GoalObservationWrapper(gym.make("Goal-v0"))
    low, high = features.observation_space.low, features.observation_space.high
    obs, _ = env.reset(seed=0)
    raw, _ = features.reset(seed=0)
    np.testing.assert_allclose(obs, 2 * (raw - low) / (high - low) - 1, atol=1e-6)
    assert env.observation_space == gym.spaces.Box(-1, 1, (17,), np.float32)
    assert preset.policy_kwargs()["reward_scale"] == 0.02


def test_goals_default_pair_acts_from_the_published_parameter_prior():
    """The dqn-sac block's parameters are centred on the prior of P-DQN and MP-DQN; the
    experimental blocks act in the parameters as they are."""
    centre = (np.array([20.0, 0.0]), np.array([0.0]), np.array([0.0]))

    def prior_of(env: gym.Env) -> ParameterPrior | None:
        while isinstance(env, gym.Wrapper):
            if isinstance(env, ParameterPrior):
                return env
            env = env.env
        return None

    prior = prior_of(load_preset("Goal-v0", "dqn-sac").make_env())
    assert prior is not None
    prior.reset(seed=0)
    assert prior.action((1, centre))[1][1][0] == pytest.approx(6.01, abs=1e-4)
    assert prior.action((2, centre))[1][2][0] == pytest.approx(-6.01, abs=1e-4)
    assert prior_of(load_preset("Goal-v0", "ppo-sac", "experimental").make_env()) is None


def test_a_preset_file_may_still_say_cycle_steps(tmp_path):
    path = tmp_path / "Old-v0.yaml"
    path.write_text("ppo-sac: {hybrid: {cycle_steps: [8, 16]}}\n")
    with pytest.warns(DeprecationWarning, match="hybrid.cycle_steps is now hybrid.turn_steps"):
        preset = load_preset("Old-v0", "ppo-sac", path=path)
    assert preset.policy_kwargs()["turn_steps"] == (8, 16)


def test_a_preset_file_may_still_say_n_timesteps(tmp_path):
    path = tmp_path / "Old-v0.yaml"
    path.write_text("ppo-sac: {n_timesteps: 1500.0}\n")
    with pytest.warns(DeprecationWarning, match="n_timesteps is now total_timesteps"):
        preset = load_preset("Old-v0", "ppo-sac", path=path)
    assert preset.total_timesteps == 1500
    with pytest.warns(DeprecationWarning, match="Preset.n_timesteps is now"):
        assert preset.n_timesteps == 1500


@pytest.mark.parametrize(
    ("content", "message"),
    [
        ("ppo-sac: {hybird: {}}", "unknown key 'hybird'"),
        ("ppo-sac: {discrete: [1, 2]}", "discrete must be a mapping"),
        ("ppo-sac: {total_timesteps: -5}", "total_timesteps must be a positive integer"),
        ("ppo-sac: {total_timesteps: true}", "total_timesteps must be a positive integer"),
        ("ppo-sac: {env_wrapper: NoColon}", "env_wrapper must be 'module:Class'"),
        ("ppo-sac: 3", "must be a mapping"),
        ("[1, 2]", "must map 'default' and pair names"),
        ("ppo-sac: {discrete: {a: 1}", "not valid YAML"),
        ("default_pair: ppo_sac", "default_pair: A pair is written"),
        ("experimental: [1]", "experimental: must map pair names"),
        ("experimental: {ppo-sac: {hybird: {}}}", "block 'experimental.ppo-sac': unknown key"),
        ("ppo-sac: {hybrid: {turn_steps: 8, cycle_steps: 8}}", "deprecated name cycle_steps"),
        ("ppo-sac: {total_timesteps: 8, n_timesteps: 8}", "deprecated name n_timesteps"),
    ],
)
def test_malformed_preset_files_are_refused_naming_the_file(tmp_path, content, message):
    path = tmp_path / "Bad-v0.yaml"
    path.write_text(content)
    with pytest.raises(ValueError, match=message) as error:
        load_preset("Bad-v0", "ppo-sac", path=path)
    assert str(path) in str(error.value)


def test_the_runner_trains_an_environment_without_a_preset_file_with_the_generic_one():
    for override in ("env=navigation", "env.id=pamdp.envs.navigation:Navigation-v0"):
        cfg = config.apply_preset(compose_train(override))
        generic = load_preset("Navigation-v0", "ppo-sac")
        assert (cfg.discrete.name, cfg.continuous.name) == ("ppo", "sac")
        assert cfg.total_timesteps == generic.total_timesteps == 50_000
        assert cfg.continuous.kwargs.ent_coef == "auto_0.05"
        assert list(cfg.turn_steps) == [512, 1024] and cfg.partner_epsilon == 0.1


def test_unknown_presets_pairs_and_environments_are_refused():
    with pytest.raises(ValueError, match="Unknown preset 'tunned'"):
        load_preset("Platform-v0", "ppo-sac", "tunned")
    with pytest.raises(ValueError, match=r"written DISCRETE-CONTINUOUS.*'ppo_sac'"):
        load_preset("Platform-v0", "ppo_sac")
    with pytest.raises(ValueError, match="'sac' cannot be the discrete half"):
        load_preset("Platform-v0", "sac-ppo")
    assert set(PRESETS) == {"tuned", "experimental", "paper", "none"}


# --- the runner ---------------------------------------------------------------------------------
def test_the_runner_trains_the_environments_default_pair_unless_one_is_named():
    for env, pair in (("platform", "dqn-sac"), ("navigation", "ppo-sac"), ("goal", "dqn-sac")):
        cfg = compose_train(f"env={env}")
        assert f"{cfg.discrete.name}-{cfg.continuous.name}" == pair
        assert cfg.algo.label == f"hybrid-{pair}"
    half = compose_train("env=goal", "discrete=ppo")
    assert (half.discrete.name, half.continuous.name) == ("ppo", "sac")
    named = compose_train("env=goal", "discrete=a2c", "continuous=td3")
    assert named.algo.label == "hybrid-a2c-td3"
    user = compose_train("env.id=mypackage:Mine-v0")
    assert user.discrete.name + "-" + user.continuous.name == DEFAULT_PAIR


def test_the_runner_fills_in_the_preset_and_explicit_settings_win():
    resolved = config.apply_preset(compose_train("env=goal"))
    preset = load_preset("Goal-v0", "dqn-sac")
    assert resolved.env.wrapper == preset.env_wrapper
    assert resolved.total_timesteps == preset.total_timesteps
    assert resolved.turn_steps == preset.hybrid["turn_steps"]
    assert resolved.reward_scale == preset.hybrid["reward_scale"] == 0.02
    assert dict(resolved.continuous.kwargs) == {
        k: v for k, v in preset.continuous.items() if k != "policy_kwargs"
    } | {"policy_kwargs": preset.continuous["policy_kwargs"]}

    explicit = config.apply_preset(
        compose_train(
            "env=goal",
            "total_timesteps=1234",
            "partner_epsilon=0.0",
            "reward_scale=1.0",
            "+continuous.kwargs.learning_rate=0.01",
            "+continuous.kwargs.policy_kwargs.net_arch=[8]",
        )
    )
    assert explicit.total_timesteps == 1234
    assert explicit.partner_epsilon == 0.0
    assert explicit.reward_scale == 1.0
    assert explicit.continuous.kwargs.learning_rate == 0.01
    assert list(explicit.continuous.kwargs.policy_kwargs.net_arch) == [8]
    assert explicit.turn_steps == preset.hybrid["turn_steps"]  # left null: the preset's


def test_the_runner_takes_a_preset_file_such_as_a_studys_best_yaml(tmp_path):
    best = tmp_path / "best.yaml"
    best.write_text(
        "dqn-sac:\n  total_timesteps: 777\n  hybrid: {partner_epsilon: 0.25}\n"
        "  continuous: {tau: 0.02}\n"
    )
    pair = ("env=goal", "discrete=dqn", "continuous=sac")
    resolved = config.apply_preset(compose_train(*pair, f"preset={best}"))
    assert resolved.total_timesteps == 777 and resolved.partner_epsilon == 0.25
    assert dict(resolved.continuous.kwargs) == {"tau": 0.02}
    assert resolved.env.wrapper is None  # the file has no default block: nothing else applies
    with pytest.raises(config.ConfigError, match="no block for the pair 'ppo-sac'"):
        config.apply_preset(compose_train("env=goal", "discrete=ppo", f"preset={best}"))
    with pytest.raises(config.ConfigError, match=r"preset file .*missing\.yaml does not exist"):
        config.apply_preset(compose_train(*pair, f"preset={tmp_path / 'missing.yaml'}"))


def test_preset_none_and_baselines_use_the_default_budget():
    none = config.apply_preset(compose_train("preset=none"))
    assert none.total_timesteps == config.DEFAULT_TIMESTEPS
    assert none.turn_steps is None and dict(none.continuous.kwargs) == {}
    baseline = config.apply_preset(compose_train("algo=mpdqn"))
    assert baseline.total_timesteps == config.DEFAULT_TIMESTEPS


def test_runs_evaluate_ten_times_unless_told_and_at_most_every_10000_steps():
    moving = config.apply_preset(compose_train("env=moving"))  # a budget of 200,000 steps
    assert moving.eval_freq == moving.total_timesteps // 10 > config.MIN_EVAL_FREQ
    short = config.apply_preset(compose_train("total_timesteps=20000"))
    assert short.eval_freq == config.MIN_EVAL_FREQ
    given = config.apply_preset(compose_train("env=moving", "eval_freq=5000"))
    assert given.eval_freq == 5000


def test_the_runner_refuses_bad_presets_with_one_line():
    with pytest.raises(config.ConfigError, match="preset='best' is unknown"):
        config.apply_preset(compose_train("preset=best"))


def test_a_wrapper_that_cannot_be_imported_is_a_config_error():
    cfg = config.apply_preset(compose_train("env.wrapper=nowhere:Nothing"))
    with pytest.raises(config.ConfigError, match=r"env\.wrapper: Cannot import 'nowhere:Nothing'"):
        config.make_env_factory(cfg)


@pytest.mark.slow
def test_a_tuned_block_written_by_pamdp_tune_is_a_valid_preset(tmp_path: Path):
    optuna = pytest.importorskip("optuna")
    from pamdp.experiments import tune

    study = optuna.create_study(direction="maximize")
    trial = study.ask()
    hyper = tune.sample_hyperparams(trial, "dqn-sac")
    study.tell(trial, 0.5)
    study.set_user_attr(
        "settings",
        {"env_id": "PamdpBandit-v0", "pair": "dqn-sac", "budget": 300, "n_seeds": 1,
         "metric": "mean_return", "env_wrapper": "gymnasium.wrappers:RecordEpisodeStatistics"},
    )
    path = tmp_path / "PamdpBandit-v0.yaml"
    path.write_text(tune.preset_yaml(study))
    preset = load_preset("PamdpBandit-v0", "dqn-sac", path=path)
    assert preset.hybrid == hyper["hybrid"]
    assert preset.continuous == hyper["continuous"]
    assert preset.env_wrapper == "gymnasium.wrappers:RecordEpisodeStatistics"
    assert isinstance(preset.make_env(), gym.wrappers.RecordEpisodeStatistics)
    pamdp.HybridPolicy(preset.env_factory(), **preset.policy_kwargs(), seed=0).close()


@pytest.mark.slow
def test_tune_trains_in_the_wrapped_environment(tmp_path: Path):
    pytest.importorskip("optuna")
    from pamdp.experiments import tune

    with pytest.raises(ValueError, match="Cannot import 'nowhere:Nothing'"):
        tune.tune("PamdpBandit-v0", "ppo-ppo", budget=64, n_trials=1, env_wrapper="nowhere:Nothing")
    study = tune.tune(  # dqn-sac: its preset trial (SB3 defaults) makes no update in 64 steps
        "PamdpBandit-v0", "dqn-sac", budget=64, n_trials=1, n_seeds=1, eval_freq=64,
        n_eval_episodes=2, env_wrapper="gymnasium.wrappers:RecordEpisodeStatistics",
    )
    wrapper = "gymnasium.wrappers:RecordEpisodeStatistics"
    assert study.user_attrs["settings"]["env_wrapper"] == wrapper
    assert f"env_wrapper: {wrapper}" in tune.preset_yaml(study)


def test_a_preset_may_set_n_envs_and_the_command_line_still_wins(tmp_path, monkeypatch):
    path = tmp_path / "Platform-v0.yaml"
    path.write_text("ppo-sac: {total_timesteps: 64, hybrid: {n_envs: 2, turn_steps: [8, 8]}}\n")
    monkeypatch.setattr("pamdp.presets.preset_file", lambda env_id: path)
    resolved = config.apply_preset(compose_train())
    assert resolved.n_envs == 2 and list(resolved.turn_steps) == [8, 8]
    assert config.apply_preset(compose_train("n_envs=1")).n_envs == 1
    path.write_text("ppo-sac: {hybrid: {seed: 3}}\n")
    with pytest.raises(config.ConfigError, match=r"sets hybrid\.seed, which pamdp train does not"):
        config.apply_preset(compose_train())


def test_a_schedule_written_lin_decays_over_the_whole_learn_call():
    discrete, continuous = load_preset("PamdpBandit-v0", "ppo-sac", "none").algorithms
    agent = pamdp.HybridPolicy(
        "PamdpBandit-v0",
        discrete=(discrete, sb3_arguments({"learning_rate": "lin_1e-3", "n_steps": 32,
                                           "batch_size": 32})),
        continuous=(continuous, sb3_arguments({"learning_rate": "lin_2e-3",
                                               "learning_starts": 10})),
        turn_steps=32,
        seed=0,
    )
    ppo, sac = agent.discrete_model, agent.continuous_model
    assert ppo.lr_schedule(1.0) == pytest.approx(1e-3)
    assert sac.lr_schedule(0.5) == pytest.approx(1e-3)
    rates = []

    def record(policy, timesteps, evaluation):
        rates.append((ppo.policy.optimizer.param_groups[0]["lr"],
                      sac.actor.optimizer.param_groups[0]["lr"]))
        return True

    agent.learn(256, eval_env="PamdpBandit-v0", eval_freq=64, n_eval_episodes=1, callback=record)
    ppo_rates, sac_rates = zip(*rates[1:])  # after the first updates
    assert all(a > b for a, b in itertools.pairwise(ppo_rates)) and ppo_rates[0] < 1e-3
    assert all(a > b for a, b in itertools.pairwise(sac_rates)) and sac_rates[0] < 2e-3
    assert ppo_rates[-1] == pytest.approx(0, abs=1e-4)  # its last update at the end of its share
    with pytest.raises(ValueError, match=r"clip_range='lin_-1'.*'lin_<start>'"):
        sb3_arguments({"clip_range": "lin_-1"})
    assert sb3_arguments({"gamma": "lin_0.1"}) == {"gamma": "lin_0.1"}  # not a schedule key
    assert sb3_arguments({"ent_coef": "auto_0.05"}) == {"ent_coef": "auto_0.05"}  # SAC's


def test_an_annealed_schedule_holds_then_decays_over_the_last_fraction_of_learn():
    agent = pamdp.HybridPolicy(
        "PamdpBandit-v0",
        discrete=("ppo", sb3_arguments({"learning_rate": "anneal_1e-3_0.5", "n_steps": 32,
                                        "batch_size": 32})),
        continuous=("sac", sb3_arguments({"learning_rate": "anneal_2e-3_0.5",
                                          "learning_starts": 10})),
        turn_steps=32,
        seed=0,
    )
    ppo = agent.discrete_model
    rates = []

    def record(policy, timesteps, evaluation):
        rates.append(ppo.policy.optimizer.param_groups[0]["lr"])
        return True

    agent.learn(512, eval_env="PamdpBandit-v0", eval_freq=64, n_eval_episodes=1, callback=record)
    first_half, second_half = rates[1:4], rates[5:]
    assert all(rate == pytest.approx(1e-3) for rate in first_half)
    assert all(a > b for a, b in itertools.pairwise(second_half)) and second_half[-1] < 2e-4
    saved = pickle.loads(pickle.dumps(agent.continuous_model.lr_schedule))
    assert saved(1.0) == pytest.approx(2e-3) and saved(0.25) == pytest.approx(1e-3)


@pytest.mark.parametrize("value", ["anneal_3e-4", "anneal_-1_0.5", "anneal_1e-3_0", "anneal_1e-3_2",
                                   "anneal_x_0.5"])
def test_a_malformed_annealed_schedule_is_refused(value):
    with pytest.raises(ValueError, match=r"learning_rate='anneal_.*'anneal_<start>_<fraction>'"):
        sb3_arguments({"learning_rate": value})


def test_action_noise_written_normal_sigma_reaches_the_collected_actions_and_the_checkpoint(
    tmp_path,
):
    def agent(noise):
        extra = {"action_noise": noise} if noise else {}
        continuous = sb3_arguments({"learning_starts": 0, **extra})
        policy = pamdp.HybridPolicy("PamdpBandit-v0", discrete="dqn",
                                    continuous=("sac", continuous), turn_steps=32, seed=0)
        return policy.learn(64)  # built and trained in turn: they share the global generators

    noisy, plain, again = agent("normal_0.3"), agent(None), agent(None)
    noise = noisy.continuous_model.action_noise
    shape = noisy.continuous_model.action_space.shape
    assert np.array_equal(noise._sigma, np.full(shape, 0.3)) and not noise._mu.any()
    first = [m.continuous_model.replay_buffer.actions[0] for m in (noisy, plain, again)]
    assert np.array_equal(first[1], first[2])  # same seed, same first action ...
    assert not np.allclose(first[0], first[1])  # ... unless noise was added to it
    noisy.save(tmp_path / "noisy.zip")
    loaded = pamdp.HybridPolicy.load(tmp_path / "noisy.zip")
    assert np.array_equal(loaded.continuous_model.action_noise._sigma, noise._sigma)


@pytest.mark.parametrize("value", ["normal", "normal_-0.1", "normal_x", "ou_0.1", "normal_nan"])
def test_malformed_action_noise_is_refused(value):
    with pytest.raises(ValueError, match=r"action_noise='.*'normal_<sigma>'"):
        pamdp.HybridPolicy("PamdpBandit-v0", continuous=("sac", {"action_noise": value}))


def test_action_noise_is_refused_for_agents_that_cannot_take_it():
    with pytest.raises(ValueError, match="discrete agent DQN got action_noise"):
        pamdp.HybridPolicy("PamdpBandit-v0", discrete=("dqn", {"action_noise": "normal_0.1"}))
    with pytest.raises(ValueError, match="continuous agent PPO got action_noise"):
        pamdp.HybridPolicy("PamdpBandit-v0", continuous=("ppo", {"action_noise": "normal_0.1"}))
