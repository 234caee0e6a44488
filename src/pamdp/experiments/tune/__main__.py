"""``python -m pamdp.experiments.tune ...``, the same as ``pamdp tune ...``."""

import sys

from pamdp.experiments.tune.cli import main

sys.exit(main())
