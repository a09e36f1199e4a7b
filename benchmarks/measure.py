"""Shared by the benchmark scripts: timing a whole process with its peak memory, and the machine's load."""

from __future__ import annotations

import os
import statistics
import subprocess
import time
from dataclasses import dataclass


@dataclass
class ProcessRun:
    seconds: float  #: wall-clock time, start to exit
    peak_mib: float  #: the process's peak resident set (ru_maxrss of that one child)
    exit_status: int
    output: str  #: standard output and error together


def run_process(argv: list[str], cwd=None, env=None) -> ProcessRun:
    """Run ``argv`` to its end; its wall time and, from ``wait4``, its own peak memory."""
    start = time.perf_counter()
    process = subprocess.Popen(argv, cwd=cwd, env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT)
    output = process.stdout.read()
    _, status, usage = os.wait4(process.pid, 0)
    seconds = time.perf_counter() - start
    process.returncode = os.waitstatus_to_exitcode(status)  # reaped here; Popen must not wait again
    process.stdout.close()
    return ProcessRun(seconds, usage.ru_maxrss / 1024, process.returncode, output.decode(errors="replace").strip())


def best_and_median(seconds: list[float]) -> str:
    return f"best {min(seconds):.3f} s, median {statistics.median(seconds):.3f} s over {len(seconds)}"


def machine_line() -> str:
    one, five, fifteen = os.getloadavg()
    return f"machine: {os.cpu_count()} cores, load average {one:.2f} {five:.2f} {fifteen:.2f} (1, 5, 15 min)"
