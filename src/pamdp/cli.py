"""The ``pamdp`` command: ``pamdp train``, ``pamdp report``, ``pamdp enjoy`` and ``pamdp tune``."""

from __future__ import annotations

import sys
from collections.abc import Sequence

USAGE = """\
usage: pamdp [--help] [--version] COMMAND [ARGS...]

Solve parameterised-action MDPs with two Stable-Baselines3 agents.

commands:
  train    train one run, or a sweep with -m (a Hydra app: `pamdp train --help`)
  report   tables and figures from sweep directories (`pamdp report --help`)
  enjoy    watch or record a trained run (`pamdp enjoy --help`)
  tune     tune a pair's hyperparameters with Optuna (`pamdp tune --help`)

examples:
  pamdp train                                   # hybrid DQN-SAC on Platform, tuned preset
  pamdp train env=goal discrete=dqn continuous=sac seed=1
  pamdp train -m discrete=dqn,ppo continuous=sac,td3 seed='range(5)'
  pamdp report multirun/default
  pamdp enjoy runs/default/Platform-v0/hybrid-dqn-sac/seed0 --record platform.gif
  pamdp tune --env Platform-v0 --pair ppo-sac --total-timesteps 100000 --n-trials 50 --n-jobs 2
"""


def _train(argv: list[str]) -> int:
    from pamdp.experiments import train

    return train.main(argv)


def _report(argv: list[str]) -> int:
    from pamdp.experiments import report

    return report.main(argv)


def _enjoy(argv: list[str]) -> int:
    from pamdp.experiments import enjoy

    return enjoy.main(argv)


def _tune(argv: list[str]) -> int:
    from pamdp.experiments import tune

    return tune.main(argv)


COMMANDS = {"train": _train, "report": _report, "enjoy": _enjoy, "tune": _tune}


def main(argv: Sequence[str] | None = None) -> int:
    """Dispatch ``pamdp COMMAND ARGS...``; the command's arguments go to it unchanged.

    :return: the process exit status.
    """
    args = list(sys.argv[1:] if argv is None else argv)
    if not args or args[0] in ("-h", "--help"):
        print(USAGE, end="")
        return 0 if args else 2
    if args[0] == "--version":
        from pamdp import __version__

        print(f"pamdp {__version__}")
        return 0
    command = COMMANDS.get(args[0])
    if command is None:
        print(USAGE, end="", file=sys.stderr)
        print(
            f"pamdp: error: unknown command {args[0]!r} (choose from train, report, enjoy, tune)",
            file=sys.stderr,
        )
        return 2
    return command(args[1:])


if __name__ == "__main__":
    sys.exit(main())
