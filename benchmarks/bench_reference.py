"""Benchmarks of the Mitsuba cross-check; prints its figures.

    python benchmarks/bench_reference.py [--repeat N] [--skip-conform]

1. The whole ``cgfs conform`` over the shipped scenes (a fresh process, so
   Mitsuba's start-up and variant probe count), with its peak memory.
   Target: under 12 s.
2. The matched mode at 600 x 600, r = 3, once Mitsuba is warm: the scene is
   loaded and rendered once (JIT compilation, kernel cache), then the render
   alone is timed ``--repeat`` times.  Target: under 1 s on llvm_ad_rgb.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
import time
from pathlib import Path

from measure import machine_line, run_process

ROOT = Path(__file__).resolve().parent.parent
SCENE = ROOT / "chapters/04-shadows-and-reflections/scenes/official-reflections-demo.toml"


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


def bench_conform():
    with tempfile.TemporaryDirectory() as out:
        return run_process([sys.executable, "-m", "cgfs", "conform", "--out", out], cwd=ROOT)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=5)
    parser.add_argument("--skip-conform", action="store_true")
    args = parser.parse_args()
    print(machine_line())
    if not args.skip_conform:  # first, while this process is small: a child's ru_maxrss includes what it forked from
        conform = bench_conform()
        print(f"cgfs conform over the shipped scenes: {conform.seconds:.1f} s (target < 12 s), "
              f"peak {conform.peak_mib:.0f} MiB resident, exit {conform.exit_status}")
        print("\n".join(f"  {line}" for line in conform.output.splitlines()))
    matched = bench_matched(args.repeat)
    print(f"matched 600x600 r=3 on {matched['variant']}:")
    print(f"  load {matched['load_s']:.3f} s, first render (compiles) {matched['first_render_s']:.3f} s")
    print(f"  warm render: median {matched['warm_median_s']:.3f} s, best {matched['warm_min_s']:.3f} s "
          "(target < 1 s)")
    print(f"  for scale, cgfs fast backend: {matched['cgfs_fast_s']:.3f} s")
    print(machine_line())
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
