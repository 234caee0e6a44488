"""``pamdp tune``: search spaces, studies in a journal file, resuming, dead workers, pruning,
several seeds and their aggregate, the preset block as trial 0, the report, and input errors,
on the three-step bandit with budgets of a few hundred steps."""

from __future__ import annotations

import math
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np
import optuna
import pytest
import yaml
from optuna.trial import TrialState

import pamdp.presets
from pamdp.algos import algorithm_names
from pamdp.evaluation import Evaluation
from pamdp.experiments import tune as T
from pamdp.experiments.processes import worker_identity
from pamdp.experiments.tune import cli, objective, preset, workers
from pamdp.experiments.tune.preset import PRESET_ATTR
from pamdp.experiments.tune.settings import make_settings
from pamdp.experiments.tune.storage import HEARTBEAT_ATTR, WORKER_ATTR
from pamdp.hybrid import HybridPolicy
from pamdp.presets import GENERIC_PRESET_FILE, env_preset_file, load_preset

ENV = "PamdpBandit-v0"
# Tiny but real: 3-step episodes, a few hundred PAMDP steps per trial.
FAST = {"budget": 300, "eval_freq": 150, "n_eval_episodes": 3, "device": "cpu", "n_seeds": 1}
HEADER = re.compile(
    r"^# Tuned by `pamdp tune` \((?P<study>\S+), trial (?P<trial>\d+), "
    r"objective=(?P<value>\S+), budget (?P<budget>\d+), seeds (?P<seeds>\d+)\)$"
)


@pytest.fixture(autouse=True)
def _quiet_optuna() -> None:
    optuna.logging.set_verbosity(optuna.logging.WARNING)


#: The bandit's preset blocks for the studies here (the packaged file leaves PPO at 2048 steps
#: a rollout, seconds per trial); the ppo-ppo discrete ent_coef 0 is outside the search space.
FAST_PRESET = """\
default:
  hybrid: {partner_exploration: discrete}
ppo-ppo:
  hybrid: {turn_steps: [512, 1024], partner_epsilon: 0.1}
  discrete: {n_steps: 64, batch_size: 32, ent_coef: 0.0}
  continuous: {n_steps: 64, batch_size: 32}
"""


