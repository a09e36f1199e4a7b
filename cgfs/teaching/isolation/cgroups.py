"""One cgroup (v2) per sandboxed job, where the machine has one to give.

As root on a cgroup v2 hierarchy, each job runs in a cgroup of its own,
``<hierarchy>/cgfs-sandbox/uid-<uid>`` (the uid is leased, so the name is
this job's alone).  From it the grader gets, for that job and nothing else:

- **an end**: ``cgroup.kill`` kills every process of the job at once,
  whatever uid, session or pid namespace it is in;
- **CPU time**: ``cpu.stat``'s ``usage_usec``, the whole job's, read while it
  runs (every cgroup has it, with or without the cpu controller);
- **CPU pressure**: ``cpu.pressure``'s ``some total``, how long the job was
  ready to run but waited for a core: what tells a child that sleeps from one
  that a busy machine starved;
- where the hierarchy delegates them, **limits**: ``pids.max`` (with
  ``pids.events``) and ``memory.max`` (with ``memory.events``' ``oom_kill``).

Where a controller is not delegated (a hybrid hierarchy whose pids and
memory controllers are v1, or a container's root cgroup that holds
processes), that limit stays with the rlimits of the job's leased uid;
:func:`Support.describe` says which mechanism does what.  Where no cgroup
can be made at all (not root, no cgroup2 mount, a read-only one), or
``CGFS_SANDBOX_CGROUPS=off`` says not to, the sandbox works without one: the
leased uid's rlimits and the uid-wide reaper do the same, per job.

A process joins the job's cgroup before anything else runs: the sandbox
starts ``/bin/sh -c 'echo $$ > CGROUP/cgroup.procs && exec "$@"'``, so the
very first process of the job, and all it starts, are inside.
"""

from __future__ import annotations

import functools
import os
import select
import time
from dataclasses import dataclass

BASE = "cgfs-sandbox"
#: Processes the sandbox itself runs in a job's cgroup (bubblewrap's two, the helper) beyond the job's own.
OWN_PROCESSES = 3
_EMPTY_WAIT_S = 2.0


@dataclass(frozen=True)
class Support:
    """What this machine's cgroup v2 hierarchy gives a job."""

    base: str  #: the folder of the jobs' cgroups
    kill: bool  #: cgroup.kill (Linux 5.14)
    pressure: bool  #: cpu.pressure (PSI)
    pids: bool  #: the pids controller, delegated
    memory: bool  #: the memory controller, delegated

    def describe(self) -> str:
        """The mechanisms in words: ``cgroup v2 (end, CPU time, CPU pressure, processes, memory)``."""
        parts = ["end" if self.kill else "end (by its process list)", "CPU time"]
        parts += ["CPU pressure"] * self.pressure + ["processes"] * self.pids + ["memory"] * self.memory
        return f"cgroup v2 ({', '.join(parts)})"


def support() -> Support | None:
    """The cgroup v2 support for jobs here (found once per process), or None where there is none or it is off."""
    return _support(os.environ.get("CGFS_SANDBOX_CGROUPS", "on").lower() not in ("off", "0", "no"))


@functools.cache
def _support(wanted: bool) -> Support | None:
    if not wanted or os.geteuid() != 0:
        return None
    mount = _cgroup2_mount()
    if mount is None:
        return None
    base = os.path.join(mount, BASE)
    try:
        os.makedirs(base, exist_ok=True)
    except OSError:
        return None
    if not os.access(os.path.join(base, "cgroup.procs"), os.W_OK):
        return None
    wanted = [c for c in ("pids", "memory") if c in _words(os.path.join(mount, "cgroup.controllers"))]
    for controller in wanted:  # best effort: a root cgroup that holds processes refuses (EBUSY)
        for folder in (mount, base):
            _write(os.path.join(folder, "cgroup.subtree_control"), f"+{controller}")
    delegated = _words(os.path.join(base, "cgroup.subtree_control"))
    pressure = _readable(os.path.join(base, "cpu.pressure"))
    return Support(base, os.path.exists(os.path.join(base, "cgroup.kill")), pressure, "pids" in delegated,
                   "memory" in delegated)  # fmt: skip


