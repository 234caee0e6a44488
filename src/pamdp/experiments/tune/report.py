"""The report of a study: ``best.yaml`` (the best trial as a preset block), ``trials.csv``,
``report.md`` (trials by state, the preset trial against the best, every seed's value, the
command that checks ``best.yaml`` on seeds the study never trained on) and the plots
``history.png`` and ``importance.png``."""

from __future__ import annotations

import os
import sys
import warnings
from collections import Counter
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import optuna
import yaml
from optuna.exceptions import ExperimentalWarning
from optuna.trial import FrozenTrial, TrialState

from pamdp.checks import one_line
from pamdp.experiments.tune.preset import PRESET_ATTR
from pamdp.experiments.tune.settings import LEGACY_STUDY_VALUES
from pamdp.experiments.tune.spaces import is_baseline, sample_hyperparams
from pamdp.save_util import atomic_write_text

#: The first seed of the check on new seeds that the report prints (issue 16: "report seeds
#: that no choice used, e.g. 100-109").
CHECK_FIRST_SEED = 100
CHECK_SEEDS = 5


class _PresetDumper(yaml.SafeDumper):
    """Block mappings, flow lists (``net_arch: [64, 64]``), like the preset files."""


_PresetDumper.add_representer(
    list, lambda dumper, data: dumper.represent_sequence("tag:yaml.org,2002:seq", data, True)
)


def _seeds(settings: Mapping[str, Any]) -> list[int]:
    return list(settings.get("seeds", range(settings.get("n_seeds", 1))))


def _seed_range(seeds: Sequence[int]) -> str:
    if list(seeds) == list(range(seeds[0], seeds[0] + len(seeds))) and len(seeds) > 2:
        return f"{seeds[0]}-{seeds[-1]}"
    return ", ".join(map(str, seeds))


def preset_yaml(study: optuna.Study, trial: FrozenTrial | None = None) -> str:
    """The preset file of ``trial`` (default: the best trial) of a ``pamdp tune`` study.

    :raises ValueError: if the study has no complete trial or was not made by ``pamdp tune``.
    """
    settings = study.user_attrs.get("settings")
    if settings is None:
        raise ValueError(f"Study {study.study_name!r} was not created by `pamdp tune`.")
    if trial is None:
        try:
            trial = study.best_trial
        except ValueError as e:
            raise ValueError(f"Study {study.study_name!r} has no complete trial yet.") from e
    hyper = trial.user_attrs.get("hyperparams")
    if hyper is None:
        hyper = sample_hyperparams(optuna.trial.FixedTrial(trial.params), settings["pair"])
    aggregate = settings.get("aggregate", LEGACY_STUDY_VALUES["aggregate"])
    header = (
        f"# Tuned by `pamdp tune` ({study.study_name}, trial {trial.number}, "
        f"objective={trial.value:.6g}, budget {settings['budget']}, "
        f"seeds {settings['n_seeds']})\n"
        f"# env {settings['env_id']}, objective = {aggregate} of the final "
        f"{settings['metric']} over seeds {_seed_range(_seeds(settings))}\n"
    )
    if is_baseline(settings["pair"]):
        # A baseline has no preset file: the kwargs of `pamdp train algo=NAME` (its
        # published settings with these replaced).
        body = {"algo": settings["pair"], "total_timesteps": settings["budget"],
                "kwargs": hyper["algo"]}
        return header + yaml.dump(body, Dumper=_PresetDumper, sort_keys=False)
    entry: dict[str, Any] = {"total_timesteps": settings["budget"]}
    if settings.get("env_wrapper"):
        entry["env_wrapper"] = settings["env_wrapper"]
    entry.update(hyper)
    if settings.get("reward_scale", 1.0) != 1.0:
        entry["hybrid"] = {**entry.get("hybrid", {}), "reward_scale": settings["reward_scale"]}
    body = yaml.dump({settings["pair"]: entry}, Dumper=_PresetDumper, sort_keys=False)
    return header + body


def check_command(
    settings: Mapping[str, Any], best_yaml: str | os.PathLike, kwargs: Mapping[str, Any] = ()
) -> str:
    """The command that trains ``best_yaml`` on seeds the study never trained on (from
    :data:`CHECK_FIRST_SEED`, or past the study's seeds): ``benchmarks/learning.py`` for a
    pair, a ``pamdp train -m`` sweep with the trial's ``kwargs`` for a baseline."""
    first = max(CHECK_FIRST_SEED, max(_seeds(settings), default=0) + 1)
    if is_baseline(settings["pair"]):
        overrides = " ".join(
            f"+algo.kwargs.{key}={_override(value)}" for key, value in dict(kwargs).items()
        )
        return (
            f"pamdp train -m algo={settings['pair']} env.id={settings['env_id']} "
            f"total_timesteps={settings['budget']} seed='range({first},{first + CHECK_SEEDS})' "
            f"{overrides}"
        ).rstrip()
    return (
        f"python benchmarks/learning.py --env {settings['env_id']} --pair {settings['pair']} "
        f"--preset-file {os.fspath(best_yaml)} --first-seed {first} --seeds {CHECK_SEEDS}"
    )