@pytest.fixture(autouse=True)
def fast_preset(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    """Trial 0 of every in-process study is a fast preset block (see :data:`FAST_PRESET`)."""
    path = tmp_path / "preset" / f"{ENV}.yaml"
    path.parent.mkdir()
    path.write_text(FAST_PRESET)
    monkeypatch.setattr(preset, "env_preset_file", lambda env_id: path)
    return path


def fast_block() -> dict[str, dict]:
    """The kwargs of :data:`FAST_PRESET`'s ppo-ppo block, as a trial trains them."""
    block = yaml.safe_load(FAST_PRESET)
    return {
        "hybrid": {**block["default"]["hybrid"], **block["ppo-ppo"]["hybrid"]},
        "discrete": block["ppo-ppo"]["discrete"],
        "continuous": block["ppo-ppo"]["continuous"],
    }


@pytest.fixture
def trained(monkeypatch: pytest.MonkeyPatch) -> list[dict]:
    """The kwargs of every seed that studies in the test train, in order."""
    kwargs: list[dict] = []
    train = objective.Objective._train

    def spy(self: Any, trial: optuna.Trial, hyper: dict, *args: Any) -> Evaluation:
        kwargs.append(hyper)
        return train(self, trial, hyper, *args)

    monkeypatch.setattr(objective.Objective, "_train", spy)
    return kwargs


def _journal(path: Path, name: str) -> optuna.Study:
    return optuna.load_study(study_name=name, storage=T.make_storage(path))


def _states(study: optuna.Study) -> dict[str, int]:
    counts: dict[str, int] = {}
    for trial in study.get_trials(deepcopy=False):
        counts[trial.state.name] = counts.get(trial.state.name, 0) + 1
    return counts


# --- search spaces ------------------------------------------------------------------------
PARTNER = {"discrete": "ppo", "continuous": "sac"}


@pytest.mark.parametrize(
    ("name", "role"),
    [(n, r) for n in T.SAMPLERS for r in ("discrete", "continuous") if n in algorithm_names(r)],
)
def test_search_space_gives_valid_sb3_kwargs(name: str, role: str) -> None:
    """Each space's samples build a HybridPolicy, are prefixed by the role, survive YAML
    unchanged, and reach the SB3 model."""
    study = optuna.create_study(sampler=optuna.samplers.RandomSampler(seed=0))
    other = "continuous" if role == "discrete" else "discrete"
    for _ in range(3):
        trial = study.ask()
        kwargs = T.SAMPLERS[name](trial, role)
        assert trial.params and all(p.startswith(f"{role}.") for p in trial.params)
        assert yaml.safe_load(yaml.safe_dump(kwargs)) == kwargs  # lists, ints, floats, strs
        if "train_freq" in kwargs:
            assert type(kwargs["train_freq"]) is int
        specs = {role: (name, kwargs), other: PARTNER[other]}
        policy = HybridPolicy(ENV, specs["discrete"], specs["continuous"], seed=0, device="cpu")
        model = policy.models[role]
        assert model.learning_rate == kwargs["learning_rate"]
        assert model.gamma == kwargs["gamma"]
        arch = kwargs["policy_kwargs"]["net_arch"]
        assert model.policy_kwargs["net_arch"] == arch
        if "action_noise" in kwargs:  # None, or 'normal_<sigma>' as SB3's NormalActionNoise
            noise, written = model.action_noise, kwargs["action_noise"]
            assert (noise is None) == (written is None)
            if written is not None:
                assert np.all(noise._sigma == float(written.removeprefix("normal_")))
        policy.close()
        study.tell(trial, 0.0)


def test_hybrid_space_and_pair_names_do_not_collide() -> None:
    study = optuna.create_study(sampler=optuna.samplers.RandomSampler(seed=1))
    for _ in range(10):
        trial = study.ask()
        hyper = T.sample_hyperparams(trial, "ppo-ppo")  # same algorithm twice: no clash
        hybrid = hyper["hybrid"]
        d, c = hybrid["turn_steps"]
        assert isinstance(hybrid["turn_steps"], list)
        assert d in (512, 1024, 2048) and c // d in (1, 2, 3) and c % d == 0
        assert hybrid["partner_exploration"] in ("discrete", "both")
        assert 0.0 <= hybrid["partner_epsilon"] <= 0.3
        assert {p.split(".")[0] for p in trial.params} == {"hybrid", "discrete", "continuous"}
        study.tell(trial, 0.0)


# --- studies ------------------------------------------------------------------------------
def test_study_in_journal_file_resumes_and_writes_a_trainable_preset(tmp_path: Path) -> None:
    storage = tmp_path / "study.log"
    study = T.tune(ENV, "dqn-sac", n_trials=2, storage=storage, study_name="s", **FAST)
    assert storage.is_file() and _states(study) == {"COMPLETE": 2}
    best = study.best_trial
    assert best.user_attrs["seed_0.mean_return"] == pytest.approx(best.value)
    assert best.user_attrs["seed_0.success_rate"] is None  # the bandit reports no success
    assert study.user_attrs["settings"]["metric"] == "mean_return"

    # Resuming counts the study's trials: 3 in total, not 2 + 3; new trials sample anew.
    study = T.tune(ENV, "dqn-sac", n_trials=3, storage=storage, study_name="s", **FAST)
    assert _states(_journal(storage, "s")) == {"COMPLETE": 3}
    first, *_, last = study.trials
    assert last.params != first.params
    # A study that is done starts no trial; the extra worker process (n_jobs) finds it done.
    study = T.tune(ENV, "dqn-sac", n_trials=3, n_jobs=2, storage=storage, study_name="s", **FAST)
    assert len(study.trials) == 3
    # Resuming with other settings would mix objectives.
    with pytest.raises(ValueError, match="budget 300 -> 600"):
        T.tune(
            ENV, "dqn-sac", n_trials=3, storage=storage, study_name="s", **{**FAST, "budget": 600}
        )

    written = T.write_report(study, tmp_path / "out")
    assert set(written) == {"best.yaml", "trials.csv", "report.md", "history.png", "importance.png"}
    text = (tmp_path / "out" / "best.yaml").read_text()
    match = HEADER.match(text.splitlines()[0])
    assert match, text.splitlines()[0]
    assert match["study"] == "s" and int(match["trial"]) == study.best_trial.number
    assert float(match["value"]) == pytest.approx(study.best_value, rel=1e-5)
    assert (match["budget"], match["seeds"]) == ("300", "1")
    assert yaml.safe_load(text) == yaml.safe_load(T.preset_yaml(study, study.best_trial))
    # A sampled trial's block (trial 0 is the preset's): every key of the space, as presets are.
    sampled = max((t for t in study.trials if t.number > 0), key=lambda t: t.value)
    text = T.preset_yaml(study, sampled)
    preset_block = yaml.safe_load(text)
    assert list(preset_block) == ["dqn-sac"]
    entry = preset_block["dqn-sac"]
    assert list(entry) == ["total_timesteps", "hybrid", "discrete", "continuous"]
    assert entry["total_timesteps"] == 300
    assert list(entry["hybrid"]) == ["turn_steps", "partner_exploration", "partner_epsilon"]
    assert re.search(r"^    turn_steps: \[\d+, \d+\]$", text, re.M)
    assert re.search(r"^      net_arch: \[\d+, \d+\]$", text, re.M)
    assert entry["discrete"]["learning_rate"] == sampled.params["discrete.learning_rate"]
    # The preset trains as it is.
    policy = HybridPolicy(
        ENV, ("dqn", entry["discrete"]), ("sac", entry["continuous"]), seed=0, **entry["hybrid"]
    )
    policy.learn(30)
    policy.close()

    report = (tmp_path / "out" / "report.md").read_text()
    assert "| COMPLETE | 3 |" in report and "importance.png" in report
    # The command that checks best.yaml on seeds the study never trained on.
    assert (
        f"python benchmarks/learning.py --env {ENV} --pair dqn-sac --preset-file "
        f"{tmp_path / 'out' / 'best.yaml'} --first-seed 100 --seeds 5"
    ) in report
    assert "seeds: 0 (every trial trains on these)" in report
    csv = (tmp_path / "out" / "trials.csv").read_text().splitlines()
    assert len(csv) == 4 and "params_discrete.learning_rate" in csv[0]


def test_a_reward_scale_is_part_of_the_study_and_of_its_preset(tmp_path: Path) -> None:
    study = T.tune(ENV, "ppo-ppo", n_trials=1, reward_scale=0.5, **FAST)
    assert study.user_attrs["settings"]["reward_scale"] == 0.5
    T.write_report(study, tmp_path)
    entry = yaml.safe_load((tmp_path / "best.yaml").read_text())["ppo-ppo"]
    assert entry["hybrid"]["reward_scale"] == 0.5
    with pytest.raises(ValueError, match="reward_scale must be a positive number"):
        T.tune(ENV, "ppo-ppo", n_trials=1, reward_scale=0.0, **FAST)


def test_the_cli_learns_from_what_the_presets_learn_from(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setattr(preset, "env_preset_file", env_preset_file)  # the packaged presets
    # The pair's block: Goal's dqn-sac learns through the parameter prior, its experimental
    # ppo-sac block from the default block's features; both from reward / 50.
    assert cli._preset_defaults("Goal-v0", "dqn-sac", None, None) == (
        "pamdp.wrappers.goal_features:scaled_goal_features_with_prior",
        0.02,
    )
    assert cli._preset_defaults("Goal-v0", "ppo-sac", None, None) == (
        "pamdp.wrappers.goal_features:scaled_goal_features",
        0.02,
    )
    assert cli._preset_defaults("Goal-v0", "a2c-td3", None, None) == (  # the default block
        "pamdp.wrappers.goal_features:scaled_goal_features",
        0.02,
    )
    assert cli._preset_defaults("Moving-v0", "ppo-sac", None, None) == (
        "pamdp.wrappers.target_frame:TargetFrameObservation",
        1.0,
    )
    assert cli._preset_defaults("Platform-v0", "dqn-sac", None, None) == (None, 1.0)  # neither
    assert cli._preset_defaults("Unknown-v9", "ppo-sac", None, None) == (None, 1.0)  # generic
    preset_file = tmp_path / "preset.yaml"
    preset_file.write_text(
        "default:\n"
        "  env_wrapper: gymnasium.wrappers:RecordEpisodeStatistics\n"
        "  hybrid: {reward_scale: 0.5}\n"
    )
    monkeypatch.setattr(preset, "env_preset_file", lambda env_id: preset_file)
    common = ["--env", ENV, "--pair", "ppo-ppo", "--n-trials", "1", "--total-timesteps", "300",
              "--eval-freq", "150", "--eval-episodes", "3", "--device", "cpu", "--quiet",
              "--seeds", "1"]

    def settings(name: str, *extra: str) -> dict[str, Any]:
        assert T.main([*common, "--output", str(tmp_path / name), *extra]) == 0
        storage = T.make_storage(str(tmp_path / name / "study.log"))
        return optuna.load_study(study_name=f"{ENV}-ppo-ppo", storage=storage).user_attrs[
            "settings"
        ]

    taken = settings("from-preset")
    assert taken["env_wrapper"] == "gymnasium.wrappers:RecordEpisodeStatistics"
    assert taken["reward_scale"] == 0.5
    given = settings("given", "--env-wrapper", "none", "--reward-scale", "2")
    assert given["env_wrapper"] is None
    assert given["reward_scale"] == 2.0


def test_report_of_a_study_without_enough_trials(tmp_path: Path) -> None:
    study = T.tune(ENV, "ppo-ppo", n_trials=1, **FAST)  # in memory
    written = T.write_report(study, tmp_path)
    assert "importance.png" not in written and "best.yaml" in written
    assert "Parameter importance skipped" in (tmp_path / "report.md").read_text()


def test_killed_worker_is_failed_and_retried_when_the_study_resumes(tmp_path: Path) -> None:
    storage, out = tmp_path / "study.log", tmp_path / "out"
    args = [
        *("--env", ENV, "--pair", "dqn-sac", "--budget", "600", "--eval-freq", "300"),
        *("--eval-episodes", "3", "--n-trials", "2", "--device", "cpu", "--pruner", "none"),
        *("--seeds", "1"),
        *("--storage", str(storage), "--study-name", "k", "--output", str(out), "--quiet"),
    ]
    worker = subprocess.Popen(
        [sys.executable, "-m", "pamdp.experiments.tune", *args],
        env={**os.environ, "OMP_NUM_THREADS": "1"},
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
    )
    deadline = time.monotonic() + 120
    try:
        while True:  # until a trial trains (its worker recorded, all its parameters sampled)
            assert worker.poll() is None, worker.stderr.read().decode()
            assert time.monotonic() < deadline, "no trial started"
            if storage.exists():
                study = _journal(storage, "k") if _has_study(storage) else None
                running = study and study.get_trials(states=(TrialState.RUNNING,))
                if running and "hyperparams" in running[0].user_attrs:
                    break
            time.sleep(0.05)
    finally:
        worker.send_signal(signal.SIGKILL)
        worker.wait()
        worker.stderr.close()
    stale = _journal(storage, "k").trials[running[0].number]
    assert stale.state == TrialState.RUNNING and WORKER_ATTR in stale.system_attrs

    assert T.main(args) == 0
    study = _journal(storage, "k")
    trials = study.trials
    assert trials[stale.number].state == TrialState.FAIL
    retries = [t for t in trials if t.system_attrs.get("failed_trial") == stale.number]
    assert len(retries) == 1 and retries[0].state == TrialState.COMPLETE
    assert retries[0].params == stale.params
    # The killed trial was the preset's (trial 0): its retry trains the preset block again.
    assert stale.number == 0 and PRESET_ATTR in stale.user_attrs
    assert retries[0].user_attrs[PRESET_ATTR] == stale.user_attrs[PRESET_ATTR]
    assert retries[0].user_attrs["hyperparams"] == stale.user_attrs[PRESET_ATTR]["hyperparams"]
    assert "preset block (trial 0): " in (out / "report.md").read_text()
    assert T.count_trials(study) == (2, 0)
    assert sum(t.state == TrialState.COMPLETE for t in trials) == 2
    assert (out / "best.yaml").is_file()


def _has_study(storage: Path) -> bool:
    return bool(optuna.get_all_study_names(T.make_storage(storage)))


def test_stale_trials_by_heartbeat_and_dead_process(tmp_path: Path) -> None:
    """Trials of dead workers become FAIL and are queued again; live ones are left alone."""
    study = optuna.create_study(study_name="h", storage=T.make_storage(tmp_path / "h.log"))
    backend = study._storage
    done = subprocess.run(
        [sys.executable, "-c", "import os; print(os.getpid())"],
        check=True,
        capture_output=True,
        text=True,
    )
    me = worker_identity()
    workers = {
        "dead_here": {**me, "pid": int(done.stdout), "start": None},
        "silent_elsewhere": {**me, "machine": "other-host"},
        "alive_elsewhere": {**me, "machine": "other-host"},
    }
    trials = {}
    for name, worker in workers.items():
        trial = study.ask()
        trial.suggest_float("x", 0.0, 1.0)
        backend.set_trial_system_attr(trial._trial_id, WORKER_ATTR, worker)
        backend.set_trial_system_attr(trial._trial_id, HEARTBEAT_ATTR, time.time())
        trials[name] = trial.number
    time.sleep(1.5)  # past the grace period of 1 s, except for the one that beats again:
    alive_id = study.trials[trials["alive_elsewhere"]]._trial_id
    backend.set_trial_system_attr(alive_id, HEARTBEAT_ATTR, time.time())
    failed = T.fail_stale_trials(study, grace_period=1)
    assert sorted(failed) == sorted([trials["dead_here"], trials["silent_elsewhere"]])
    states = {name: study.trials[n].state for name, n in trials.items()}
    assert states == {
        "dead_here": TrialState.FAIL,
        "silent_elsewhere": TrialState.FAIL,
        "alive_elsewhere": TrialState.RUNNING,
    }
    waiting = study.get_trials(states=(TrialState.WAITING,))
    assert sorted(t.system_attrs["failed_trial"] for t in waiting) == sorted(failed)
    assert all(WORKER_ATTR not in t.system_attrs for t in waiting)
    # A retried failure is replaced by its retry: 0 finished, 1 running.
    assert T.count_trials(study) == (0, 1)
    assert T.fail_stale_trials(study, grace_period=60) == []  # the live one is left alone
    # Retries stop after max_retry failures of the same original trial.
    retry = study.trials[-1]
    T.retry_trial(study, retry, max_retry=1)
    assert len(study.trials) == 5


# --- several seeds and their aggregate -----------------------------------------------------
def test_aggregates_of_per_seed_values() -> None:
    values = [0.9, 0.3, 0.6]
    assert objective.aggregate(values, "worst") == 0.3
    assert objective.aggregate(values, "mean") == pytest.approx(0.6)
    assert objective.aggregate(values, "mean-std") == pytest.approx(0.6 - np.std(values))
    assert objective.aggregate([0.5], "mean-std") == 0.5  # one seed: every aggregate is it
    assert math.isnan(objective.aggregate([0.5, math.nan], "worst"))  # NaN: the trial fails
    with pytest.raises(ValueError, match="Unknown aggregate 'median'"):
        objective.aggregate(values, "median")


@pytest.mark.parametrize("how", ["worst", "mean-std"])
def test_a_trial_trains_every_seed_and_scores_their_aggregate(how: str) -> None:
    study = T.tune(ENV, "ppo-ppo", n_trials=1, **{**FAST, "n_seeds": 2}, aggregate=how)
    assert study.user_attrs["settings"]["seeds"] == [0, 1]
    assert study.user_attrs["settings"]["aggregate"] == how
    trial = study.trials[0]
    per_seed = [trial.user_attrs[f"seed_{s}.value"] for s in (0, 1)]
    assert trial.user_attrs["seed_values"] == per_seed
    assert trial.user_attrs["seeds"] == [0, 1]
    assert per_seed[0] != per_seed[1]  # other seeds, other runs
    assert trial.value == pytest.approx(objective.aggregate(per_seed, how))
    assert trial.user_attrs["mean_return"] == pytest.approx(np.mean(per_seed))
    # The pruner saw seed 0's curve, then the running aggregate of seeds 0 and 1, at
    # seed * (budget + 1) + steps.
    steps = trial.intermediate_values
    assert sorted(steps) == [0, 150, 300, 301, 451, 601]
    assert steps[300] == pytest.approx(per_seed[0])
    assert steps[601] == pytest.approx(trial.value)


class _PruneFrom(optuna.pruners.BasePruner):
    """Prunes once a trial has reported at ``step`` or later."""

    def __init__(self, step: int) -> None:
        self.step = step

    def prune(self, study: optuna.Study, trial: optuna.trial.FrozenTrial) -> bool:
        return max(trial.intermediate_values, default=-1) >= self.step


def test_pruning_with_several_seeds_stops_in_any_seed_but_never_at_the_end() -> None:
    settings = in_memory_settings(n_seeds=2, warmup_fraction=0.0, budget=300, eval_freq=150)
    # Every evaluation of the last seed but its final one can prune the trial.
    for prune_from, state in ((601, TrialState.COMPLETE), (451, TrialState.PRUNED)):
        study = optuna.create_study(direction="maximize", pruner=_PruneFrom(prune_from))
        study.optimize(objective.Objective(settings, own_heartbeat=False), n_trials=1)
        assert study.trials[0].state == state, prune_from
    assert max(study.trials[0].intermediate_values) == 451
    # Pruned at the start of seed 1: seed 0 is recorded, seed 1 is not.
    study = optuna.create_study(direction="maximize", pruner=_PruneFrom(301))
    study.optimize(objective.Objective(settings, own_heartbeat=False), n_trials=1)
    trial = study.trials[0]
    assert trial.state == TrialState.PRUNED
    assert "seed_0.value" in trial.user_attrs and "seed_1.value" not in trial.user_attrs
    assert trial.user_attrs["seed_values"] == [trial.user_attrs["seed_0.value"]]


def test_a_study_from_before_the_aggregate_resumes_as_the_mean(tmp_path: Path) -> None:
    storage = tmp_path / "study.log"
    study = T.tune(ENV, "ppo-ppo", n_trials=1, storage=storage, study_name="old", **FAST)
    old = {k: v for k, v in study.user_attrs["settings"].items() if k not in ("aggregate", "seeds")}
    study.set_user_attr("settings", old)  # as `pamdp tune` wrote it before
    resumed = T.tune(
        ENV, "ppo-ppo", n_trials=1, storage=storage, study_name="old", aggregate="mean", **FAST
    )
    assert len(resumed.trials) == 1
    with pytest.raises(ValueError, match="aggregate 'mean' -> 'worst'"):
        T.tune(ENV, "ppo-ppo", n_trials=1, storage=storage, study_name="old", **FAST)
    T.write_report(resumed, tmp_path / "out")  # reports of old studies still work
    report = (tmp_path / "out" / "report.md").read_text()
    assert "objective: mean of the final mean_return" in report


# --- studies around the preset block ------------------------------------------------------
def test_a_study_around_the_preset_samples_only_its_params(
    tmp_path: Path, trained: list[dict]
) -> None:
    """With params, a trial trains the preset block with only the keys those parameters own
    changed: values off the space's grid (n_steps 64, ent_coef 0) stay the block's."""
    params = ["discrete.gamma", "hybrid.discrete_turn"]
    study = T.tune(ENV, "ppo-ppo", n_trials=3, params=params, **FAST)
    expected = fast_block()
    assert trained[0] == expected  # trial 0 is still the block
    assert study.user_attrs["settings"]["params"] == params
    for trial, hyper in zip(study.trials[1:], trained[1:], strict=True):
        assert set(trial.params) == set(params)
        turn = trial.params["hybrid.discrete_turn"]
        assert hyper["hybrid"] == {**expected["hybrid"], "turn_steps": [turn, 2 * turn]}
        gamma = trial.params["discrete.gamma"]
        assert hyper["discrete"] == {**expected["discrete"], "gamma": gamma}
        assert hyper["continuous"] == expected["continuous"]
        assert trial.user_attrs["hyperparams"] == hyper
    T.write_report(study, tmp_path)
    report = (tmp_path / "report.md").read_text()
    assert "- searched: discrete.gamma, hybrid.discrete_turn only" in report
    best = yaml.safe_load((tmp_path / "best.yaml").read_text())["ppo-ppo"]
    assert best["discrete"]["n_steps"] == 64 and best["discrete"]["ent_coef"] == 0.0


def test_a_parameter_owns_the_kwargs_it_changes(monkeypatch: pytest.MonkeyPatch) -> None:
    from pamdp.experiments.tune.around import owned_keys, space_parameters

    monkeypatch.setattr(preset, "env_preset_file", env_preset_file)  # the packaged presets
    hyper, _ = preset.preset_hyperparams("Goal-v0", "dqn-sac")
    fixed, _ = preset.space_params("dqn-sac", hyper)
    assert owned_keys("dqn-sac", "discrete.train_freq", fixed) == {
        ("discrete", ("train_freq",)), ("discrete", ("gradient_steps",))
    }
    assert owned_keys("dqn-sac", "discrete.subsample_steps", fixed) == {
        ("discrete", ("gradient_steps",))
    }
    assert owned_keys("dqn-sac", "hybrid.continuous_share", fixed) == {("hybrid", ("turn_steps",))}
    assert owned_keys("dqn-sac", "continuous.net_arch", fixed) == {
        ("continuous", ("policy_kwargs", "net_arch"))
    }
    names = space_parameters("dqn-sac")
    assert "discrete.gamma" in names and "continuous.ent_coef" in names
    assert len(names) == len(set(names))


def test_a_nested_kwarg_is_set_beside_the_blocks_others() -> None:
    """Tuning QR-DQN's network keeps the block's n_quantiles in the same policy_kwargs."""
    from pamdp.experiments.tune.around import around_preset

    block = {
        "hybrid": {"share_experience": True},
        "discrete": {"learning_rate": "anneal_1e-3_0.5",
                     "policy_kwargs": {"net_arch": [32, 32], "n_quantiles": 7}},
        "continuous": {"ent_coef": "auto_0.05"},
    }
    trial = optuna.trial.FixedTrial({"discrete.net_arch": "medium"})
    hyper = around_preset(trial, "qrdqn-sac", block, ["discrete.net_arch"])
    assert hyper["discrete"] == {"learning_rate": "anneal_1e-3_0.5",
                                 "policy_kwargs": {"net_arch": [256, 256], "n_quantiles": 7}}
    assert hyper["hybrid"] == block["hybrid"] and hyper["continuous"] == block["continuous"]
    assert block["discrete"]["policy_kwargs"]["net_arch"] == [32, 32]  # not changed in place


def test_a_study_keeps_its_params_when_resumed(tmp_path: Path) -> None:
    storage = tmp_path / "study.log"
    T.tune(ENV, "ppo-ppo", n_trials=1, storage=storage, study_name="a", params=["discrete.gamma"],
           **FAST)
    with pytest.raises(ValueError, match=re.escape("params ['discrete.gamma'] -> []")):
        T.tune(ENV, "ppo-ppo", n_trials=1, storage=storage, study_name="a", **FAST)


# --- the preset block as trial 0 ----------------------------------------------------------
def test_preset_values_map_onto_the_search_space(monkeypatch: pytest.MonkeyPatch) -> None:
    """Platform's ppo-ppo block (an experimental one, from a study) lies inside the space: its
    parameters rebuild it exactly, also where two parameters make one kwarg (turn_steps)."""
    monkeypatch.setattr(preset, "env_preset_file", env_preset_file)  # the packaged presets
    hyper, source = preset.preset_hyperparams("Platform-v0", "ppo-ppo")
    assert source == "Platform-v0.yaml, experimental block ppo-ppo"
    params, fixed = preset.space_params("ppo-ppo", hyper)
    assert fixed == {}
    rebuilt = T.sample_hyperparams(optuna.trial.FixedTrial(params), "ppo-ppo")
    for role in ("hybrid", "discrete", "continuous"):
        assert {k: rebuilt[role][k] for k in hyper[role]} == hyper[role], role
    assert params["hybrid.continuous_share"] == 2
    # The hand-set dqn-sac block: its annealed learning rates and off-grid DQN sizes are fixed.
    hyper, source = preset.preset_hyperparams("Platform-v0", "dqn-sac")
    assert source == "Platform-v0.yaml, block dqn-sac"
    params, fixed = preset.space_params("dqn-sac", hyper)
    assert fixed["discrete.learning_rate"] == "anneal_1e-3_0.5"
    assert fixed["continuous.learning_rate"] == "anneal_3e-4_0.5"
    assert params["discrete.subsample_steps"] == 2  # train_freq 4 / gradient_steps 2
    # Keys the block leaves out take the algorithm's defaults (SB3's PPO: 3e-4, gamma 0.99).
    hyper, _ = preset.preset_hyperparams("Platform-v0", "ppo-sac")
    params, fixed = preset.space_params("ppo-sac", hyper)
    assert params["discrete.learning_rate"] == 3e-4 and params["discrete.gamma"] == 0.99
    assert params["discrete.n_steps"] == hyper["discrete"]["n_steps"]
    # What the space cannot say is fixed: SAC's auto_0.05, and PPO's net_arch left at SB3's.
    assert fixed == {"continuous.ent_coef": "auto_0.05", "discrete.policy_kwargs.net_arch": None}


def test_trial_0_trains_the_preset_block_and_the_report_compares_it(
    tmp_path: Path, trained: list[dict]
) -> None:
    study = T.tune(ENV, "ppo-ppo", n_trials=3, **FAST)
    first = study.trials[0]
    expected = fast_block()
    attr = first.user_attrs[PRESET_ATTR]
    assert attr["hyperparams"] == expected and trained[0] == expected
    assert first.user_attrs["hyperparams"] == expected
    # Its parameters are the block's where the space can say them; the rest is fixed for it.
    assert first.params["discrete.batch_size"] == 32
    assert first.params["hybrid.discrete_turn"] == 512
    assert first.params["hybrid.continuous_share"] == 2
    assert first.params["hybrid.partner_epsilon"] == 0.1
    assert attr["fixed"]["discrete.ent_coef"] == 0.0  # below the space's log range
    assert attr["fixed"]["discrete.n_steps"] == 64  # not one of its choices
    assert all(PRESET_ATTR not in t.user_attrs for t in study.trials[1:])
    assert trained[1] == study.trials[1].user_attrs["hyperparams"] != expected

    T.write_report(study, tmp_path)
    report = (tmp_path / "report.md").read_text()
    best = study.best_trial
    line = (
        f"preset block (trial 0): {T.report.fmt(first.value)}; best trial: trial "
        f"{best.number}, {T.report.fmt(best.value)}"
    )
    assert line in report
    verdict = "is the best trial" if best.number == 0 else "The best trial beats the preset"
    assert verdict in report
    assert "`discrete.ent_coef` (0)" in report
    assert "| 0 (preset) | COMPLETE |" in report  # the seeds table


def test_a_study_without_a_preset_file_has_no_preset_trial(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setattr(preset, "env_preset_file", lambda env_id: tmp_path / "none.yaml")
    study = T.tune(ENV, "ppo-ppo", n_trials=1, **FAST)
    assert PRESET_ATTR not in study.trials[0].user_attrs
    T.write_report(study, tmp_path / "out")
    assert "No preset trial" in (tmp_path / "out" / "report.md").read_text()


def test_an_environment_without_a_preset_file_starts_from_the_generic_block(
    monkeypatch: pytest.MonkeyPatch, tmp_path: Path
) -> None:
    monkeypatch.setattr(preset, "env_preset_file", env_preset_file)  # not the fast preset
    monkeypatch.setattr(pamdp.presets, "preset_file", lambda env_id: tmp_path / "none.yaml")
    hyper, source = preset.preset_hyperparams(ENV, "ppo-sac")
    generic = load_preset(ENV, "ppo-sac")
    assert source == f"{GENERIC_PRESET_FILE}, block ppo-sac"
    assert hyper["discrete"] == generic.discrete and hyper["continuous"] == generic.continuous


# --- pruning and failures -----------------------------------------------------------------
class _PruneAfterFirstReport(optuna.pruners.BasePruner):
    def prune(self, study: optuna.Study, trial: optuna.trial.FrozenTrial) -> bool:
        return len(trial.intermediate_values) >= 2


def in_memory_settings(**overrides: Any) -> Any:
    """Settings of a one-trial, in-memory study of PPO-PPO on the bandit."""
    kwargs = {
        "n_trials": 1, "aggregate": "worst", "metric": "auto", "storage": None, "study_name": None,
        "timeout": None, "n_jobs": 1, "sampler_seed": 0, "n_startup_trials": 2,
        "pruner": "median", "warmup_fraction": 0.25, "heartbeat_interval": 60,
        "grace_period": None, "max_retry": 2, **FAST,
    }
    return make_settings(ENV, "ppo-ppo", **{**kwargs, **overrides})


def test_pruned_trial_stops_training() -> None:
    settings = in_memory_settings(
        n_seeds=2, n_startup_trials=0, warmup_fraction=0.0, budget=600, eval_freq=100
    )
    study = optuna.create_study(direction="maximize", pruner=_PruneAfterFirstReport())
    study.optimize(objective.Objective(settings, own_heartbeat=False), n_trials=1)
    trial = study.trials[0]
    assert trial.state == TrialState.PRUNED
    assert sorted(trial.intermediate_values) == [0, 100]  # stopped at the 2nd evaluation
    assert "seed_1.mean_return" not in trial.user_attrs  # the second seed never ran

    pruner = workers.make_pruner(settings)
    assert isinstance(pruner, optuna.pruners.MedianPruner)


def test_a_trial_that_reached_its_budget_is_not_pruned() -> None:
    settings = in_memory_settings(warmup_fraction=0.0, budget=300, eval_freq=150)
    for prune_from, state in ((300, TrialState.COMPLETE), (150, TrialState.PRUNED)):
        study = optuna.create_study(direction="maximize", pruner=_PruneFrom(prune_from))
        study.optimize(objective.Objective(settings, own_heartbeat=False), n_trials=1)
        assert study.trials[0].state == state, prune_from
    assert max(study.trials[0].intermediate_values) == 150  # the pruned one stopped there


def test_median_pruner_prunes_a_poor_trial() -> None:
    settings = in_memory_settings()
    study = optuna.create_study(direction="maximize", pruner=workers.make_pruner(settings))

    def objective(trial: optuna.Trial) -> float:
        level = trial.suggest_float("level", 0.0, 1.0)
        for step in (0, 100, 200, 300):
            trial.report(level, step)
            if trial.should_prune():
                raise optuna.TrialPruned()
        return level

    for level in (0.9, 0.8, 0.1):
        study.enqueue_trial({"level": level})
    study.optimize(objective, n_trials=3)
    assert [t.state for t in study.trials] == [TrialState.COMPLETE] * 2 + [TrialState.PRUNED]
    assert sorted(study.trials[2].intermediate_values) == [0, 100]  # warm-up: 75 steps


def test_invalid_hyperparameters_are_pruned_and_nan_fails(monkeypatch: pytest.MonkeyPatch) -> None:
    def invalid_ppo(trial: optuna.Trial, prefix: str) -> dict:
        trial.suggest_float(f"{prefix}.x", 0.0, 1.0)
        return {"n_steps": 1}  # SB3: "`n_steps * n_envs` must be greater than 1"

    monkeypatch.setitem(T.SAMPLERS, "ppo", invalid_ppo)
    study = T.tune(ENV, "ppo-ppo", n_trials=2, **FAST)
    # Trial 0 trains the preset block as it is, whatever the space samples.
    assert _states(study) == {"COMPLETE": 1, "PRUNED": 1}
    assert PRESET_ATTR in study.trials[0].user_attrs
    assert "n_steps" in study.trials[1].user_attrs["error"]

    monkeypatch.undo()
    nan = Evaluation(np.array([math.nan]), np.array([3]), np.array([]))
    monkeypatch.setattr(objective.Objective, "_train", lambda self, *a, **k: nan)
    study = T.tune(ENV, "ppo-ppo", n_trials=2, **FAST)  # failures count: the study ends
    assert _states(study) == {"FAIL": 2}
    assert study.trials[0].user_attrs["error"] == "the objective is nan"


# --- input errors -------------------------------------------------------------------------
@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"pair": "sac-ppo"}, "'sac' cannot be the discrete half"),
        ({"pair": "ppo-dqn"}, "'dqn' cannot be the continuous half"),
        ({"pair": "foo-sac"}, "Unknown algorithm 'foo'"),
        ({"pair": "trpo-sac"}, "No search space for algorithm 'trpo'"),
        ({"pair": "ppo"}, "DISCRETE-CONTINUOUS"),
        ({"budget": 0}, "budget must be a positive"),
        ({"metric": "reward"}, "Unknown metric 'reward'"),
        ({"metric": "success_rate"}, "does not report is_success"),
        ({"env_id": "NoSuchEnv-v0"}, "Unknown environment 'NoSuchEnv-v0'"),
        ({"n_jobs": 2}, "n_jobs > 1 needs a storage"),
        ({"n_seeds": 0}, "n_seeds must be a positive integer"),
        ({"aggregate": "median"}, "Unknown aggregate 'median'"),
        ({"params": ["discrete.gama"]}, "has no parameter 'discrete.gama'; it has hybrid."),
        ({"params": [""]}, "params must name at least one parameter"),
        ({"pair": "hppo", "params": ["algo.gamma"]}, "hppo is a baseline"),
    ],
)
def test_bad_input_is_a_clear_value_error(kwargs: dict, message: str) -> None:
    call = {"env_id": ENV, "pair": "ppo-sac", "budget": 300, "n_trials": 1, **kwargs}
    with pytest.raises(ValueError, match=re.escape(message)):
        T.tune(call.pop("env_id"), call.pop("pair"), **call)


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--pair", "sac-ppo"], "cannot be the discrete half"),
        (["--pair", "foo-sac"], "Unknown algorithm 'foo'"),
        (["--pair", "ppo-sac", "--budget", "-5"], "budget must be a positive"),
        (["--pair", "ppo-sac", "--report-only"], "No study storage at"),
        (["--pair", "ppo-sac", "--params", "discrete.gamma,x"], "has no parameter 'x'"),
    ],
)
def test_main_exits_2_with_one_line(
    args: list[str], message: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    assert T.main(["--env", ENV, "--output", str(tmp_path / "o"), *args]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("pamdp tune: error:") and message in err and "\n" not in err


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--algo", "pdqn"], "invalid choice: 'pdqn'"),
        (["--algo", "hsac", "--pair", "ppo-sac"], "not allowed with argument"),
        ([], "one of the arguments --pair --algo is required"),
    ],
)
def test_main_needs_one_pair_or_one_baseline(
    args: list[str], message: str, capsys: pytest.CaptureFixture[str]
) -> None:
    assert T.main(["--env", ENV, *args]) == 2
    assert message in capsys.readouterr().err


