"""MkDocs hook: the results page, rendered from the records in ``docs/results/*.json``.

The record format and the rendering are ``benchmarks/records.py``; a malformed record fails the
build with its file and key named.
"""

from __future__ import annotations

import sys
from pathlib import Path

from mkdocs.structure.files import File, Files

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "benchmarks"))

from records import load_records, render  # noqa: E402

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


def on_files(files: Files, config) -> Files:
    records = []
    for path in sorted((ROOT / "docs" / "results").glob("*.json")):
        records += load_records(path)
    files.append(File.generated(config, "results.md", content=HEADER + render(records)))
    return files
