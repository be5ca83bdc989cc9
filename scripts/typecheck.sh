#!/usr/bin/env bash
# Type-check the typed layers of act_interface with mypy (the settings and the packages it
# checks are in mypy.ini; issue 25: robot, kinematics, motion, core).  Run by make test and
# make test-unit next to scripts/lint.sh, and by the pre-commit hook.
# Usage: scripts/typecheck.sh [mypy options]. Exit code: mypy's (0 = no error).
set -euo pipefail
cd "$(dirname "$0")/.."
MYPY="${MYPY:-mypy}"
if ! command -v "$MYPY" >/dev/null 2>&1 && [ -x .venv/bin/mypy ]; then
    MYPY=.venv/bin/mypy
fi
exec "$MYPY" --config-file mypy.ini "$@"