def test_cli_knows_tune(capsys: pytest.CaptureFixture[str]) -> None:
    from pamdp import cli

    assert cli.main(["tune", "--metric", "nonsense", "--env", ENV, "--pair", "ppo-sac"]) == 2
    assert "invalid choice" in capsys.readouterr().err
    assert cli.main(["nope"]) == 2
    assert "tune" in capsys.readouterr().err
    assert cli.main(["--help"]) == 0
    assert "tune" in capsys.readouterr().out


# --- baselines ----------------------------------------------------------------------------
@pytest.mark.parametrize("algo", list(T.BASELINE_SAMPLERS))
def test_a_baseline_space_builds_the_baseline(algo: str) -> None:
    from pamdp.baselines import make_baseline

    study = optuna.create_study(sampler=optuna.samplers.RandomSampler(seed=0))
    for _ in range(3):
        trial = study.ask()
        hyper = T.sample_hyperparams(trial, algo)
        assert list(hyper) == ["algo"] and all(p.startswith("algo.") for p in trial.params)
        kwargs = hyper["algo"]
        assert yaml.safe_load(yaml.safe_dump(kwargs)) == kwargs  # JSON/YAML-safe: lists
        agent = make_baseline(algo, ENV, seed=0, device="cpu", **kwargs)
        for key, value in kwargs.items():
            stored = getattr(agent.config, key)
            assert (list(stored) if isinstance(stored, tuple) else stored) == value, key
        study.tell(trial, 0.0)