def _override(value: Any) -> str:
    """``value`` as a Hydra command-line value."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, list | tuple):
        return "[" + ",".join(_override(v) for v in value) + "]"
    if value is None:
        return "null"
    return repr(value) if isinstance(value, float) else str(value)


def preset_trial(trials: Sequence[FrozenTrial]) -> FrozenTrial | None:
    """The trial that trained the preset block: its complete run if any, else its last try."""
    tries = [t for t in trials if PRESET_ATTR in t.user_attrs]
    complete = [t for t in tries if t.state == TrialState.COMPLETE]
    return (complete or tries or [None])[0 if complete else -1]


def _save_figure(ax: Any, path: Path) -> None:
    import matplotlib.pyplot as plt

    figure = ax.figure if hasattr(ax, "figure") else ax.flat[0].figure
    figure.tight_layout()
    tmp = path.with_name(f".{path.name}.tmp")
    figure.savefig(tmp, format="png", dpi=120)
    plt.close(figure)
    os.replace(tmp, path)


def _varying_params(trials: Sequence[FrozenTrial]) -> list[str]:
    names = set.intersection(*(set(t.params) for t in trials)) if trials else set()
    return sorted(n for n in names if len({repr(t.params[n]) for t in trials}) > 1)


def _trial_result(trial: FrozenTrial) -> str:
    if trial.state == TrialState.COMPLETE:
        return fmt(trial.value)
    return trial.state.name.lower()


def _preset_lines(trials: Sequence[FrozenTrial], best: FrozenTrial | None) -> list[str]:
    """The line that says whether the best trial beat the preset block."""
    preset = preset_trial(trials)
    if preset is None:
        return ["No preset trial: the study was made without one (no preset file, or before "
                "`pamdp tune` queued the preset block).", ""]
    attr = preset.user_attrs[PRESET_ATTR]
    first = preset.system_attrs.get("failed_trial", preset.number)
    best_text = "none complete" if best is None else f"trial {best.number}, {fmt(best.value)}"
    lines = [f"preset block (trial {first}): {_trial_result(preset)}; best trial: {best_text}", ""]
    if best is not None and preset.state == TrialState.COMPLETE:
        verdict = (
            "The preset block is the best trial."
            if best.number == preset.number
            else f"The best trial beats the preset block by {fmt(best.value - preset.value)}."
        )
        lines += [verdict, ""]
    lines += [f"The preset block is {attr['source']}."]
    fixed = attr.get("fixed", {})
    if fixed:
        keys = ", ".join(
            f"`{k}` ({'default' if v is None else fmt(v)})" for k, v in sorted(fixed.items())
        )
        lines += [f"Outside the search space, fixed for that trial: {keys}."]
    return [*lines, ""]


def _seed_value(trial: FrozenTrial, seed: int) -> float | None:
    """A seed's final value (studies made before ``seed_S.value`` existed: ``seed_S.<metric>``
    of their only metric that is set)."""
    attrs = trial.user_attrs
    if f"seed_{seed}.value" in attrs:
        return attrs[f"seed_{seed}.value"]
    return attrs.get(f"seed_{seed}.success_rate", attrs.get(f"seed_{seed}.mean_return"))


def _seed_table(trials: Sequence[FrozenTrial], seeds: Sequence[int]) -> list[str]:
    """Every seed's final value of every trial that finished a seed, best first."""
    ran = [t for t in trials if any(_seed_value(t, s) is not None for s in seeds)]
    if not ran:
        return []
    ran.sort(key=lambda t: (t.state != TrialState.COMPLETE, -(t.value or 0.0), t.number))
    lines = [
        "## Seeds",
        "",
        "| trial | state | objective | " + " | ".join(f"seed {s}" for s in seeds) + " |",
        "|---:|---|---:|" + "---:|" * len(seeds),
    ]
    for t in ran:
        values = " | ".join(fmt(_seed_value(t, s)) for s in seeds)
        label = f"{t.number} (preset)" if PRESET_ATTR in t.user_attrs else str(t.number)
        objective = fmt(t.value) if t.state == TrialState.COMPLETE else "—"
        lines.append(f"| {label} | {t.state.name} | {objective} | {values} |")
    return [*lines, ""]


