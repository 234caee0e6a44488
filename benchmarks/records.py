"""The JSON record of a benchmark measurement, from which the docs' results page is generated.

A results file (``docs/results/*.json``, or what ``--json PATH`` of ``benchmarks/learning.py``
and ``benchmarks/baselines.py`` writes) holds a JSON list of records. One record is one method
on one environment at one budget, over one or more seeds::

    {
      "method": "hybrid-ppo-sac",           # pamdp's method id: hybrid-<pair> or a baseline
      "env": "Platform-v0",
      "budget": {"steps": 45000},           # or {"episodes": 20000}
      "seeds": [0, 1],
      "runs": [                             # one per seed; null where it was not measured
        {"seed": 0, "best_return": 1.0, "best_success": 1.0,
         "final_return": 1.0, "final_success": 1.0, "wall_seconds": 291.0},
        ...
      ],
      "wall_seconds": 600.0,                # the whole command; null if unknown
      "command": "python benchmarks/learning.py --env Platform-v0 --pair ppo-sac --seeds 2",
      "date": "2026-12-18",
      "commit": "c220360",                  # the code the numbers were measured with
      "title": "...", "notes": "...",       # optional, shown on the page
      "transcribed": "...",                 # optional: where hand-copied numbers came from
      "race": {                             # optional: a run of benchmarks/race.py
        "reference": "hybrid-dqn-sac",      # the method the ratios are taken to
        "solved_runs": 5,                   # runs with an evaluation at >= 90 % success
        "first_solved_steps": 32000.0,      # mean over those runs of their first such
        "first_solved_wall_s": 190.0,       #   evaluation (null if none)
        "wall_per_10k_s": 55.0              # mean wall time per 10,000 PAMDP steps
      },
      "change": "...", "hypothesis": "..."  # optional, both or neither: a candidate change
    }                                       #   to a block, and why it might help

"best" is the best periodic evaluation (the paper's metric) and its success rate, "final" the
greedy evaluation after training; success is Platform's reaching the right edge, Goal's
P(goal). :func:`check_records` is what the docs build runs on every file, so a malformed record
fails the build with its file and key named. :func:`render` is the Results page,
:func:`render_race` the Race page (the records that carry ``race``), :func:`render_candidates` the
table of a file's candidates that a docs page puts where it writes
``<!-- candidates: FILE.json -->`` (``docs/hooks/results.py``).
"""

from __future__ import annotations

import datetime
import json
import math
import subprocess
from collections.abc import Sequence
from pathlib import Path
from typing import Any

RUN_KEYS = ("seed", "best_return", "best_success", "final_return", "final_success",
            "wall_seconds")
REQUIRED = ("method", "env", "budget", "seeds", "runs", "wall_seconds", "command", "date",
            "commit")
OPTIONAL = ("title", "notes", "transcribed", "race", "change", "hypothesis")
#: A record of a candidate change to a block names the change and why it might help, both
#: Markdown; :func:`render_candidates` tabulates such records.
CANDIDATE_KEYS = ("change", "hypothesis")
RACE_KEYS = ("reference", "solved_runs", "first_solved_steps", "first_solved_wall_s",
             "wall_per_10k_s")
BUDGET_UNITS = ("steps", "episodes")


def code_commit() -> str | None:
    """The short commit of the checkout the benchmark runs in (``-dirty`` if it has local
    changes), or ``None`` outside a git checkout."""
    root = Path(__file__).resolve().parents[1]
    try:
        head = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=root, check=True,
                              capture_output=True, text=True).stdout.strip()
        dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no"],
                               cwd=root, check=True, capture_output=True, text=True).stdout
    except (OSError, subprocess.CalledProcessError):
        return None
    return head + ("-dirty" if dirty.strip() else "")


def _number(value: Any) -> float | None:
    if value is None:
        return None
    value = float(value)
    return None if math.isnan(value) else value


