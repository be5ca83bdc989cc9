#!/usr/bin/env bash
# Lint the repository with ruff (the pinned rule set in ruff.toml; line length 100).
# Usage: scripts/lint.sh [ruff check options, e.g. a path]. Exit code: ruff's (0 = clean).
set -euo pipefail
cd "$(dirname "$0")/.."
RUFF="${RUFF:-ruff}"
if ! command -v "$RUFF" >/dev/null 2>&1 && [ -x .venv/bin/ruff ]; then
    RUFF=.venv/bin/ruff
fi
exec "$RUFF" check --config ruff.toml "${@:-.}"
