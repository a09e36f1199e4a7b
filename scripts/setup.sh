#!/usr/bin/env bash
# Set up cgfs on a fresh machine: a virtual environment in .venv with the
# package (editable). `setup.sh` (or `setup.sh all`) adds the test tools, the
# Mitsuba cross-check and a libLLVM that Mitsuba's LLVM variants can use;
# `setup.sh render` installs only what rendering, the exercises and grading
# need. Safe to run again: it only does what is missing.
set -euo pipefail
mode="${1:-all}"
case "$mode" in
    render) extras="" ;;
    all) extras="[test,reference]" ;;
    *) echo "setup: unknown mode '$mode' (render or all)" >&2; exit 2 ;;
esac

root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"
say() { echo "setup: $*" >&2; }

# ---- Python ----
python="${PYTHON:-python3}"
if ! "$python" -c 'import sys; sys.exit(sys.version_info < (3, 11))' 2>/dev/null; then
    say "cgfs needs Python >= 3.11; '$python' is $("$python" --version 2>&1 || echo missing)"
    exit 1
fi

# ---- Virtual environment and the package ----
if [ ! -x .venv/bin/python ]; then
    say "creating .venv"
    "$python" -m venv .venv
fi
stamp=.venv/.cgfs-installed
hash="$(sha256sum pyproject.toml | cut -d' ' -f1)"
have="$(cat "$stamp" 2>/dev/null || true)"
# what is installed: "HASH all" serves both modes, "HASH render" the render mode only
if [ "$have" != "$hash $mode" ] && [ "$have" != "$hash all" ]; then
    say "installing cgfs and its dependencies into .venv ($mode)"
    log=.venv/install.log
    if ! .venv/bin/python -m pip install --disable-pip-version-check -q -e ".$extras" >"$log" 2>&1; then
        cat "$log" >&2
        say "installing failed; the log above is also in $log"
        exit 1
    fi
    echo "$hash $mode" > "$stamp"
fi
[ "$mode" = render ] && exit 0  # the rest is the tests' and the Mitsuba cross-check's

# ---- Chromium for the tests of the pages in a real browser ----
# Playwright drives Debian's chromium (its own browser download does not work everywhere); the browser
# tests skip, saying why, where there is none.
if ! command -v chromium >/dev/null; then
    if [ "$(id -u)" = 0 ] && command -v apt-get >/dev/null; then
        say "installing chromium for the browser tests"
        if ! { DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium >/dev/null 2>&1 \
               || { apt-get update -qq >/dev/null 2>&1 \
                    && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium >/dev/null 2>&1; }; }; then
            say "could not install chromium; the browser tests will be skipped"
        fi
    else
        say "no chromium found (install Debian's chromium package); the browser tests will be skipped"
    fi
fi

# ---- libLLVM for Mitsuba's LLVM variants ----
# Dr.Jit's LLVM backend needs libLLVM >= 16; Debian bookworm's default 15
# aborts the process. Mitsuba falls back to scalar_rgb without it (slower).
have_llvm() {
    local f
    for f in /usr/lib/*/libLLVM*.so* /usr/lib/libLLVM*.so* /usr/lib64/libLLVM*.so*; do
        [[ "$f" =~ libLLVM(-|\.so\.)(1[6-9]|[2-9][0-9]) ]] && return 0
    done
    return 1
}
if ! have_llvm; then
    if [ "$(id -u)" = 0 ] && command -v apt-get >/dev/null; then
        say "installing libllvm19 for Mitsuba's LLVM backend"
        if ! { apt-get install -y -qq libllvm19 >/dev/null 2>&1 \
               || { apt-get update -qq >/dev/null 2>&1 && apt-get install -y -qq libllvm19 >/dev/null 2>&1; }; }; then
            say "could not install libllvm19; the Mitsuba cross-check will use scalar_rgb"
        fi
    else
        say "no libLLVM >= 16 found (install libllvm19 or set DRJIT_LIBLLVM_PATH); the Mitsuba cross-check will use scalar_rgb"
    fi
fi
