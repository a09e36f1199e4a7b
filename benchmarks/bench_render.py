"""Benchmark rendering the official reflections demo scene (600 x 600, r = 3).

Prints, with the machine's load average first (the figures are only
comparable within one run):

1. the whole ``cgfs render`` process (start, imports, render, PNG), best and
   median of ``--processes`` runs, for the default backend and for numpy;
2. the first render after an install, which builds the compiled kernel;
3. in-process render time of each renderer, best and median of ``--runs``
   after a warm-up: ``compiled`` (what ``fast`` runs where numba is
   installed) and ``numpy`` (its fallback); ``listing`` once;
4. beside each time, peak memory: for in-process renders measured in a
   fresh child (peak resident set from /proc/self/status, Linux, and the
   peak traced by tracemalloc in a second render, except for the listing, which
   tracemalloc would slow tenfold); for whole processes their own ru_maxrss
   (from wait4; measured before this script imports numpy, since a child's
   figure includes the process it was forked from).

The official demo's code is not part of this repository; its figures, measured
on this kind of machine, are the yardstick: 0.40-0.43 s in-process (warm, in
Node) and 0.56 s as a whole process.

Run:  .venv/bin/python benchmarks/bench_render.py [--runs N] [--processes N] [--skip-listing]
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from measure import best_and_median, machine_line, run_process

ROOT = Path(__file__).resolve().parent.parent
SCENE = ROOT / "chapters" / "04-shadows-and-reflections" / "scenes" / "official-reflections-demo.toml"
#: The official demo in Node on this kind of machine: warm in-process (the faster end of 0.40-0.43 s) ...
DEMO_IN_PROCESS_SECONDS = 0.40
#: ... and as a whole process.
DEMO_PROCESS_SECONDS = 0.56

_CHILD = """
import json, sys, time, tracemalloc
import cgfs

def high_water_kib():
    # VmHWM: this process's peak resident set (unlike ru_maxrss, not inherited across fork)
    with open("/proc/self/status") as f:
        return int(next(line for line in f if line.startswith("VmHWM")).split()[1])

backend, traced = sys.argv[1], sys.argv[3] == "traced"
scene = cgfs.load_scene(sys.argv[2])
options = cgfs.resolve_options(scene, width=600, height=600, recursion_depth=3)
baseline_kib = high_water_kib()
image = cgfs.render(scene, options, backend=backend)  # timed without tracemalloc, which slows Python down
traced_peak = None
if traced:
    tracemalloc.start()
    cgfs.render(scene, options, backend=backend)
    traced_peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
print(json.dumps({"seconds": image.seconds, "renderer": image.renderer, "rss_kib": high_water_kib(),
                  "baseline_kib": baseline_kib, "traced_peak": traced_peak}))
"""


def child_measurement(backend: str, traced: bool = True) -> dict:
    """A fresh process's first render (its time) and its peak memory, with a second, traced render if asked."""
    argv = [sys.executable, "-c", _CHILD, backend, str(SCENE), "traced" if traced else "untraced"]
    return json.loads(subprocess.run(argv, check=True, capture_output=True, text=True).stdout)


def memory_text(m: dict) -> str:
    traced = f", {m['traced_peak'] / 2**20:.0f} MiB traced" if m["traced_peak"] is not None else ""
    return (f"peak {m['rss_kib'] / 1024:.0f} MiB resident ({(m['rss_kib'] - m['baseline_kib']) / 1024:.0f} MiB "
            f"above the loaded interpreter){traced}")


def in_process(args) -> None:
    import cgfs

    scene = cgfs.load_scene(SCENE)
    options = cgfs.resolve_options(scene, width=600, height=600, recursion_depth=3)
    print(f"in-process, {SCENE.name}, 600 x 600, r = 3, {options.interval.value} interval "
          f"(the demo: {DEMO_IN_PROCESS_SECONDS:.2f} s; target <= 0.080 s):")
    for backend in ("compiled", "numpy"):
        try:
            cgfs.render(scene, options, backend=backend)  # warm-up (and, once, the kernel's build)
        except cgfs.OptionsError as exc:
            print(f"  {backend:8s}: not available here ({exc})")
            continue
        times = [cgfs.render(scene, options, backend=backend).seconds for _ in range(args.runs)]
        fresh = child_measurement(backend)
        print(f"  {backend:8s}: {best_and_median(times)}, {DEMO_IN_PROCESS_SECONDS / min(times):.1f}x the demo; "
              f"first in a fresh process {fresh['seconds']:.3f} s, {memory_text(fresh)}")
    if not args.skip_listing:
        fresh = child_measurement("listing", traced=False)
        print(f"  listing : {fresh['seconds']:.2f} s once, {memory_text(fresh)}")
    default = cgfs.render(scene, options)
    print(f"  the default backend ran: {default.backend_label}")


def whole_process(args) -> None:
    script = Path(sys.executable).with_name("cgfs")
    command = [str(script)] if script.exists() else [sys.executable, "-m", "cgfs"]
    print(f"whole process, `cgfs render SCENE -o OUT.png -q` (the demo: {DEMO_PROCESS_SECONDS:.2f} s; "
          f"target <= {DEMO_PROCESS_SECONDS / 1.5:.2f} s):")
    with tempfile.TemporaryDirectory() as folder:
        for backend in ("fast", "numpy"):
            argv = command + ["render", str(SCENE), "-o", str(Path(folder) / "out.png"), "-q", "--backend", backend]
            run_process(argv)  # warm-up: files cached by the system
            runs = [run_process(argv) for _ in range(args.processes)]
            failed = [r for r in runs if r.exit_status != 0]
            if failed:
                print(f"  {backend:8s}: exit {failed[0].exit_status}: {failed[0].output}")
                continue
            seconds = [r.seconds for r in runs]
            print(f"  {backend:8s}: {best_and_median(seconds)}, {DEMO_PROCESS_SECONDS / min(seconds):.1f}x the demo; "
                  f"peak {max(r.peak_mib for r in runs):.0f} MiB resident")

        # the first run after an install: an empty kernel cache
        env = dict(os.environ, CGFS_CACHE_DIR=str(Path(folder) / "empty-cache"))
        first = run_process(command + ["render", str(SCENE), "-o", str(Path(folder) / "first.png")], env=env)
        print(f"  first run after an install (builds the compiled kernel): {first.seconds:.2f} s, "
              f"peak {first.peak_mib:.0f} MiB resident; it said: {first.output}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=15, help="timed in-process renders per renderer (default 15)")
    parser.add_argument("--processes", type=int, default=10, help="timed whole processes per backend (default 10)")
    parser.add_argument("--skip-listing", action="store_true", help="do not time the (slow) listing backend")
    args = parser.parse_args()
    print(machine_line())
    start = time.perf_counter()
    whole_process(args)  # first, while this process is small: a child's ru_maxrss includes what it forked from
    in_process(args)
    print(machine_line() + f" (after {time.perf_counter() - start:.0f} s of benchmarks)")


if __name__ == "__main__":
    main()
