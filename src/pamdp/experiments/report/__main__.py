"""``python -m pamdp.experiments.report``: the same as ``pamdp report``."""

from pamdp.experiments.report.cli import main

raise SystemExit(main())
