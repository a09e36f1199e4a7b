"""What the sandbox costs per run, at every level that works here; prints its figures.

    python benchmarks/bench_sandbox.py [--repeat N]

Each run starts a child that imports numpy and answers on the reply pipe,
first as a bare ``subprocess.run`` (no sandbox: the baseline), then through
each sandbox level.  The overhead is the level's median minus the baseline's.
Then, as root, what the shared-machine mechanisms cost per job on their own:
a uid lease (taken, marked, cleared, given back), a job's cgroup (made, ended,
removed), and a ``+uid`` run with its cgroup against one without
(``CGFS_SANDBOX_CGROUPS=off``).
For scale: the grading target is 100 whole submissions a minute with 2 jobs,
that is 1.2 s of wall clock per submission per job, in which a whole-chapter
submission starts six children.
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import time

from cgfs.teaching.isolation import cgroups, child_runtime, landlock, mounts, sandbox, uid_leases

# The child as graders start it: isolated, no site packages, numpy from the staged runtime's folder.
CHILD = (
    "import sys; sys.path[:0] = sys.argv[1:]; import os, numpy; "
    "os.write(int(os.environ['CGFS_REPLY_FD']), str(numpy.arange(4).sum()).encode())"
)
BUDGET_S = 60 / 100 * 2  # per submission per job, at the target of 100 submissions a minute with 2 jobs


def command(python: str) -> list[str]:
    return [os.path.realpath(python), "-I", "-S", "-c", CHILD, str(child_runtime.stage().site)]


def bare(python: str) -> float:
    read, write = os.pipe()
    env = {"PATH": "/usr/bin:/bin", "CGFS_REPLY_FD": str(write), "OPENBLAS_NUM_THREADS": "1"}
    start = time.perf_counter()
    subprocess.run(command(python), env=env, pass_fds=(write,), check=True, capture_output=True)
    seconds = time.perf_counter() - start
    os.close(write)
    assert os.read(read, 100) == b"6"
    os.close(read)
    return seconds


def sandboxed(level: str, python: str) -> float:
    result = sandbox.run(command(python), b"", sandbox=level, view=sandbox.View(child_runtime.stage().mounts))
    if result.status != "ok" or result.reply != b"6":
        raise SystemExit(f"bench_sandbox: {level} failed: {result.status} {result.stderr.strip()[-200:]}")
    return result.seconds


def interpreter_for(level: str) -> str | None:
    """This interpreter if the level can run it, else the system's (a uid may not reach a venv under /root)."""
    for python in (sys.executable, "/usr/bin/python3"):
        if os.path.exists(python) and sandbox.check(python=python, level=level) is None:
            try:
                subprocess.run(command(python), check=True, capture_output=True,
                               env={"CGFS_REPLY_FD": "1"})
            except subprocess.CalledProcessError:
                continue
            return python
    return None


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=15)
    args = parser.parse_args()
    print(f"sandbox overhead per run (median of {args.repeat}), child: python -I, import numpy, reply")
    print(f"load average before: {os.getloadavg()[0]:.2f} on {os.cpu_count()} cores")
    print(f"probe() picks: {sandbox.probe()}")
    # round robin, so that a change in the machine's load falls on every row alike
    rows: dict[tuple[str, str], list[float]] = {}
    for level in sandbox.LEVELS:
        python = interpreter_for(level)
        if python is None:
            why = sandbox.check(level) or "its uid cannot run this interpreter, and the system's has no numpy"
            print(f"  {level:15s} not measured: {why}")
            continue
        rows.setdefault(("bare", python), [])
        rows[(level, python)] = []
    for round_ in range(args.repeat + 1):  # the first round warms the page cache
        for (level, python), times in rows.items():
            seconds = bare(python) if level == "bare" else sandboxed(level, python)
            if round_:
                times.append(seconds)
    medians = {key: statistics.median(times) for key, times in rows.items()}
    for (level, python), seconds in medians.items():
        if level == "bare":
            print(f"  {'bare':15s} {seconds * 1000:7.1f} ms  ({python}, no sandbox)")
            continue
        overhead = seconds - medians[("bare", python)]
        print(f"  {level:15s} {seconds * 1000:7.1f} ms  overhead {overhead * 1000:6.1f} ms"
              f" = {overhead / BUDGET_S:5.1%} of the {BUDGET_S:.0f} s per submission per job")
    if os.geteuid() == 0:
        mechanisms(args.repeat)
    print(f"load average after: {os.getloadavg()[0]:.2f}")
    return 0


def _median_ms(action, repeat: int) -> float:
    times = []
    for _ in range(repeat):
        start = time.perf_counter()
        action()
        times.append(time.perf_counter() - start)
    return statistics.median(times) * 1000


def mechanisms(repeat: int) -> None:
    """The per-job cost of the uid lease and the job's cgroup, each alone and in a whole run."""
    print("per job, what a shared machine needs (median ms):")

    def lease():
        with uid_leases.acquire() as held:
            held.start("bench")
            held.clean()

    print(f"  uid lease (acquire, mark, clear, release)   {_median_ms(lease, repeat * 10):6.2f} ms")
    found = cgroups.support()
    if found is None:
        print("  job cgroup: none here (no writable cgroup v2 hierarchy)")
    else:
        uid = uid_leases.uid_base() + uid_leases.POOL_SIZE - 1

        def group():
            cgroups.JobGroup(found, uid).make(max_processes=16, memory_bytes=1 << 30).end()

        print(f"  job cgroup (make, end, remove)             {_median_ms(group, repeat * 10):6.2f} ms  "
              f"[{found.describe()}]")
    level = sandbox.probe()
    if not level.endswith("+uid"):
        return
    python = interpreter_for(level)
    runs: dict[str, list[float]] = {"on": [], "off": []}
    for round_ in range(repeat + 1):
        for setting, times in runs.items():
            os.environ["CGFS_SANDBOX_CGROUPS"] = setting
            seconds = sandboxed(level, python)
            if round_:
                times.append(seconds)
    os.environ.pop("CGFS_SANDBOX_CGROUPS")
    on, off = (statistics.median(runs[k]) * 1000 for k in ("on", "off"))
    print(f"  {level} run with its cgroup {on:7.1f} ms, without {off:7.1f} ms: {on - off:+.1f} ms per job")
    landlocked(repeat)


def landlocked(repeat: int) -> None:
    """What Landlock's rules cost a job at rlimits+uid (no mount namespace): the same run with and without them."""
    python = interpreter_for("rlimits+uid")
    if python is None or not landlock.abi():
        print("  rlimits+uid with Landlock: not measured here (no such level, or no Landlock)")
        return
    kept = landlock.abi
    runs: dict[str, list[float]] = {"with": [], "without": []}
    try:
        for round_ in range(repeat + 1):
            for setting, times in runs.items():
                landlock.abi = kept if setting == "with" else (lambda: 0)
                seconds = sandboxed("rlimits+uid", python)
                if round_:
                    times.append(seconds)
    finally:
        landlock.abi = kept
    on, off = (statistics.median(runs[k]) * 1000 for k in ("with", "without"))
    read, listed = mounts.readable(python, sandbox.View(child_runtime.stage().mounts), False)
    rules = len(landlock.rules(read, [], listed)["rules"])
    print(f"  rlimits+uid run with Landlock ({rules} rules) {on:7.1f} ms, without {off:7.1f} ms: "
          f"{on - off:+.1f} ms per job")


if __name__ == "__main__":
    sys.exit(main())
