#!/usr/bin/env bash
# Set up if needed, lint, then run the whole test suite. Extra arguments go to pytest,
# e.g. `bash scripts/test.sh -m "not mitsuba"` for the core tests alone.
#
# The tests run on CGFS_TEST_WORKERS pytest-xdist workers (default 3: most of the suite's
# time is spent waiting on child processes, so one more worker than this machine's two cores
# keeps both busy); `-n 0` runs them in this process. The 15 slowest are listed at the end.
#
# `--quick` (first argument) is the inner loop: no Mitsuba and none of the tests marked slow
# (sandboxed batches and whole-chapter checks, stock autograder images, kernel builds, notebooks;
# tests/conftest.py). CI runs the whole suite.
set -euo pipefail
quick=()
if [ "${1:-}" = "--quick" ]; then
    shift
    quick=(-m "not mitsuba and not slow")
fi
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
bash "$root/scripts/setup.sh"
cd "$root"
.venv/bin/ruff check .
# The checkout's bytecode, compiled once: the suite starts hundreds of Python processes, and where
# PYTHONDONTWRITEBYTECODE is set none of them would keep what it compiled for the next.
.venv/bin/python -m compileall -q -j 0 cgfs chapters reference tests >/dev/null
exec .venv/bin/python -m pytest -n "${CGFS_TEST_WORKERS:-3}" --dist loadgroup --durations=15 "${quick[@]}" "$@"