@pytest.mark.slow
@pytest.mark.parametrize("algo", list(T.BASELINE_SAMPLERS))
def test_a_baseline_study_starts_from_the_published_settings(algo: str, tmp_path: Path) -> None:
    study = T.tune(ENV, algo, n_trials=2, storage=tmp_path / "study.log", study_name="b",
                   **FAST)
    first = study.trials[0]
    assert first.user_attrs[preset.PRESET_ATTR]["hyperparams"] == {"algo": {}}
    assert "published settings" in first.user_attrs[preset.PRESET_ATTR]["source"]
    assert first.user_attrs["hyperparams"] == {"algo": {}}  # trained exactly as published
    assert study.trials[1].user_attrs["hyperparams"]["algo"]  # sampled
    written = T.write_report(study, tmp_path / "report")
    best = yaml.safe_load(written["best.yaml"].read_text())
    assert best["algo"] == algo and best["total_timesteps"] == FAST["budget"]
    report = written["report.md"].read_text()
    assert f"baseline: {algo}" in report
    assert f"pamdp train -m algo={algo} env.id={ENV} total_timesteps=300" in report


def test_a_baseline_study_refuses_a_reward_scale() -> None:
    with pytest.raises(ValueError, match="tune it without env_wrapper and reward_scale"):
        T.tune(ENV, "hsac", n_trials=1, reward_scale=0.5, **FAST)


def test_the_check_command_of_a_baseline_is_a_pamdp_train_sweep() -> None:
    settings = {"pair": "hsac", "env_id": "Platform-v0", "budget": 50_000, "n_seeds": 3}
    command = T.check_command(settings, "best.yaml", {"lr_q": 0.001, "hidden_layers": [256, 256],
                                                      "scale_state": True})
    assert command == (
        "pamdp train -m algo=hsac env.id=Platform-v0 total_timesteps=50000 "
        "seed='range(100,105)' +algo.kwargs.lr_q=0.001 +algo.kwargs.hidden_layers=[256,256] "
        "+algo.kwargs.scale_state=true"
    )