class JobGroup:
    """The cgroup of the job running under ``uid`` (:meth:`make` it, read it, :meth:`end` it)."""

    def __init__(self, found: Support, uid: int):
        self.support = found
        self.path = os.path.join(found.base, f"uid-{uid}")
        self.procs = os.path.join(self.path, "cgroup.procs")

    def make(self, *, max_processes: int, memory_bytes: int) -> JobGroup:
        """Make the cgroup with its limits (one a dead grader left for this uid is ended first)."""
        self.end()
        os.mkdir(self.path)
        if self.support.pids:
            _write(os.path.join(self.path, "pids.max"), str(max_processes + OWN_PROCESSES))
        if self.support.memory:
            _write(os.path.join(self.path, "memory.max"), str(memory_bytes))
            _write(os.path.join(self.path, "memory.swap.max"), "0")
        return self

    def join_command(self, command: list[str]) -> list[str]:
        """``command`` started as this cgroup's first process."""
        return ["/bin/sh", "-c", 'echo $$ > "$0" && exec "$@"', self.procs, *command]

    def cpu_seconds(self) -> float:
        """CPU time the job's processes used, user and system (0.0 once the cgroup is gone)."""
        return _field(os.path.join(self.path, "cpu.stat"), "usage_usec") / 1e6

    def waited_seconds(self) -> float | None:
        """How long the job was ready to run but waited for a core (None without pressure accounting)."""
        if not self.support.pressure:
            return None
        try:
            with open(os.path.join(self.path, "cpu.pressure")) as f:
                some = f.readline().split()
        except OSError:
            return None
        totals = [w for w in some if w.startswith("total=")]
        return int(totals[0][6:]) / 1e6 if totals else None

    def oom_kills(self) -> int:
        """Processes of the job the kernel's OOM killer ended inside its memory limit."""
        return _field(os.path.join(self.path, "memory.events"), "oom_kill") if self.support.memory else 0

    def process_limit_hits(self) -> int:
        """Forks the job was refused at ``pids.max``."""
        return _field(os.path.join(self.path, "pids.events"), "max") if self.support.pids else 0

    def end(self) -> None:
        """Kill every process of the job, wait (on the cgroup's events) until none is left, remove the cgroup."""
        events = os.path.join(self.path, "cgroup.events")
        end = time.monotonic() + _EMPTY_WAIT_S
        while os.path.isdir(self.path):
            if self.support.kill:
                _write(os.path.join(self.path, "cgroup.kill"), "1")
            else:
                for pid in _words(self.procs):
                    try:
                        os.kill(int(pid), 9)
                    except (ProcessLookupError, ValueError):
                        pass
            if _wait_empty(events, end):
                try:
                    os.rmdir(self.path)
                except FileNotFoundError:
                    return
                except OSError:
                    pass  # a process joined as it emptied: kill again
            if time.monotonic() >= end:
                return  # a process stuck in the kernel: the cgroup is cleared at this uid's next lease


def _wait_empty(events: str, end: float) -> bool:
    """Whether the cgroup has no process left, waiting until ``end`` for its ``populated 0`` event."""
    try:
        fd = os.open(events, os.O_RDONLY)
    except FileNotFoundError:
        return True
    try:
        poller = select.poll()
        poller.register(fd, select.POLLPRI | select.POLLERR)
        while True:
            try:
                os.lseek(fd, 0, os.SEEK_SET)
                if b"populated 0" in os.read(fd, 4096):
                    return True
            except OSError:  # ENODEV: the cgroup was removed meanwhile
                return True
            left = end - time.monotonic()
            if left <= 0:
                return False
            poller.poll(max(1, int(left * 1000)))  # the kernel notifies a change of cgroup.events
    finally:
        os.close(fd)


def _cgroup2_mount() -> str | None:
    """Where the cgroup v2 hierarchy is mounted (``/sys/fs/cgroup``, or ``/sys/fs/cgroup/unified`` when hybrid)."""
    try:
        with open("/proc/self/mounts") as f:
            for line in f:
                fields = line.split()
                if len(fields) > 3 and fields[2] == "cgroup2" and "rw" in fields[3].split(","):
                    return fields[1]
    except OSError:
        pass
    return None


def _words(path: str) -> list[str]:
    try:
        with open(path) as f:
            return f.read().split()
    except OSError:
        return []


def _readable(path: str) -> bool:
    try:
        with open(path) as f:
            f.readline()
        return True
    except OSError:  # EOPNOTSUPP where the kernel runs with psi=0
        return False


def _write(path: str, text: str) -> bool:
    try:
        with open(path, "w") as f:
            f.write(text)
        return True
    except OSError:
        return False


def _field(path: str, name: str) -> int:
    try:
        with open(path) as f:
            for line in f:
                key, _, value = line.partition(" ")
                if key == name:
                    return int(value)
    except (OSError, ValueError):
        pass
    return 0


__all__ = ["JobGroup", "Support", "support"]
