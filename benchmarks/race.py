"""Race methods side by side: every method on every domain, the runs interleaved on the cores.

Each run is one ``pamdp train`` (so it writes the usual run directory and resumes like a sweep:
run the same command again and finished runs are skipped, interrupted ones continue). The runs
are queued seed by seed, domain by domain, method by method, so that at any moment the cores run
different methods and every method meets the same machine load. At the end the script prints,
per domain and method: the final success rate (P(goal) on Goal) and return, the steps and the
wall time to the first evaluation with at least 90 % success, the wall time per 10,000 PAMDP
steps, and each figure's ratio to the first method (pamdp's pair). It writes a JSON file (from
which the docs' results page is generated) and one learning-curve figure per domain.

A method is ``hybrid`` (the domain's default pair), ``hybrid-<discrete>-<continuous>`` or the
name of a baseline (``mpdqn``, ``hppo``, ``hsac``, ...).

Run::

    python benchmarks/race.py --envs Platform-v0 Goal-v0 Moving-v0 Sliding-v0 \\
        --methods hybrid hppo hsac mpdqn --seeds 5 --first-seed 100
"""

from __future__ import annotations

import argparse
import concurrent.futures
import datetime
import json
import math
import subprocess
import sys
import threading
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import yaml

ROOT = Path(__file__).resolve().parents[1]
ENV_GROUPS = ROOT / "src" / "pamdp" / "experiments" / "conf" / "env"
#: Success at or above this rate counts as solved (the "first ≥ 90 %" column).
SOLVED = 0.9


@dataclass(frozen=True)
class Run:
    env: str
    method: str
    seed: int

    @property
    def key(self) -> str:
        return f"{self.env}/{self.method}/seed{self.seed}"


def queue(envs: list[str], methods: list[str], seeds: range) -> list[Run]:
    """The runs in the order they start: seed by seed, domain by domain, method by method, so
    that runs side by side on the cores are of different methods."""
    return [Run(env, method, seed) for seed in seeds for env in envs for method in methods]


def env_group(env_id: str) -> str:
    """The ``env=`` config group whose ``id`` is ``env_id``."""
    for path in sorted(ENV_GROUPS.glob("*.yaml")):
        if yaml.safe_load(path.read_text()).get("id") == env_id:
            return path.stem
    known = [yaml.safe_load(p.read_text()).get("id") for p in sorted(ENV_GROUPS.glob("*.yaml"))]
    raise SystemExit(f"race.py: no env config group has id {env_id!r}; known: {known}")


def method_overrides(method: str) -> list[str]:
    """``pamdp train`` overrides that select ``method``."""
    if method == "hybrid":
        return ["algo=hybrid"]
    if method.startswith("hybrid-"):
        parts = method.split("-")
        if len(parts) != 3:
            raise SystemExit(f"race.py: a pair is hybrid-<discrete>-<continuous>, got {method!r}")
        return ["algo=hybrid", f"discrete={parts[1]}", f"continuous={parts[2]}"]
    return [f"algo={method}"]


class RaceClock:
    """The race's wall time over every invocation on one ``--out`` folder, kept in
    ``OUT/race-wall.json`` and brought up to date after every run. A race run in several goes,
    or stopped and run again, reports the time it took in all; a re-run that only skips
    finished runs adds its seconds, not the race's hours again."""

    def __init__(self, path: Path) -> None:
        self.path = path
        self.seconds = 0.0
        if path.exists():
            try:
                self.seconds = float(json.loads(path.read_text())["seconds"])
            except (ValueError, KeyError, TypeError) as error:
                raise SystemExit(f"race.py: {path} is not a race's wall time ({error}); "
                                 "delete it to count from zero") from None
        self._last = time.perf_counter()
        self._lock = threading.Lock()

    def tick(self) -> float:
        """Add the time since the last tick; the race's wall time so far, in seconds."""
        with self._lock:
            now = time.perf_counter()
            self.seconds += now - self._last
            self._last = now
            self.path.parent.mkdir(parents=True, exist_ok=True)
            self.path.write_text(json.dumps({"seconds": self.seconds}) + "\n")
            return self.seconds


