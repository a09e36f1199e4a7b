"""Benchmarks of the Mitsuba cross-check; prints its figures.

    python benchmarks/bench_reference.py [--repeat N] [--skip-conform] [--skip-cold]

1. The matched mode at 600 x 600, r = 3, once Mitsuba is warm: the scene is
   loaded and rendered once (JIT compilation, kernel cache), then the render
   alone is timed ``--repeat`` times.  Target: under 1 s on llvm_ad_rgb.
2. The whole ``cgfs conform`` over every chapter's shipped scenes at its default
   200 x 200, as a user runs it: a fresh process, so Python's and Mitsuba's
   start-up, the variant probe and writing the report all count.  Twice:
   with Dr.Jit's on-disk kernel cache as it is after one run (``warm``, what
   every run after the first sees), and with an empty one (``cold``, the
   first run after installing or changing the integrator), each with the
   process's CPU time (less sensitive to other load on the machine) and peak
   resident memory.  Target: at most 12 s warm.
"""

from __future__ import annotations

import argparse
import os
import re
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
SCENE = ROOT / "chapters" / "04-shadows-and-reflections" / "scenes" / "official-reflections-demo.toml"

# The child: ``cgfs conform --out DIR``, then its own peak memory on stderr.
_CONFORM_CHILD = """
import resource, sys
from cgfs.cli import main
status = main(["conform", "--out", sys.argv[1]])
usage = resource.getrusage(resource.RUSAGE_SELF)
children = resource.getrusage(resource.RUSAGE_CHILDREN)  # the variant probe
cpu = usage.ru_utime + usage.ru_stime + children.ru_utime + children.ru_stime
print("peak_kib", usage.ru_maxrss, "cpu_s", cpu, file=sys.stderr)
sys.exit(status)
"""


def bench_matched(repeat: int) -> dict:
    import cgfs
    from cgfs.reference.variants import activate

    variant = activate()
    from cgfs.reference.matched import load_matched_scene, render_matched

    scene = cgfs.load_scene(SCENE)
    options = cgfs.resolve_options(scene, width=600, height=600, recursion_depth=3)
    start = time.perf_counter()
    mitsuba_scene = load_matched_scene(scene, options)
    load_seconds = time.perf_counter() - start
    first = render_matched(scene, options, mitsuba_scene=mitsuba_scene).seconds
    warm = [render_matched(scene, options, mitsuba_scene=mitsuba_scene).seconds for _ in range(repeat)]
    start = time.perf_counter()
    cgfs.render_canvas(scene, options, backend="fast")
    fast_seconds = time.perf_counter() - start
    return {
        "variant": variant,
        "load_s": load_seconds,
        "first_render_s": first,
        "warm_median_s": statistics.median(warm),
        "warm_min_s": min(warm),
        "cgfs_fast_s": fast_seconds,
    }


def bench_conform(kernel_cache_home: str | None = None) -> dict:
    """One ``cgfs conform`` in a fresh process; ``kernel_cache_home`` gives Dr.Jit an empty cache there."""
    env = dict(os.environ)
    if kernel_cache_home is not None:
        # Dr.Jit keeps compiled kernels in $HOME/.drjit; matplotlib keeps its font cache where it was.
        env.setdefault("MPLCONFIGDIR", str(Path.home() / ".config" / "matplotlib"))
        env["HOME"] = kernel_cache_home
    with tempfile.TemporaryDirectory() as out:
        start = time.perf_counter()
        done = subprocess.run(
            [sys.executable, "-c", _CONFORM_CHILD, out], cwd=ROOT, capture_output=True, text=True, env=env
        )
        seconds = time.perf_counter() - start
    peak = re.search(r"peak_kib (\d+) cpu_s ([0-9.]+)", done.stderr)
    return {
        "exit_status": done.returncode,
        "seconds": seconds,
        "peak_mib": int(peak.group(1)) / 1024 if peak else float("nan"),
        "cpu_s": float(peak.group(2)) if peak else float("nan"),
        "summary": done.stdout.strip().splitlines()[-1] if done.stdout.strip() else done.stderr.strip()[-300:],
    }


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=5)
    parser.add_argument("--skip-conform", action="store_true")
    parser.add_argument("--skip-cold", action="store_true", help="do not time a run with an empty kernel cache")
    args = parser.parse_args()
    matched = bench_matched(args.repeat)
    print(f"matched 600x600 r=3 on {matched['variant']}:")
    print(f"  load {matched['load_s']:.3f} s, first render (compiles) {matched['first_render_s']:.3f} s")
    print(f"  warm render: median {matched['warm_median_s']:.3f} s, best {matched['warm_min_s']:.3f} s (target < 1 s)")
    print(f"  for scale, cgfs fast backend: {matched['cgfs_fast_s']:.3f} s")
    if args.skip_conform:
        return 0
    runs = []
    if not args.skip_cold:
        with tempfile.TemporaryDirectory() as home:
            runs.append(("cold (empty kernel cache)", bench_conform(kernel_cache_home=home)))
    bench_conform()  # fills the kernel cache if it was empty
    runs.append(("warm (kernel cache filled)", bench_conform()))
    print("cgfs conform, every chapter's shipped scenes at 200x200, whole process:")
    for name, run in runs:
        print(
            f"  {name}: {run['seconds']:.1f} s wall, {run['cpu_s']:.1f} s CPU (all cores), "
            f"peak memory {run['peak_mib']:.0f} MiB, exit {run['exit_status']}"
        )
    print(f"  (target: warm at most 12 s) {runs[-1][1]['summary']}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
