#!/usr/bin/env bash
# Set up if needed, lint, then run the whole test suite. Extra arguments go to pytest,
# e.g. `bash scripts/test.sh -m "not mitsuba"` for the core tests alone.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
bash "$root/scripts/setup.sh"
cd "$root"
.venv/bin/ruff check .
exec .venv/bin/python -m pytest "$@"