def make_record(method: str, env: str, budget: dict[str, int], runs: Sequence[dict[str, Any]],
                command: str, wall_seconds: float | None, **extra: Any) -> dict[str, Any]:
    """A checked record of runs measured now, in this checkout.

    :param runs: one dict per seed with the keys of ``RUN_KEYS`` (NaN or missing: not measured).
    :param extra: ``title``, ``notes``, ``race``, ``change`` and ``hypothesis``.
    """
    rows = [{"seed": int(run["seed"]), **{key: _number(run.get(key)) for key in RUN_KEYS[1:]}}
            for run in runs]
    record = {
        "method": method, "env": env, "budget": budget, "seeds": [row["seed"] for row in rows],
        "runs": rows, "wall_seconds": _number(wall_seconds), "command": command,
        "date": datetime.date.today().isoformat(), "commit": code_commit(), **extra,
    }
    check_record(record, "the new record")
    return record


def write_records(path: Path, records: list[dict[str, Any]]) -> None:
    """Write ``records`` as a results file (replacing ``path``)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(json.dumps(records, indent=1, ensure_ascii=False) + "\n", encoding="utf-8")
    tmp.replace(path)


def check_record(record: Any, where: str) -> None:
    """Raise ``ValueError`` naming ``where`` and the key if ``record`` is not a valid record."""
    if not isinstance(record, dict):
        raise ValueError(f"{where}: a record must be a JSON object, got {type(record).__name__}.")
    missing = [key for key in REQUIRED if key not in record]
    unknown = sorted(set(record) - set(REQUIRED) - set(OPTIONAL))
    if missing or unknown:
        raise ValueError(f"{where}: missing keys {missing}, unknown keys {unknown}.")
    for key in ("method", "env", "command", "date"):
        if not isinstance(record[key], str) or not record[key]:
            raise ValueError(f"{where}: {key!r} must be a non-empty string.")
    budget = record["budget"]
    if (not isinstance(budget, dict) or len(budget) != 1 or next(iter(budget)) not in BUDGET_UNITS
            or not isinstance(next(iter(budget.values())), int)):
        raise ValueError(f"{where}: 'budget' must be {{\"steps\": N}} or {{\"episodes\": N}}, "
                         f"got {budget!r}.")
    runs = record["runs"]
    if not isinstance(runs, list) or not runs:
        raise ValueError(f"{where}: 'runs' must be a non-empty list.")
    for i, run in enumerate(runs):
        if not isinstance(run, dict) or set(run) != set(RUN_KEYS):
            raise ValueError(f"{where}: runs[{i}] must have exactly the keys {list(RUN_KEYS)}.")
        for key in RUN_KEYS[1:]:
            if run[key] is not None and not isinstance(run[key], int | float):
                raise ValueError(f"{where}: runs[{i}].{key} must be a number or null.")
    if record["seeds"] != [run["seed"] for run in runs]:
        raise ValueError(f"{where}: 'seeds' must list the seeds of 'runs' in order.")
    if "race" in record:
        _check_race(record["race"], len(runs), where)
    given = [key for key in CANDIDATE_KEYS if key in record]
    if given and not all(isinstance(record.get(key), str) and record[key]
                         for key in CANDIDATE_KEYS):
        raise ValueError(f"{where}: a candidate's record needs both {list(CANDIDATE_KEYS)} as "
                         f"non-empty strings, got {given}.")


def _check_race(race: Any, n_runs: int, where: str) -> None:
    if not isinstance(race, dict) or set(race) != set(RACE_KEYS):
        raise ValueError(f"{where}: 'race' must have exactly the keys {list(RACE_KEYS)}.")
    if not isinstance(race["reference"], str) or not race["reference"]:
        raise ValueError(f"{where}: race.reference must name a method.")
    solved = race["solved_runs"]
    if not isinstance(solved, int) or not 0 <= solved <= n_runs:
        raise ValueError(f"{where}: race.solved_runs must be an int from 0 to {n_runs}, "
                         f"got {solved!r}.")
    for key in RACE_KEYS[2:]:
        if race[key] is not None and not isinstance(race[key], int | float):
            raise ValueError(f"{where}: race.{key} must be a number or null.")


def load_records(path: Path) -> list[dict[str, Any]]:
    """The checked records of one results file."""
    try:
        records = json.loads(path.read_text(encoding="utf-8"))
    except json.JSONDecodeError as error:
        raise ValueError(f"{path}: not JSON ({error}).") from None
    if not isinstance(records, list):
        raise ValueError(f"{path}: a results file holds a JSON list of records.")
    for i, record in enumerate(records):
        check_record(record, f"{path}, record {i}")
    return records


def _cell(value: float | None, digits: int) -> str:
    return "—" if value is None else f"{value:.{digits}f}"


def _mean_std(values: list[float | None], digits: int) -> str:
    known = [v for v in values if v is not None]
    if not known:
        return "—"
    mean = sum(known) / len(known)
    if len(known) == 1:
        return f"{mean:.{digits}f}"
    std = math.sqrt(sum((v - mean) ** 2 for v in known) / (len(known) - 1))
    return f"{mean:.{digits}f} ± {std:.{digits}f}"


def _budget(record: dict[str, Any]) -> str:
    unit, amount = next(iter(record["budget"].items()))
    return f"{amount:,} {'PAMDP steps' if unit == 'steps' else 'episodes'}"


DIGITS = {"Goal-v0": 2}
ORDER = ("Platform-v0", "Goal-v0", "Moving-v0", "Sliding-v0")


def _envs(records: list[dict[str, Any]]) -> list[str]:
    return sorted({record["env"] for record in records},
                  key=lambda env: (ORDER.index(env) if env in ORDER else len(ORDER), env))


def render(records: list[dict[str, Any]]) -> str:
    """The results page body: an overview, then one section per environment and record."""
    lines = ["## Overview", "",
             "| env | method | budget | seeds | final return | final success | "
             "final success ≥ 0.9 | date | commit |",
             "|---|---|---|---:|---:|---:|---:|---|---|"]
    envs = _envs(records)
    for env in envs:
        for record in (r for r in records if r["env"] == env):
            runs = record["runs"]
            success = [run["final_success"] for run in runs]
            solved = (f"{sum(s >= 0.9 for s in success if s is not None)} of {len(runs)}"
                      if any(s is not None for s in success) else "—")
            lines.append(
                f"| {env} | {record['method']} | {_budget(record)} | {len(runs)} | "
                f"{_mean_std([run['final_return'] for run in runs], DIGITS.get(env, 3))} | "
                f"{_mean_std(success, 3)} | {solved} | {record['date']} | "
                f"`{record['commit'] or '—'}` |")
    for env in envs:
        lines += ["", f"## {env}"]
        for record in (r for r in records if r["env"] == env):
            lines += _section(record, DIGITS.get(env, 3))
    return "\n".join(lines) + "\n"


def _section(record: dict[str, Any], digits: int) -> list[str]:
    title = record.get("title") or f"{record['method']}, {_budget(record)}"
    source = (f"transcribed {record['transcribed']}" if record.get("transcribed")
              else "written by the command")
    wall = record["wall_seconds"]
    lines = ["", f"### {title}", "",
             f"{record['method']} on {record['env']}, {_budget(record)}, seeds "
             f"{', '.join(map(str, record['seeds']))}; recorded {record['date']} at commit "
             f"`{record['commit'] or 'unknown'}` ({source})"
             + (f"; {wall / 60:.1f} min for the whole command." if wall is not None else "."),
             "", "```bash", record["command"], "```", "",
             "| seed | best return | success (best) | final return | final success | "
             "wall (min) |", "|---:|---:|---:|---:|---:|---:|"]
    runs = record["runs"]
    for run in runs:
        minutes = None if run["wall_seconds"] is None else run["wall_seconds"] / 60
        lines.append(f"| {run['seed']} | {_cell(run['best_return'], digits)} | "
                     f"{_cell(run['best_success'], 2)} | {_cell(run['final_return'], digits)} | "
                     f"{_cell(run['final_success'], 3)} | {_cell(minutes, 1)} |")
    if len(runs) > 1:
        cells = [_mean_std([run[key] for run in runs], d) for key, d in (
            ("best_return", digits), ("best_success", 2), ("final_return", digits),
            ("final_success", 3))]
        lines.append(f"| mean ± std | {' | '.join(cells)} | |")
    if record.get("notes"):
        lines += ["", record["notes"]]
    return lines


def render_candidates(records: list[dict[str, Any]]) -> str:
    """The table of the candidate records (those with :data:`CANDIDATE_KEYS`), in their order:
    the change, why it might help, and the final success of each seed any of them ran."""
    candidates = [record for record in records if "change" in record]
    if not candidates:
        raise ValueError("no record names a change: candidates need 'change' and 'hypothesis'.")
    seeds = sorted({run["seed"] for record in candidates for run in record["runs"]})
    lines = [f"| change | why it might help | {' | '.join(map(str, seeds))} |",
             f"|---|---|{'---:|' * len(seeds)}"]
    for record in candidates:
        final = {run["seed"]: run["final_success"] for run in record["runs"]}
        cells = " | ".join(_cell(final.get(seed), 3) for seed in seeds)
        lines.append(f"| {record['change']} | {record['hypothesis']} | {cells} |")
    return "\n".join(lines) + "\n"


def _mean(values: list[float | None]) -> float | None:
    known = [v for v in values if v is not None]
    return sum(known) / len(known) if known else None


def _ratio(value: float | None, base: float | None) -> str:
    return "—" if value is None or not base else f"{value / base:.2f}"


def _race_means(record: dict[str, Any]) -> tuple[float | None, ...]:
    """The figures a race's ratios are taken of: final success, final return, wall time."""
    return (_mean([run["final_success"] for run in record["runs"]]),
            _mean([run["final_return"] for run in record["runs"]]),
            record["race"]["wall_per_10k_s"])