class RaceLock:
    """One race at a time on an ``--out`` folder: ``OUT/race.lock`` names the holder.

    Two races on one folder would launch the same runs twice and overwrite each other's wall
    time. A lock whose process has died (on this machine) is taken over; one held by a live
    process, or from another machine, is refused with its holder named.
    """

    def __init__(self, path: Path) -> None:
        self.path = path

    def __enter__(self) -> RaceLock:
        from pamdp.experiments.processes import process_alive, this_machine, worker_identity

        self.path.parent.mkdir(parents=True, exist_ok=True)
        holder = {**worker_identity(), "command": sys.argv}
        for _ in range(2):
            try:
                with self.path.open("x", encoding="utf-8") as out:
                    json.dump(holder, out)
                return self
            except FileExistsError:
                try:
                    held = json.loads(self.path.read_text())
                    stale = held["machine"] == this_machine() and not process_alive(held)
                except (OSError, ValueError, KeyError, TypeError):
                    stale = False  # unreadable: let a person decide
                if not stale:
                    raise SystemExit(
                        f"race.py: another race holds {self.path} ({self.path.read_text()}); "
                        "wait for it, or delete the file if that process is gone") from None
                self.path.unlink(missing_ok=True)
        raise SystemExit(f"race.py: could not take {self.path}")

    def __exit__(self, *exc: object) -> None:
        self.path.unlink(missing_ok=True)


def train(run: Run, args: argparse.Namespace) -> dict[str, Any]:
    """One ``pamdp train`` in a fresh process; its outcome read back from the run directory."""
    run_dir = args.out / run.key
    log = args.out / "logs" / f"{run.key.replace('/', '_')}.log"
    log.parent.mkdir(parents=True, exist_ok=True)
    command = [
        sys.executable, "-m", "pamdp.cli", "train",
        f"env={env_group(run.env)}", *method_overrides(run.method), f"seed={run.seed}",
        f"eval_freq={args.eval_freq}", f"n_eval_episodes={args.eval_episodes}",
        f"hydra.run.dir={run_dir}", *args.overrides,
    ]
    if args.total_timesteps is not None:
        command.append(f"total_timesteps={args.total_timesteps}")
    start = time.perf_counter()
    with log.open("a", encoding="utf-8") as out:
        code = subprocess.run(command, stdout=out, stderr=subprocess.STDOUT, cwd=ROOT).returncode
    print(f"{run.key}: exit {code} after {time.perf_counter() - start:.0f}s (log: {log})",
          flush=True)
    return outcome(run, run_dir, code)


def outcome(run: Run, run_dir: Path, code: int) -> dict[str, Any]:
    """What the race reports of one run: its summary and evaluation curve."""
    from pamdp.evaluation import read_eval_csv

    record: dict[str, Any] = {"env": run.env, "method": run.method, "seed": run.seed,
                              "exit_code": code, "run_dir": str(run_dir)}
    summary_path, eval_path = run_dir / "summary.json", run_dir / "eval.csv"
    if not summary_path.exists() or not eval_path.exists():
        return {**record, "status": "missing"}
    summary = json.loads(summary_path.read_text())
    rows = read_eval_csv(eval_path)
    solved = next((r for r in rows if r.get("success_rate", math.nan) >= SOLVED), None)
    steps = summary.get("total_timesteps") or 0
    wall = summary.get("wall_time_s") or math.nan
    return {
        **record,
        "status": summary.get("status"),
        "label": summary.get("algo") if summary.get("discrete") is None
        else f"hybrid-{summary['discrete']}-{summary['continuous']}",
        "steps": steps,
        "wall_time_s": wall,
        "wall_per_10k_s": wall / steps * 10_000 if steps else math.nan,
        "final_return": summary.get("final_mean_return"),
        "final_success": summary.get("final_success_rate"),
        "best_return": summary.get("best_mean_return"),
        "best_success": summary.get("best_success_rate"),
        "first_solved_steps": None if solved is None else int(solved["timesteps"]),
        "first_solved_wall_s": None if solved is None else solved.get("wall_time_s"),
        "curve": [[r["timesteps"], r["mean_return"], r.get("success_rate", math.nan)]
                  for r in rows],
    }


def _mean(values: list[Any]) -> float:
    known = [float(v) for v in values if isinstance(v, int | float) and math.isfinite(v)]
    return float(np.mean(known)) if known else math.nan


def aggregate(records: list[dict[str, Any]], methods: list[str]) -> list[dict[str, Any]]:
    """Per domain and method: means over seeds and the ratios to the first method."""
    rows = []
    for env in dict.fromkeys(r["env"] for r in records):
        reference = None
        for method in methods:
            runs = [r for r in records if r["env"] == env and r["method"] == method
                    and r.get("status") == "finished"]
            solved = [r for r in runs if r["first_solved_steps"] is not None]
            row = {
                "env": env, "method": method, "label": runs[0]["label"] if runs else method,
                "seeds": len(runs),
                "final_success": _mean([r["final_success"] for r in runs]),
                "final_return": _mean([r["final_return"] for r in runs]),
                "solved_runs": len(solved),
                "first_solved_steps": _mean([r["first_solved_steps"] for r in solved]),
                "first_solved_wall_s": _mean([r["first_solved_wall_s"] for r in solved]),
                "wall_per_10k_s": _mean([r["wall_per_10k_s"] for r in runs]),
            }
            reference = reference or row
            for key in ("final_success", "final_return", "wall_per_10k_s"):
                base = reference[key]
                row[f"{key}_ratio"] = row[key] / base if base and math.isfinite(base) else math.nan
            rows.append(row)
    return rows


