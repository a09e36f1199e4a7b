"""Run untrusted code in a child process, with limits, and capture what it says.

The grader never imports a submission: it starts a child process through
:func:`run`, sends it a request on standard input and reads its answer from a
dedicated reply pipe (file descriptor ``$CGFS_REPLY_FD`` in the child).  What
the child prints on stdout and stderr is captured and truncated; it never
counts.  The trusted side decodes, validates and scores the reply.

Isolation comes in levels, strongest first (:data:`LEVELS`); :func:`probe`
finds the strongest that really works on this machine by running a tiny child
through it, and every :class:`SandboxResult` names the level it used:

``bubblewrap+uid`` (grader is root)
    bubblewrap with new pid, network, ipc and uts namespaces and a file system
    of an allow-list (:class:`View`): the system's shared libraries, the
    interpreter and its standard library, and the folders the caller names,
    all read-only, with a private ``/tmp``; no capabilities; inside, the child
    drops to an unprivileged uid of its own (leased for the job), so
    ``RLIMIT_NPROC`` binds.
``bubblewrap`` (grader is not root, or forced)
    the same namespaces in a user namespace, as the grader's own uid.
``rlimits+uid`` (grader is root, bubblewrap unusable, e.g. Docker without
    user namespaces): a new session, resource limits, the job's own uid and,
    where the kernel allows it, a new network namespace (``+netns``).  There
    is no mount namespace: the child sees what any other uid may read, and
    what it leaves in world-writable folders is removed after each job.
``rlimits`` (last resort): a new session and resource limits.  It cannot stop
    the child from signalling the grader; as root it is refused unless forced.

At the ``+uid`` levels a job's uid is leased machine-wide for the job's
length (:mod:`cgfs.teaching.isolation.uid_leases`), so whatever counts or kills per uid
touches this job alone, and, where the machine gives one, the job runs in a
cgroup of its own (:mod:`cgfs.teaching.isolation.cgroups`) that measures its CPU time
and ends it whole.

Every result says why the child ended (:attr:`SandboxResult.cause`), from
what this process saw: its own clock, the CPU and memory the job used, the
exit.  A death the grader did not cause (a kill from outside, a set-up that
failed, a machine so busy the job could not run) is ``grader-fault``, never
the student's.

``CGFS_SANDBOX=LEVEL`` forces a level; docs/sandbox.md has the threat model.

This module is the sandbox's door: :func:`run` and the names a caller needs.
Behind it, one concern per module of :mod:`cgfs.teaching.isolation`:
:mod:`.limits` (limits, results, errors), :mod:`.levels` (the levels in words),
:mod:`.probing` (which level works here), :mod:`.helper` (the child's first
program), :mod:`.mounts` (what the child sees), :mod:`.supervisor` (one child
run and judged) and :mod:`.cleanup` (what a job's uid left, removed).
"""

from __future__ import annotations

from .levels import LEVELS, confinement
from .limits import CAUSES, WALL_PER_CPU, Interrupted, Limits, SandboxError, SandboxLevelError, SandboxResult
from .mounts import View, interpreter_paths, linked_libraries, shared_libraries
from .probing import available, check, preflight, probe
from .supervisor import interrupt, interrupted, resume, run_level

__all__ = [
    "CAUSES", "LEVELS", "WALL_PER_CPU", "Interrupted", "Limits", "SandboxError", "SandboxLevelError", "SandboxResult",
    "View", "available", "check", "confinement", "interpreter_paths", "interrupt", "interrupted", "linked_libraries",
    "preflight", "probe", "resume", "run", "shared_libraries",
]  # fmt: skip


def run(
    argv: list[str],
    request: bytes,
    limits: Limits = Limits(),
    *,
    sandbox: str | None = None,
    view: View = View(),
) -> SandboxResult:
    """Run ``argv`` sandboxed with ``request`` on stdin; see the module docstring.

    ``sandbox`` picks a level (default: :func:`probe`).  ``view`` names what
    the child may read besides the interpreter (bubblewrap levels only).  At
    the ``+uid`` levels the job's uid is leased for the run
    (:mod:`cgfs.teaching.isolation.uid_leases`): runs may go on at once in any number of
    threads and processes of the machine.
    """
    if interrupted():
        raise Interrupted("the sandbox was interrupted; no new child is started")
    level = sandbox or probe()
    if level not in LEVELS:
        raise ValueError(f"unknown sandbox level {level!r}; the levels are {', '.join(LEVELS)}")
    return run_level(level, list(argv), request, limits, view=view)
