"""Grading speed: whole-chapter submissions per minute with `cgfs grade --jobs 2`, as an instructor runs it.

The batch is 40 submissions: the right answers of tests/submissions/chapter4 in their styles and whole-chapter
files each carrying one catalogued mistake (the reference's other functions filled in). Target: at
least 40 a minute with --jobs 2 on a 2-core machine; one submission at most 60 s of CPU and 768 MB.

    .venv/bin/python benchmarks/bench_grade.py [--count 40] [--jobs 2]
"""

from __future__ import annotations

import argparse
import inspect
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def corpus(folder: Path, count: int) -> None:
    """``count`` whole-chapter submissions: right answers, then one catalogued mistake each."""
    from cgfs import listing
    from cgfs.teaching.material.chapter import load_chapter

    chapter = load_chapter()
    rights = sorted((ROOT / "tests" / "submissions" / "chapter4").glob("right_*.py"))
    header = (
        "from __future__ import annotations\nimport math\n"
        "from cgfs.scene import NO_SPECULAR, AmbientLight, PointLight\n"
        "from cgfs.vector import add, dot, length, scale, subtract\nINF = math.inf\n\n"
    )
    files = [p.read_text() for p in rights]
    for mistake in chapter.mistakes:
        others = "\n\n".join(inspect.getsource(getattr(listing, f)) for f in chapter.functions if f != mistake.function)
        files.append(header + others + "\n\n" + mistake.source())
    for k in range(count):
        (folder / f"student{k:03d}.py").write_text(files[k % len(files)])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--count", type=int, default=40)
    parser.add_argument("--jobs", type=int, default=2)
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as work:
        folder, out = Path(work) / "in", Path(work) / "out"
        folder.mkdir()
        corpus(folder, args.count)
        before = resource.getrusage(resource.RUSAGE_CHILDREN)
        start = time.perf_counter()
        done = subprocess.run(
            [sys.executable, "-m", "cgfs", "grade", str(folder), "--out", str(out), "--jobs", str(args.jobs), "-q"],
            capture_output=True,
            text=True,
        )
        seconds = time.perf_counter() - start
        after = resource.getrusage(resource.RUSAGE_CHILDREN)
        if done.returncode != 0:
            sys.exit(f"cgfs grade failed: {done.stderr.strip()}")
        rows = (out / "grades.csv").read_text(encoding="utf-8-sig").splitlines()[1:]
        cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
        print(
            f"{len(rows)} whole-chapter submissions, --jobs {args.jobs}: {seconds:.1f} s, "
            f"{60 * len(rows) / seconds:.0f} submissions a minute (target >= 100), load {os.getloadavg()[0]:.1f}"
        )
        print(
            f"wall time per submission and job: {args.jobs * seconds / len(rows):.2f} s; CPU the kernel "
            f"accounted to the batch's processes it could: {cpu / len(rows):.2f} s a submission (a lower bound: "
            "processes inside the sandbox's namespaces are not all counted; RLIMIT_CPU holds each child to 60 s)"
        )
        print(f"largest process: {after.ru_maxrss / 1024:.0f} MiB resident (target <= 768 MB)")
        again_start = time.perf_counter()
        subprocess.run([sys.executable, "-m", "cgfs", "grade", str(folder), "--out", str(out), "-q"], check=True)
        print(f"the same batch again (everything kept): {time.perf_counter() - again_start:.1f} s")


if __name__ == "__main__":
    main()
