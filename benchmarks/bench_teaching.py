"""Time the student's commands as a student runs them: `cgfs check` on a whole chapter, `cgfs trace`.

Targets: `cgfs check` on a whole-chapter submission in at most 10 s, `cgfs trace` under 1 s,
both as whole processes on a 2-core machine. Prints best and median of a few runs.

    .venv/bin/python benchmarks/bench_teaching.py [--runs N]
"""

from __future__ import annotations

import argparse
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
RIGHT = ROOT / "tests" / "submissions" / "right_book_style.py"


def timed(args: list[str], cwd: str) -> float:
    start = time.perf_counter()
    result = subprocess.run([sys.executable, "-m", "cgfs", *args], cwd=cwd, capture_output=True, text=True)
    seconds = time.perf_counter() - start
    if result.returncode not in (0, 1):
        sys.exit(f"{' '.join(args)} failed: {result.stderr.strip()}")
    return seconds


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=3)
    runs = parser.parse_args().runs
    cases = {
        "cgfs check (whole chapter, right answer)": ["check", str(RIGHT), "--out", "img"],
        "cgfs trace (600x600 pixel, r=3)": ["trace", "official-reflections-demo", "--pixel", "300,420"],
        "cgfs trace --submission": ["trace", "official-reflections-demo", "--pixel", "300,420",
                                    "--submission", str(RIGHT)],
    }
    with tempfile.TemporaryDirectory() as cwd:
        for name, args in cases.items():
            times = [timed(args, cwd) for _ in range(runs)]
            print(f"{name:<45} best {min(times):6.2f} s   median {statistics.median(times):6.2f} s   ({runs} runs)")


if __name__ == "__main__":
    main()
