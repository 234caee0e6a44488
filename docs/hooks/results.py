"""MkDocs hook: the Results and Race pages, rendered from the records in ``docs/results/*.json``,
and each line ``<!-- candidates: FILE.json -->`` of a page replaced by the table of the candidate
records of ``docs/results/FILE.json``.

The record format and the rendering are ``benchmarks/records.py``; a malformed record fails the
build with its file and key named.
"""

from __future__ import annotations

import re
import sys
from pathlib import Path

from mkdocs.structure.files import File, Files

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "benchmarks"))

from records import load_records, render, render_candidates, render_race  # noqa: E402

#: The marker, on a line of its own (so that prose may quote it), of a results file's candidates.
CANDIDATES = re.compile(r"^<!-- candidates: ([\w.-]+\.json) -->$", re.MULTILINE)

HEADER = """# Results

Generated at build time from the records in `docs/results/*.json` (format:
`benchmarks/records.py`); nothing on this page is written by hand. Every number was measured on
this project's 2-core CPU machine with one torch thread per run. "Best" is the best periodic
evaluation (the paper's metric) and its success rate, "final" the greedy policy after training
(where a record's notes say so, the last periodic evaluation). Success is Platform's reaching
the right edge and Goal's P(goal); "—" is not measured. Every run is listed, including the ones
that fell short. Records marked *transcribed* were copied from the tables of the README before
the docs site, each with the command that produced it; earlier runs, and the measurements that
are not per-seed records (tuning studies, speed, the coordination bandit), are in
[History](history.md), [Tuning](tuning.md) and [Environments](environments.md).

To add a record, run a benchmark with `--json`:

```bash
python benchmarks/learning.py --env Platform-v0 --pair ppo-sac --seeds 5 --json docs/results/X.json
python benchmarks/baselines.py --algos mpdqn --envs Goal-v0 --seeds 3 --json docs/results/X.json
```

"""


RACE_HEADER = """# The race

Generated at build time from the records of `benchmarks/race.py` in `docs/results/*.json`;
nothing on this page is written by hand. Every method trains through `pamdp train` on the same
seeds, the runs interleaved on the 2 cores so that every method meets the same load
([how](experiments.md#racing-methods-side-by-side)). Final is the last periodic evaluation
(100 episodes); "runs at ≥ 90 %" counts the runs with an evaluation at ≥ 90 % success, and the
next column is the mean over those runs of the first such evaluation. Ratios are to the
reference that the domain's latest race names, pamdp's default pair for the domain; below 1.00
on success or return, and above 1.00 on wall time, the method does worse than the pair. Each
method appears at its latest race on a domain; its earlier races, and every seed of every
run, are on the [Results](results.md) page.
"""


def race_figure(env: str) -> str | None:
    """The race's learning curves for ``env``, written by ``race.py --figures docs/assets``."""
    name = f"race_{env}.png"
    return f"assets/{name}" if (ROOT / "docs" / "assets" / name).exists() else None


def on_files(files: Files, config) -> Files:
    records = []
    for path in sorted((ROOT / "docs" / "results").glob("*.json")):
        records += load_records(path)
    files.append(File.generated(config, "results.md", content=HEADER + render(records)))
    files.append(File.generated(config, "race.md",
                                content=RACE_HEADER + render_race(records, race_figure)))
    return files


def on_page_markdown(markdown: str, page, config, files) -> str:
    def table(match: re.Match) -> str:
        path = ROOT / "docs" / "results" / match.group(1)
        if not path.exists():
            raise ValueError(f"{page.file.src_path}: {match.group(0)} names no results file.")
        return render_candidates(load_records(path))

    return CANDIDATES.sub(table, markdown)