def _cell(value: Any, spec: str = ".3f") -> str:
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return "—"
    return format(value, spec)


def table(rows: list[dict[str, Any]]) -> str:
    lines = [
        "| env | method | seeds | final success | final return | solved (≥ 90 %) | "
        "first ≥ 90 % at (steps, wall) | wall per 10k steps | ratio to the first method "
        "(success / return / wall) |",
        "|---|---|---:|---:|---:|---:|---|---:|---|",
    ]
    for r in rows:
        first = (f"{_cell(r['first_solved_steps'], ',.0f')}, "
                 f"{_cell(r['first_solved_wall_s'], '.0f')} s")
        ratios = " / ".join(_cell(r[f"{k}_ratio"], ".2f")
                            for k in ("final_success", "final_return", "wall_per_10k_s"))
        lines.append(
            f"| {r['env']} | {r['label']} | {r['seeds']} | {_cell(r['final_success'])} | "
            f"{_cell(r['final_return'])} | {r['solved_runs']} of {r['seeds']} | {first} | "
            f"{_cell(r['wall_per_10k_s'], '.0f')} s | {ratios} |"
        )
    return "\n".join(lines)


def plot(records: list[dict[str, Any]], methods: list[str], out: Path) -> list[Path]:
    """One figure per domain: each method's mean evaluation return (± std over seeds)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    figures = []
    out.mkdir(parents=True, exist_ok=True)
    for env in dict.fromkeys(r["env"] for r in records):
        fig, ax = plt.subplots(figsize=(6, 4))
        for method in methods:
            runs = [r for r in records
                    if r["env"] == env and r["method"] == method and r.get("curve")]
            if not runs:
                continue
            curves = [r["curve"] for r in runs]
            steps = np.array([t for t, _, _ in curves[0]])
            n = min(len(c) for c in curves)
            returns = np.array([[v for _, v, _ in c[:n]] for c in curves])
            mean, std = returns.mean(axis=0), returns.std(axis=0)
            ax.plot(steps[:n], mean, label=runs[0].get("label") or method)
            ax.fill_between(steps[:n], mean - std, mean + std, alpha=0.2)
        ax.set(title=env, xlabel="PAMDP steps", ylabel="evaluation return")
        ax.legend()
        path = out / f"race_{env}.png"
        fig.tight_layout()
        fig.savefig(path, dpi=100)
        plt.close(fig)
        figures.append(path)
    return figures


def results_records(records: list[dict[str, Any]], rows: list[dict[str, Any]], command: str,
                    wall_seconds: float) -> list[dict[str, Any]]:
    """The race as results records (``benchmarks/records.py``), one per domain and method, for
    the docs' Results and Race pages; the race's own figures go into each record's ``race``
    (and, in words, its notes)."""
    sys.path.insert(0, str(Path(__file__).resolve().parent))
    from records import make_record

    made = []
    for row in rows:
        runs = [r for r in records if r["env"] == row["env"] and r["method"] == row["method"]
                and r.get("status") == "finished"]
        if not runs:
            continue
        budget = max(r["steps"] for r in runs)
        per_seed = [{"seed": r["seed"], "best_return": r["best_return"],
                     "best_success": r["best_success"], "final_return": r["final_return"],
                     "final_success": r["final_success"], "wall_seconds": r["wall_time_s"]}
                    for r in runs]
        reference = rows[[x["env"] for x in rows].index(row["env"])]["label"]
        notes = (
            f"Race (benchmarks/race.py), final = the last periodic evaluation. Solved (≥ 90 % "
            f"success) in {row['solved_runs']} of {row['seeds']} runs, first at "
            f"{_cell(row['first_solved_steps'], ',.0f')} steps and "
            f"{_cell(row['first_solved_wall_s'], '.0f')} s on average; "
            f"{_cell(row['wall_per_10k_s'], '.0f')} s per 10,000 steps. Ratio to {reference}: "
            f"final success {_cell(row['final_success_ratio'], '.2f')}, final return "
            f"{_cell(row['final_return_ratio'], '.2f')}, wall time "
            f"{_cell(row['wall_per_10k_s_ratio'], '.2f')}."
        )
        race = {"reference": reference, "solved_runs": row["solved_runs"],
                **{key: row[key] for key in ("first_solved_steps", "first_solved_wall_s",
                                             "wall_per_10k_s")}}
        made.append(make_record(row["label"], row["env"], {"steps": int(budget)}, per_seed,
                                command, wall_seconds, title=f"Race: {row['label']} on "
                                f"{row['env']}", notes=notes, race=_plain(race)))
    return made


def _plain(value: Any) -> Any:
    """``value`` as strict JSON: NaN (an unknown figure) becomes ``null``."""
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, dict):
        return {k: _plain(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_plain(v) for v in value]
    return value


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--envs", nargs="+", default=["Platform-v0"])
    parser.add_argument("--methods", nargs="+", default=["hybrid", "mpdqn"],
                        help="the first is the reference of the ratios (pamdp's pair)")
    parser.add_argument("--seeds", type=int, default=5)
    parser.add_argument("--first-seed", type=int, default=100,
                        help="report on seeds that no choice used (default 100, ...)")
    parser.add_argument("--total-timesteps", "--steps", dest="total_timesteps", type=int,
                        default=None,
                        help="PAMDP steps per run (default: each method's own budget)")
    parser.add_argument("--eval-freq", type=int, default=10_000)
    parser.add_argument("--n-eval-episodes", "--eval-episodes", dest="eval_episodes", type=int,
                        default=100)
    parser.add_argument("--jobs", type=int, default=2, help="runs at a time (one per core)")
    parser.add_argument("--out", type=Path, default=ROOT / "multirun" / "race")
    parser.add_argument("--json", type=Path, default=None,
                        help="where to write the race's detail (default: OUT/race.json)")
    parser.add_argument("--figures", type=Path, default=None, metavar="DIR",
                        help="where to write race_<env>.png (default: OUT; the docs' race "
                             "page shows docs/assets/race_<env>.png)")
    parser.add_argument("--records", type=Path, default=None, metavar="PATH",
                        help="also write results records (benchmarks/records.py) for the docs' "
                             "results page, e.g. docs/results/race.json")
    parser.add_argument("overrides", nargs="*",
                        help="more pamdp train overrides for every run, after --")
    args = parser.parse_args(argv)
    args.out = args.out.resolve()
    runs = queue(args.envs, args.methods, range(args.first_seed, args.first_seed + args.seeds))
    for env in args.envs:
        env_group(env)  # refuse an unknown domain before anything runs
    with RaceLock(args.out / "race.lock"):
        race(args, runs, argv)


def race(args: argparse.Namespace, runs: list[Run], argv: list[str] | None) -> None:
    """Run the queue (two runs at a time by default), then print and write the results."""
    start, clock = time.perf_counter(), RaceClock(args.out / "race-wall.json")

    def train_and_tick(run: Run) -> dict[str, Any]:
        record = train(run, args)
        clock.tick()
        return record

    with concurrent.futures.ThreadPoolExecutor(args.jobs) as pool:
        records = list(pool.map(train_and_tick, runs))
    rows = aggregate(records, args.methods)
    wall = clock.tick()
    print(f"\nRace: {len(runs)} runs, {args.jobs} at a time, "
          f"{(time.perf_counter() - start) / 60:.1f} min ({wall / 60:.1f} min over every "
          f"invocation on {args.out})\n")
    print(table(rows))
    figures = plot(records, args.methods, args.figures or args.out)
    path = args.json or args.out / "race.json"
    path.parent.mkdir(parents=True, exist_ok=True)
    commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True,
                            text=True, cwd=ROOT).stdout.strip() or None
    command = "python benchmarks/race.py " + " ".join(sys.argv[1:] if argv is None else argv)
    path.write_text(json.dumps(_plain({
        "kind": "race",
        "command": command,
        "date": datetime.date.today().isoformat(),
        "commit": commit,
        "summary": rows,
        "runs": records,
    }), indent=1, allow_nan=False) + "\n")
    print(f"\nwrote {path} and {', '.join(str(f) for f in figures)}")
    if args.records is not None:
        from records import write_records

        write_records(args.records, _plain(results_records(records, rows, command, wall)))
        print(f"wrote {args.records}")
    failed = [r for r in records if r.get("status") != "finished"]
    if failed:
        print(f"{len(failed)} run(s) did not finish: "
              + ", ".join(f"{r['env']}/{r['method']}/seed{r['seed']}" for r in failed))
        raise SystemExit(1)


if __name__ == "__main__":
    main()
