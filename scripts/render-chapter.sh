#!/usr/bin/env bash
# The main job: set up if needed, then render chapter 4's final scene
# (the book's online text, recursion depth 3) and print where it went.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
bash "$root/scripts/setup.sh" render  # only what rendering needs
mkdir -p "$root/out"
exec "$root/.venv/bin/cgfs" render "$root/chapters/04-shadows-and-reflections/scenes/book-online.toml" \
    -o "$root/out/chapter4.png" "$@"