def write_report(study: optuna.Study, output_dir: str | os.PathLike) -> dict[str, Path]:
    """Write ``best.yaml``, ``trials.csv``, ``report.md``, ``history.png`` and
    ``importance.png`` of ``study`` into ``output_dir`` (what cannot be made, e.g. the
    importance before two trials completed, is explained in ``report.md`` instead).

    :return: the written files by name.
    """
    out = Path(output_dir)
    out.mkdir(parents=True, exist_ok=True)
    written: dict[str, Path] = {}
    settings = study.user_attrs.get("settings", {})
    trials = study.get_trials(deepcopy=False)
    complete = [t for t in trials if t.state == TrialState.COMPLETE]
    best = study.best_trial if complete else None
    seeds = _seeds(settings) if settings else []
    lines = [f"# Tuning: {study.study_name}", ""]
    if settings:
        aggregate = settings.get("aggregate", LEGACY_STUDY_VALUES["aggregate"])
        lines += [
            f"- environment: {settings['env_id']}, "
            f"{'baseline' if is_baseline(settings['pair']) else 'pair'}: {settings['pair']}",
            f"- budget: {settings['budget']} PAMDP steps per trial and seed, seeds: "
            f"{_seed_range(seeds)} (every trial trains on these)",
            f"- objective: {aggregate} of the final {settings['metric']} over the seeds, "
            f"evaluated every {settings['eval_freq']} steps over "
            f"{settings['n_eval_episodes']} episodes",
        ]
        if settings.get("params"):
            lines.append(
                f"- searched: {', '.join(settings['params'])} only; every other setting is the "
                "preset block's"
            )
        lines.append("")
    states = Counter(t.state.name for t in trials)
    lines += ["## Trials by state", "", "| state | trials |", "|---|---:|"]
    lines += [f"| {state} | {states[state]} |" for state in sorted(states)]
    lines += [f"| total | {len(trials)} |", ""]

    lines += ["## Best trial", ""]
    lines += _preset_lines(trials, best)
    if best is not None and settings:
        text = preset_yaml(study, best)
        atomic_write_text(out / "best.yaml", text)
        written["best.yaml"] = out / "best.yaml"
        per_seed = ", ".join(
            f"seed {s}: {fmt(_seed_value(best, s))}" for s in seeds
        )
        lines += [
            f"Trial {best.number}: objective {best.value:.6g} ({per_seed}; mean return "
            f"{fmt(best.user_attrs.get('mean_return'))}, success rate "
            f"{fmt(best.user_attrs.get('success_rate'))}).",
            "",
            "| parameter | value |",
            "|---|---|",
            *(f"| {name} | {fmt(value)} |" for name, value in best.params.items()),
            "",
            "Baseline kwargs (`best.yaml`):" if is_baseline(settings["pair"])
            else "Preset (`best.yaml`):",
            "",
            "```yaml",
            text.rstrip(),
            "```",
            "",
            f"The seeds you tune on are never the seeds you report: the study chose this trial "
            f"on seeds {_seed_range(seeds)}. Check it on new ones before adopting it:",
            "",
            "```",
            check_command(settings, out / "best.yaml",
                          (best.user_attrs.get("hyperparams") or {}).get("algo", {})),
            "```",
            "",
        ]
    else:
        lines += ["No complete trial yet.", ""]
    lines += _seed_table(trials, seeds)

    errors = Counter(t.user_attrs["error"] for t in trials if "error" in t.user_attrs)
    if errors:
        lines += ["## Errors", "", "| trials | error |", "|---:|---|"]
        lines += [f"| {n} | {message} |" for message, n in errors.most_common()]
        lines += [""]

    try:
        frame = study.trials_dataframe()
    except ImportError as e:
        lines += [f"trials.csv skipped: {e}", ""]
    else:
        atomic_write_text(out / "trials.csv", frame.to_csv(index=False))
        written["trials.csv"] = out / "trials.csv"

    lines += ["## Plots", ""]
    lines += _plots(study, complete, out, written)
    atomic_write_text(out / "report.md", "\n".join(lines).rstrip() + "\n")
    written["report.md"] = out / "report.md"
    return written


def _plots(
    study: optuna.Study, complete: list[FrozenTrial], out: Path, written: dict[str, Path]
) -> list[str]:
    try:
        import matplotlib

        if "matplotlib.pyplot" not in sys.modules:
            matplotlib.use("Agg")
        from optuna.visualization import matplotlib as optuna_plots
    except ImportError as e:
        return [f"Plots skipped: {e} (`pip install matplotlib`)."]
    lines = []
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ExperimentalWarning)
        warnings.simplefilter("ignore", UserWarning)
        if complete:
            _save_figure(optuna_plots.plot_optimization_history(study), out / "history.png")
            written["history.png"] = out / "history.png"
            lines += ["![optimisation history](history.png)", ""]
        else:
            lines += ["Optimisation history skipped: no complete trial yet.", ""]
        varying = _varying_params(complete)
        if len(complete) < 2 or not varying:
            lines += [
                "Parameter importance skipped: it needs at least 2 complete trials with "
                f"different parameters (have {len(complete)}).",
            ]
            return lines
        try:
            importance = optuna.importance.get_param_importances(study, params=varying)
            _save_figure(
                optuna_plots.plot_param_importances(study, params=varying), out / "importance.png"
            )
        except (ValueError, RuntimeError, ZeroDivisionError) as e:
            lines += [f"Parameter importance skipped: {one_line(e)}"]
            return lines
        written["importance.png"] = out / "importance.png"
        lines += [
            "![parameter importance](importance.png)",
            "",
            "Parameter importance (PED-ANOVA, Optuna's default evaluator):",
            "",
            "| parameter | importance |",
            "|---|---:|",
            *(f"| {name} | {value:.3f} |" for name, value in importance.items()),
        ]
    return lines


def fmt(value: Any) -> str:
    if isinstance(value, float):
        return f"{value:.4g}"
    return "n/a" if value is None else str(value)

