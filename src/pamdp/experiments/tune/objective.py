"""The objective of a study: train the trial's pair on every seed, score it by a robust
aggregate of the seeds' final evaluations.

Each seed trains exactly as a run of ``benchmarks/learning.py`` would (one ``learn`` call of
the whole budget), one seed after the other. Optuna's pruner sees one curve per trial: at step
``i * (budget + 1) + t`` (``i`` the seed's index, ``t`` its PAMDP steps, ``t = budget`` for
its final evaluation) the aggregate, at ``t``, of seeds ``0 .. i``, the ones trained so far.
Every trial follows the same schedule, so the pruner compares like with like, and a trial can
be stopped in any of its seeds, except at its very last evaluation: a trial that reached its
budget is its result, never pruned.

The aggregates (:data:`~pamdp.experiments.tune.settings.AGGREGATES`, :func:`aggregate`):

- ``"worst"`` (the default): the worst seed. The floors a block must meet are per seed ("final
  success ≥ 0.9 on 4 of 5 seeds"), and a block that fails one seed in three is what the
  one-seed studies adopted. With 3 seeds the worst is also steadier than a standard deviation
  of 3 values, and it needs no scale: 0.9 means every seed reached 0.9.
- ``"mean-std"``: the mean minus the (population) standard deviation of the seeds.
- ``"mean"``: the mean, what studies optimised before.
"""

from __future__ import annotations

import contextlib
import copy
import math
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
import optuna

from pamdp.checks import one_line
from pamdp.evaluation import Evaluation
from pamdp.experiments.processes import worker_identity
from pamdp.experiments.tune.around import around_preset
from pamdp.experiments.tune.preset import PRESET_ATTR, preset_hyperparams
from pamdp.experiments.tune.settings import Settings
from pamdp.experiments.tune.spaces import is_baseline, parse_pair, sample_hyperparams
from pamdp.experiments.tune.storage import WORKER_ATTR, heartbeat
from pamdp.presets import env_factory, sb3_arguments


def aggregate(values: Sequence[float], how: str) -> float:
    """The objective of per-seed values: ``"worst"`` (minimum), ``"mean-std"`` (mean minus the
    population standard deviation) or ``"mean"``. A NaN among them makes it NaN.

    :raises ValueError: for another ``how`` or no values.
    """
    array = np.asarray(values, dtype=float)
    if array.size == 0:
        raise ValueError("aggregate needs at least one value.")
    if how == "worst":
        return float(array.min())
    if how == "mean-std":
        return float(array.mean() - array.std())
    if how == "mean":
        return float(array.mean())
    raise ValueError(f"Unknown aggregate {how!r}; choose from worst, mean-std, mean.")


def _value_at(curve: Mapping[int, float], timesteps: int) -> float:
    """A seed's value at ``timesteps``: its evaluation there, else its latest before (every
    seed evaluates at the same steps, so only a curve cut short needs this)."""
    if timesteps in curve:
        return curve[timesteps]
    return curve[max((t for t in curve if t <= timesteps), default=min(curve))]


class _Pruned(Exception):
    def __init__(self, seed: int, timesteps: int, value: float) -> None:
        super().__init__(
            f"pruned in seed {seed} after {timesteps} steps with a running objective of "
            f"{value:.4g}"
        )


def _finite_or_none(value: float) -> float | None:
    return None if value is None or not math.isfinite(value) else float(value)


