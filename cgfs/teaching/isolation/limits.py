"""What one sandboxed child may use, and what comes back from it: limits, results, causes, errors."""

from __future__ import annotations

from dataclasses import dataclass

from ...errors import CgfsError

REPLY_BYTES = 16 * 1024 * 1024
"""The most of the reply pipe that is kept; the rest is read and dropped."""



#: Wall-clock seconds a child may take per CPU second it is allowed: only a backstop for a child that
#: sleeps or blocks (load 8 on two cores slows a CPU-bound child about 4.5 times).
WALL_PER_CPU = 6.0



class SandboxError(CgfsError):
    """No usable sandbox level, or a forced level that does not work here."""

    exit_code = 1  # not the user's input: the batch cannot run here



class SandboxLevelError(SandboxError):
    """``CGFS_SANDBOX`` names no level: bad input, not a machine that cannot run one."""

    exit_code = 2



class Interrupted(KeyboardInterrupt):
    """:func:`interrupt` stopped this run: its child was killed, or never started."""



@dataclass(frozen=True)
class Limits:
    """What one child may use.  Defaults fit inside Gradescope's 768 MB container.

    "Too slow" is judged on CPU time (``cpu_s``): the job's cgroup where it
    has one, else ``RLIMIT_CPU`` and the child's rusage.  The wall clock
    (``timeout_s``) is a generous backstop for a child that sleeps or
    blocks: :meth:`for_cpu` makes it :data:`WALL_PER_CPU` times the CPU.
    """

    timeout_s: float = 120.0  # wall clock for the whole child, then the whole tree is killed
    cpu_s: float = 20.0  # CPU seconds of the whole child: RLIMIT_CPU per process, the cgroup's count for the job
    memory_mb: int = 768  # RLIMIT_AS (address space) of every process of the child
    max_processes: int = 16  # RLIMIT_NPROC where it binds (an unprivileged uid); a pid namespace always
    output_bytes: int = 64_000  # stdout and stderr are each truncated to this
    file_bytes: int = 8_000_000  # RLIMIT_FSIZE, and the size of the private /tmp and of the work folder's tmpfs

    def __post_init__(self):
        for name in ("timeout_s", "cpu_s", "memory_mb", "max_processes", "output_bytes", "file_bytes"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not value > 0:
                raise ValueError(f"Limits.{name} must be a positive number, got {value!r}")

    @classmethod
    def for_cpu(cls, cpu_s: float, **others) -> Limits:
        """Limits of ``cpu_s`` CPU seconds, with the wall clock as a backstop :data:`WALL_PER_CPU` times that."""
        return cls(timeout_s=cpu_s * WALL_PER_CPU, cpu_s=cpu_s, **others)



@dataclass(frozen=True)
class SandboxResult:
    """What came back from one child.  Only ``reply`` is meant for scoring."""

    status: str  # "ok" (exit 0), "error" (other exit, a crash), "timeout", "memory", "grader-fault"
    returncode: int | None  # exit status; -N when killed by signal N; None if it never started
    reply: bytes  # what the child wrote on the reply pipe (at most REPLY_BYTES), nothing else
    stdout: str  # captured, truncated to Limits.output_bytes, decoded with errors="replace"
    stderr: str
    seconds: float  # wall clock
    sandbox: str  # the isolation used, e.g. "bubblewrap+uid"
    reply_times: tuple = ()  # (bytes of reply read so far, time.monotonic() then, job's CPU s then), per chunk
    cause: str = ""  # why it ended: see CAUSES
    cpu_seconds: float = 0.0  # CPU time of the whole job (its cgroup's, else its rusage)
    why: str = ""  # for a grader-fault: what went wrong, in words an instructor can act on
    confinement: str = ""  # the mechanisms that held this job (uid lease, cgroup, rlimits)



#: Why a child ended, as the grader observed it, and the status each gives.
CAUSES = {
    "exit": "ok or error",  # it exited by itself (status 0: ok)
    "crash": "error",  # a fatal signal of its own making (SIGSEGV, SIGABRT, SIGFPE, ...)
    "wall": "timeout",  # the grader's clock ran out while it slept or blocked
    "cpu": "timeout",  # its CPU limit (SIGXCPU, RLIMIT_CPU's SIGKILL, or the cgroup's count)
    "memory": "memory",  # the OOM killer inside its memory limit (cgroup event, or near RLIMIT_AS)
    "outside": "grader-fault",  # a signal the grader did not send, no limit reached
    "setup": "grader-fault",  # the sandbox's set-up failed before the student's program ran
    "busy": "grader-fault",  # the wall clock ran out while it waited for a core, not for itself
}
