"""Time the student's commands as a student runs them: `cgfs check` on a whole chapter, `cgfs trace`.

Targets: `cgfs check` on a whole-chapter submission in at most 2 s, wrong ones included (the
checker then tries every mistake of a wrong function, every pair and every triple, and the exact
relations), `cgfs trace` under 1 s, both as whole processes on a 2-core machine. Prints best and
median of a few runs.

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
SUBMISSIONS = ROOT / "tests" / "submissions"
RIGHT = SUBMISSIONS / "chapter4" / "right_book_style.py"
#: Wrong submissions: the right answer with hand-written wrong functions put after it.
WRONG = {
    "two catalogued mistakes in trace_ray (a pair named)": ["wrong_reflects_d_swapped_mix"],
    "uncatalogued mistakes in two functions (singles, pairs, triples tried)": [
        "wrong_missing_weight",
        "wrong_reversed_l",
    ],
}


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
        "chapter 4: cgfs check (whole chapter, right answer)": ["check", str(RIGHT), "--out", "img"],
        "cgfs trace (600x600 pixel, r=3)": ["trace", "official-reflections-demo", "--pixel", "300,420"],
        "cgfs trace --submission": ["trace", "official-reflections-demo", "--pixel", "300,420",
                                    "--submission", str(RIGHT)],
    }
    for number in (2, 3, 5):  # every other chapter's whole-chapter check of a right answer, and its trace
        right = SUBMISSIONS / f"chapter{number}" / "right_book_style.py"
        cases[f"chapter {number}: cgfs check (whole chapter, right answer)"] = [
            "check", str(right), "--chapter", str(number), "--out", "img"]
    cases["chapter 5: cgfs trace (the camera demo, r=3)"] = ["trace", "official-camera-demo", "--pixel", "300,420"]
    with tempfile.TemporaryDirectory() as cwd:
        for label, parts in WRONG.items():
            path = Path(cwd) / f"{parts[0]}.py"
            texts = [(SUBMISSIONS / "chapter4" / f"{p}.py").read_text() for p in ["right_book_style", *parts]]
            path.write_text("\n\n".join(texts))
            cases[f"cgfs check (whole chapter, {label})"] = ["check", str(path), "--out", "img"]
        for name, args in cases.items():
            times = [timed(args, cwd) for _ in range(runs)]
            print(f"{name:<100} best {min(times):6.2f} s   median {statistics.median(times):6.2f} s   ({runs} runs)")


if __name__ == "__main__":
    main()