def render_race(records: list[dict[str, Any]], figure: Any = None) -> str:
    """The race page body: per environment, one table of every raced method at its latest race
    (earlier races of a method stay on the results page), each figure's ratio to the reference
    that the environment's latest race names.

    :param figure: ``figure(env)``, the path of the environment's learning-curve figure
        relative to the page, or ``None`` where there is none.
    """
    lines: list[str] = []
    raced = [r for r in records if "race" in r]
    for env in _envs(raced):
        # The last record of a method is its latest race (records are appended).
        rows = list({r["method"]: r for r in raced if r["env"] == env}.values())
        latest = max(rows, key=lambda r: r["date"])["race"]["reference"]
        base = next((r for r in rows if r["method"] == latest), None)

        reference = _race_means(base) if base else (None, None, None)
        lines += ["", f"## {env}", "",
                  f"| method | budget | seeds | final success | final return | runs at ≥ 90 % | "
                  f"first ≥ 90 % (mean steps, wall) | wall per 10,000 steps | ratio to "
                  f"{latest} (success / return / wall) | date | commit |",
                  "|---|---|---|---:|---:|---:|---|---:|---|---|---|"]
        for record in rows:
            race, values = record["race"], _race_means(record)
            seeds = record["seeds"]
            span = (f"{seeds[0]}–{seeds[-1]}" if seeds == list(range(seeds[0], seeds[-1] + 1))
                    and len(seeds) > 1 else ", ".join(map(str, seeds)))
            steps, wall = race["first_solved_steps"], race["first_solved_wall_s"]
            first = "—" if steps is None else f"{steps:,.0f}, {_cell(wall, 0)} s"
            ratios = " / ".join(_ratio(v, b) for v, b in zip(values, reference, strict=True))
            lines.append(
                f"| {record['method']} | {_budget(record)} | {span} | {_cell(values[0], 3)} | "
                f"{_cell(values[1], DIGITS.get(env, 3))} | {race['solved_runs']} of "
                f"{len(record['runs'])} | {first} | {_cell(values[2], 0)} s | {ratios} | "
                f"{record['date']} | `{record['commit'] or '—'}` |")
        commands = list(dict.fromkeys(r["command"] for r in rows))
        lines += ["", "Regenerated by:", "", "```bash", *commands, "```"]
        path = figure(env) if figure is not None else None
        if path is not None:
            lines += ["", f"![{env}: mean evaluation return over the seeds, ± one standard "
                          f"deviation]({path})"]
    return "\n".join(lines).lstrip("\n") + "\n"