class Objective:
    """Train the trial's pair with every seed; the :func:`aggregate` of their final metric.

    The trial's kwargs are sampled from the search space (in a study with ``params``: the
    preset block with those parameters sampled, :mod:`pamdp.experiments.tune.around`), except
    for the trial that holds the preset block (:mod:`pamdp.experiments.tune.preset`), which
    trains that block as it is.
    Per seed ``S`` the trial records ``seed_S.value``, ``seed_S.mean_return`` and
    ``seed_S.success_rate``; ``seed_values`` lists the values of the seeds that finished.
    """

    def __init__(self, settings: Settings, own_heartbeat: bool) -> None:
        self.settings = settings
        self.own_heartbeat = own_heartbeat
        self.baseline = is_baseline(settings.pair)
        if not self.baseline:
            self.discrete, self.continuous = parse_pair(settings.pair)
        self.current: int | None = None  # number of the trial being run

    def __call__(self, trial: optuna.Trial) -> float:
        self.current = trial.number
        trial.storage.set_trial_system_attr(trial._trial_id, WORKER_ATTR, worker_identity())
        beat = (
            heartbeat(trial.storage, trial._trial_id, self.settings.heartbeat_interval)
            if self.own_heartbeat
            else contextlib.nullcontext()
        )
        with beat:
            return self._evaluate(trial)

    def _evaluate(self, trial: optuna.Trial) -> float:
        s = self.settings
        if s.params:
            block, _ = preset_hyperparams(s.env_id, s.pair)  # checked by make_settings
            hyper = around_preset(trial, s.pair, block, s.params)
        else:
            hyper = sample_hyperparams(trial, s.pair)
        preset = trial.user_attrs.get(PRESET_ATTR)
        if preset is not None:
            hyper = copy.deepcopy(preset["hyperparams"])
        trial.set_user_attr("hyperparams", hyper)
        trial.set_user_attr("seeds", s.seeds)
        curves: list[dict[int, float]] = []
        values, returns, successes = [], [], []
        for seed in s.seeds:
            curves.append({})
            try:
                evaluation = self._train(trial, hyper, seed, curves)
            except _Pruned as e:
                raise optuna.TrialPruned(str(e)) from None
            except (AssertionError, ValueError, TypeError) as e:
                # Invalid combinations, NaN-poisoned distributions, ...: a pruned trial keeps
                # TPE away from here (a failed one would be ignored by it).
                message = one_line(e)
                trial.set_user_attr("error", message)
                raise optuna.TrialPruned(f"invalid hyperparameters: {message}") from e
            returns.append(evaluation.mean_return)
            successes.append(evaluation.success_rate)
            values.append(float(getattr(evaluation, s.metric)))
            trial.set_user_attr(f"seed_{seed}.value", _finite_or_none(values[-1]))
            trial.set_user_attr(f"seed_{seed}.mean_return", _finite_or_none(returns[-1]))
            trial.set_user_attr(f"seed_{seed}.success_rate", _finite_or_none(successes[-1]))
            trial.set_user_attr("seed_values", [_finite_or_none(v) for v in values])
        trial.set_user_attr("mean_return", _finite_or_none(float(np.mean(returns))))
        trial.set_user_attr("success_rate", _finite_or_none(float(np.mean(successes))))
        value = aggregate(values, s.aggregate)
        if not math.isfinite(value):
            trial.set_user_attr("error", f"the objective is {value}")
        return value  # optuna marks a NaN objective FAIL

    def _train(
        self,
        trial: optuna.Trial,
        hyper: dict[str, dict[str, Any]],
        seed: int,
        curves: list[dict[int, float]],
    ) -> Evaluation:
        """Train one seed; ``curves[-1]`` (this seed's) gets its evaluations, and the running
        aggregate over ``curves`` is reported to the pruner."""
        s = self.settings
        hyper = copy.deepcopy(hyper)
        make_env = env_factory(s.env_id, s.env_wrapper)
        if self.baseline:
            from pamdp.baselines import make_baseline

            policy = make_baseline(s.pair, make_env, seed=seed, device=s.device, **hyper["algo"])
        else:
            from pamdp.hybrid import HybridPolicy

            policy = HybridPolicy(
                make_env,
                (self.discrete, sb3_arguments(hyper["discrete"])),
                (self.continuous, sb3_arguments(hyper["continuous"])),
                seed=seed,
                device=s.device,
                reward_scale=s.reward_scale,
                **hyper["hybrid"],
            )
        index, curve = len(curves) - 1, curves[-1]
        pruned: list[tuple[int, int, float]] = []

        def report(timesteps: int, value: float) -> bool:
            """Record and report this seed's value at ``timesteps``; whether to prune."""
            curve[timesteps] = value
            running = aggregate([_value_at(c, timesteps) for c in curves], s.aggregate)
            trial.report(running, step=index * (s.budget + 1) + timesteps)
            # The final evaluation of the last seed is the trial's result, not a reason to
            # throw the finished trial away.
            last = index == s.n_seeds - 1 and timesteps == s.budget
            if not last and trial.should_prune():
                pruned.append((seed, timesteps, running))
                return True
            return False

        def callback(agent: Any, timesteps: int, evaluation: Evaluation) -> bool:
            # Evaluations from the budget on (a turn may end past it) wait for the final one.
            if timesteps >= s.budget:
                return True
            return not report(int(timesteps), float(getattr(evaluation, s.metric)))

        try:
            policy.learn(
                s.budget,
                eval_env=make_env,
                eval_freq=s.eval_freq,
                n_eval_episodes=s.n_eval_episodes,
                callback=callback,
            )
            if not pruned:
                report(s.budget, float(getattr(policy.eval_history[-1][1], s.metric)))
        finally:
            policy.close()
        if pruned:
            raise _Pruned(*pruned[0])
        return policy.eval_history[-1][1]
