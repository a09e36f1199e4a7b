"""Benchmark the two cgfs backends on the official reflections demo scene.

Prints, for 600 x 600 at recursion depth 3: the fast backend's render time
(best and median of several runs after a warm-up), the listing backend's
render time (one run), and the peak memory of each, measured in a fresh
child process (peak resident set size from /proc/self/status, Linux, and
the peak of Python/numpy allocations traced by tracemalloc).

Run:  .venv/bin/python benchmarks/bench_render.py [--runs N] [--skip-listing]
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
SCENE = ROOT / "chapters" / "04-shadows-and-reflections" / "scenes" / "official-reflections-demo.toml"
#: The official demo's own code, whole Node process, on this kind of machine
#: (the figure the project was given; its code is not part of this repository).
NODE_DEMO_SECONDS = 0.67

_CHILD = """
import json, sys, time, tracemalloc
import cgfs

def high_water_kib():
    # VmHWM: this process's peak resident set (unlike ru_maxrss, not inherited across fork)
    with open("/proc/self/status") as f:
        return int(next(line for line in f if line.startswith("VmHWM")).split()[1])

backend = sys.argv[1]
scene = cgfs.load_scene(sys.argv[2])
options = cgfs.resolve_options(scene, width=600, height=600, recursion_depth=3)
baseline_kib = high_water_kib()
tracemalloc.start()
start = time.perf_counter()
cgfs.render(scene, options, backend=backend)
seconds = time.perf_counter() - start
traced_peak = tracemalloc.get_traced_memory()[1]
tracemalloc.stop()
print(json.dumps({"seconds": seconds, "rss_kib": high_water_kib(), "baseline_kib": baseline_kib,
                  "traced_peak": traced_peak}))
"""


def child_measurement(backend: str) -> dict:
    out = subprocess.run(
        [sys.executable, "-c", _CHILD, backend, str(SCENE)], check=True, capture_output=True, text=True
    )
    return json.loads(out.stdout)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=7, help="timed fast-backend runs (default 7)")
    parser.add_argument("--skip-listing", action="store_true", help="do not time the (slow) listing backend")
    args = parser.parse_args()

    import cgfs

    scene = cgfs.load_scene(SCENE)
    options = cgfs.resolve_options(scene, width=600, height=600, recursion_depth=3)

    cgfs.render(scene, options, backend="fast")  # warm-up
    times = []
    for _ in range(args.runs):
        start = time.perf_counter()
        cgfs.render(scene, options, backend="fast")
        times.append(time.perf_counter() - start)
    best, median = min(times), statistics.median(times)

    print(f"scene: {SCENE.name}, 600 x 600, recursion depth 3, {options.interval.value} interval")
    print(
        f"fast backend:    best {best:.3f} s, median {median:.3f} s over {args.runs} runs "
        f"({NODE_DEMO_SECONDS / median:.1f}x faster than the official demo's {NODE_DEMO_SECONDS} s in Node; "
        "target >= 3x)"
    )
    if not args.skip_listing:
        start = time.perf_counter()
        cgfs.render(scene, options, backend="listing")
        print(f"listing backend: {time.perf_counter() - start:.2f} s (target < 15 s)")

    for backend in ("fast",) + (() if args.skip_listing else ("listing",)):
        m = child_measurement(backend)
        print(
            f"peak memory, {backend:7s}: {m['rss_kib'] / 1024:.0f} MiB resident for the whole process "
            f"({(m['rss_kib'] - m['baseline_kib']) / 1024:.0f} MiB above the loaded interpreter), "
            f"{m['traced_peak'] / 2**20:.0f} MiB peak traced allocations (target < 1 GiB)"
        )


if __name__ == "__main__":
    main()
