#!/usr/bin/env bash
# One entry point for the README's two commands.
#   bash scripts/dev.sh main [hydra overrides...]   set up, then train a hybrid pair on Platform
#   bash scripts/dev.sh test [pytest args...]       set up, lint, build the docs, run the tests
#   bash scripts/dev.sh test --fast [pytest args...] the same without the tests marked slow
#                                                    (training, services, subprocesses)
# Set-up is idempotent: the virtual environment in .venv is reused, and pip runs again only
# when pyproject.toml changed since the last successful install.
set -euo pipefail
cd "$(dirname "$0")/.."

PYTHON="${PYTHON:-python3.11}"
command -v "$PYTHON" >/dev/null 2>&1 || PYTHON=python3
VENV=.venv
STAMP="$VENV/.pamdp-installed"

setup() {
    if [ ! -x "$VENV/bin/python" ]; then
        "$PYTHON" -m venv "$VENV"
    fi
    local want
    want="$(sha256sum pyproject.toml | cut -d' ' -f1)"
    if [ ! -f "$STAMP" ] || [ "$(cat "$STAMP")" != "$want" ]; then
        "$VENV/bin/python" -m pip install --quiet --upgrade pip
        # The CPU build of torch first: otherwise pip resolves a multi-GB CUDA build.
        "$VENV/bin/python" -m pip install --quiet "torch==2.13.0"
        "$VENV/bin/python" -m pip install --quiet -e ".[all,dev]"
        echo "$want" > "$STAMP"
    fi
}

cmd="${1:-main}"
shift || true
setup
case "$cmd" in
    main)
        exec "$VENV/bin/pamdp" train "$@"
        ;;
    test)
        "$VENV/bin/ruff" check src tests benchmarks docs/hooks
        # Strict: a broken link, a missing API reference or a bad results record fails.
        NO_MKDOCS_2_WARNING=1 "$VENV/bin/mkdocs" build --strict --quiet --site-dir site
        if [ "${1:-}" = "--fast" ]; then
            shift
            exec "$VENV/bin/python" -m pytest -m "not slow" "$@"
        fi
        exec "$VENV/bin/python" -m pytest "$@"
        ;;
    setup)
        ;;
    *)
        echo "usage: bash scripts/dev.sh {main|test|setup} [args...]" >&2
        exit 2
        ;;
esac
