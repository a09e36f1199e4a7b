"""Running one child: planned, started, its pipes pumped, stopped at its limits, and its end judged.

:func:`run_level` leases the job's uid (at the ``+uid`` levels), gives it a
work folder and a cgroup where the machine has one, starts the helper's
command, and pumps stdin, stdout, stderr and the reply and set-up pipes with
one selector until the child exits or a limit runs out.  Why it ended is
judged from evidence the grader saw (:class:`_Ending`), never from what the
child said.  :func:`interrupt` stops every child of this process at once.
"""

from __future__ import annotations

import os
import pwd
import shutil
import signal
import subprocess
import tempfile
import threading
import time
from dataclasses import dataclass

from ...safetext import visible
from . import cgroups, landlock, uid_leases
from .cleanup import clear_uid, kill_uid, purge_kernel_objects, remove_files_of
from .helper import environment, helper_argv, interpreter, netns_works, nproc, rlimits, signal_filter
from .levels import confinement
from .limits import CAUSES, Interrupted, Limits, SandboxError, SandboxResult
from .mounts import View, bwrap_path, bwrap_view, mount_tmpfs, readable, unmount
from .streams import Streams

_DRAIN_GRACE_S = 0.2  # how long pipes still held open are read once the child has gone


#: A child past its wall-clock deadline that spent at least this share of it waiting for a core (and more
#: of the time it was not running waiting than sleeping) was starved by a busy machine: the grader's fault.
#: One that slept or blocked, or ran at full speed, reached its own limit.
_STARVED_SHARE = 0.25


_live: dict[int, subprocess.Popen] = {}  # pid -> children running now (each leads its own session)


_live_lock = threading.RLock()  # re-entrant: interrupt() may run in a signal handler of a thread holding it


_interrupted = threading.Event()


def interrupt() -> None:
    """Kill every child running now (their whole process groups) and start no new one.

    Every :func:`run` then raises :class:`Interrupted`, including the ones
    whose child was killed, so no half-run result is ever returned.  Safe to
    call from a signal handler.  :func:`resume` allows runs again.
    """
    _interrupted.set()
    with _live_lock:
        running = list(_live.values())
    for proc in running:
        try:
            os.killpg(proc.pid, signal.SIGKILL)  # for bubblewrap this ends its pid namespace too
        except (ProcessLookupError, PermissionError):
            pass


def interrupted() -> bool:
    """Whether :func:`interrupt` was called (and not :func:`resume` since): work that can wait should stop."""
    return _interrupted.is_set()


def resume() -> None:
    """Allow runs again after :func:`interrupt`."""
    _interrupted.clear()


def run_level(level: str, argv: list[str], request: bytes, limits: Limits, *, view: View) -> SandboxResult:
    if not argv:
        raise ValueError("argv is empty")
    lease = None
    if level.endswith("+uid"):
        for orphan in uid_leases.orphans():  # jobs whose grader died (anywhere on the machine): cleared first
            with orphan:
                clear_uid(orphan.uid, orphan.left)
                orphan.clean()
        try:
            lease = uid_leases.acquire(_interrupted)
        except InterruptedError:
            raise Interrupted("the sandbox was interrupted while waiting for a uid") from None
    try:
        uid = None if lease is None else lease.uid
        if uid is not None:
            _check_unused(uid)
            if lease.left is not None:  # its last job's grader died during it: what that job left goes first
                clear_uid(uid, lease.left)
            lease.start(level)
        result = _run_in_workdir(level, argv, request, limits, uid, view)
        if lease is not None:
            lease.clean()
        return result
    finally:
        if lease is not None:
            lease.release()


@dataclass
class _Plan:
    command: list[str]
    uid: int | None  # the job's own (leased) uid, when it has one
    workdir: str
    label: str
    group: cgroups.JobGroup | None = None  # the job's cgroup, where the machine gives one
    confinement: str = ""


def _plan(level: str, argv: list[str], workdir: str, fds: tuple[int, int], limits: Limits, uid: int | None,
          view: View) -> _Plan:  # fmt: skip
    root = os.geteuid() == 0
    reply_fd, started_fd = fds
    bubblewrap = level.startswith("bubblewrap")
    netns = not bubblewrap and root and netns_works()  # bubblewrap makes its own
    config = {
        "rlimits": rlimits(limits, nproc(limits, uid), counted=uid is not None and cgroups.support() is not None),
        "uid": uid,
        "cwd": workdir,
        "netns": netns,
        "parent": 0 if bubblewrap else os.getpid(),  # bubblewrap's --die-with-parent does it there
        # without a mount namespace the job's temporary files go to its workdir
        "env": environment(workdir, reply_fd, "/tmp" if bubblewrap else workdir),
        # the helper is an isolated interpreter without site packages already: such a child runs in it
        "inline": argv[1:4] == ["-I", "-S", "-c"] and len(argv) > 4 and os.path.realpath(argv[0]) == interpreter(),
        "started": started_fd,
        "seccomp": signal_filter(),
        "landlock": None,
    }
    program = shutil.which(argv[0]) or argv[0]
    if not bubblewrap:  # no mount namespace: Landlock holds it to the allow-list, where the kernel has it
        read, listed = readable(program, view, config["inline"])
        config["landlock"] = landlock.rules(read, [workdir], listed)
    helper = helper_argv(config, [program, *argv[1:]])
    if not bubblewrap:
        label = level + ("+netns" if netns else "") + ("+landlock" if config["landlock"] else "")
        return _Plan(helper, uid, workdir, label)
    bwrap = [bwrap_path(), "--die-with-parent", "--new-session"]
    if root:  # no user namespace: every capability dropped but the helper's switch to the job's uid
        bwrap += ["--unshare-ipc", "--unshare-pid", "--unshare-net", "--unshare-uts", "--unshare-cgroup-try"]
        bwrap += ["--cap-drop", "ALL"]
        if uid is not None:
            bwrap += ["--cap-add", "CAP_SETUID", "--cap-add", "CAP_SETGID"]
    else:
        bwrap += ["--unshare-all"]
    bwrap += bwrap_view(view, workdir, limits)
    return _Plan([*bwrap, "--", *helper], uid, workdir, level)


def _check_unused(uid: int) -> None:
    """A job's uid must belong to no account: all its processes are killed after each job."""
    try:
        owner = pwd.getpwuid(uid).pw_name
    except KeyError:
        return
    raise SandboxError(f"uid {uid} of the sandbox's pool belongs to the account '{owner}'; "
                       f"set CGFS_SANDBOX_UID_BASE to the first of {uid_leases.POOL_SIZE} free uids")


def _run_in_workdir(level, argv, request, limits, uid, view) -> SandboxResult:
    workdir = tempfile.mkdtemp(prefix="cgfs-sandbox-own-" if uid is None else f"cgfs-sandbox-{uid}-")
    read_fd, write_fd = os.pipe()
    started_r, started_w = os.pipe()
    # file objects close their descriptor once only: a number closed twice could be another thread's by then
    reply_r, reply_w = open(read_fd, "rb", buffering=0), open(write_fd, "wb", buffering=0)
    setup_r, setup_w = open(started_r, "rb", buffering=0), open(started_w, "wb", buffering=0)
    plan = None
    try:
        plan = _plan(level, argv, workdir, (write_fd, started_w), limits, uid, view)
        plan.confinement = confinement(level)
        if uid is not None:
            os.chown(workdir, uid, uid)
            if not level.startswith("bubblewrap") and mount_tmpfs(workdir, uid, limits.file_bytes):
                plan.confinement += f"; its work folder a tmpfs of {limits.file_bytes / 1e6:g} MB"
            found = cgroups.support()
            if found is not None:
                plan.group = cgroups.JobGroup(found, uid).make(max_processes=limits.max_processes,
                                                               memory_bytes=int(limits.memory_mb * 1024 * 1024))
                plan.command = plan.group.join_command(plan.command)
        os.chmod(workdir, 0o700)
        return _supervise(plan, request, limits, (reply_r, reply_w), (setup_r, setup_w))
    finally:
        for pipe in (reply_r, reply_w, setup_r, setup_w):
            pipe.close()
        if plan is not None and plan.group is not None:
            plan.group.end()
        unmount(workdir)
        shutil.rmtree(workdir, ignore_errors=True)


def _supervise(plan: _Plan, request: bytes, limits: Limits, reply, setup) -> SandboxResult:
    reply_r, reply_w = reply
    setup_r, setup_w = setup
    start = time.monotonic()
    proc = subprocess.Popen(
        plan.command,
        stdin=subprocess.PIPE,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        pass_fds=(reply_w.fileno(), setup_w.fileno()),
        close_fds=True,
        start_new_session=True,
        env={},
        cwd="/",
    )
    reply_w.close()  # the child holds the only write ends now
    setup_w.close()
    with _live_lock:
        _live[proc.pid] = proc
    if _interrupted.is_set():
        interrupt()
    streams = Streams(proc, request, reply_r.fileno(), setup_r.fileno(), limits, plan.group)
    deadline = start + limits.timeout_s
    stopped = None  # why this process killed the child: "wall" or "cpu"
    exited = None
    ended = False
    cpu = waited = None
    try:
        exited = streams.pump(deadline)
        if exited is None:
            stopped = streams.stopped or "wall"
            cpu, waited = _usage(plan)  # before the kill: what the job did until its deadline
        else:
            cpu, waited = _usage(plan)
            _end_tree(proc, plan)  # whatever it left behind (daemons) goes with it
            ended = True
            streams.pump(min(deadline, time.monotonic() + _DRAIN_GRACE_S), until_closed=True)
    finally:
        if exited is None:  # a limit ran out (or the grader was interrupted)
            try:
                os.kill(proc.pid, signal.SIGKILL)  # for bubblewrap this ends the pid namespace
            except ProcessLookupError:
                pass
            exited = _wait(proc)
        if not ended:
            _end_tree(proc, plan)
        streams.close()
        with _live_lock:
            _live.pop(proc.pid, None)
        if plan.uid is not None and not plan.label.startswith("bubblewrap"):
            remove_files_of(plan.uid)  # bubblewrap's /tmp was private, and nothing else was writable
        if plan.uid is not None:
            purge_kernel_objects(plan.uid, plan.label)
    if _interrupted.is_set():
        raise Interrupted("the sandbox was interrupted while this child ran")
    seconds = time.monotonic() - start
    status_word, rusage = exited
    returncode = _returncode(status_word, plan.label)
    if cpu is None:
        cpu = rusage.ru_utime + rusage.ru_stime
    ending = _Ending(stopped, returncode, bytes(streams.setup), cpu, waited, seconds, rusage.ru_maxrss * 1024,
                     plan.group.oom_kills() if plan.group else 0)  # fmt: skip
    cause, why = ending.cause(limits)
    if cause == "setup" and streams.stderr.strip():
        last = bytes(streams.stderr).decode(errors="replace").strip().splitlines()[-1]
        why += " (" + visible(last, 300, newlines=False) + ")"
    status = CAUSES[cause] if cause != "exit" else ("ok" if returncode == 0 else "error")
    return SandboxResult(
        status=status,
        returncode=returncode,
        reply=bytes(streams.reply),
        reply_times=tuple(streams.reply_times),
        stdout=_text(streams.stdout, streams.stdout_total, limits.output_bytes),
        stderr=_text(streams.stderr, streams.stderr_total, limits.output_bytes),
        seconds=seconds,
        sandbox=plan.label,
        cause=cause,
        cpu_seconds=cpu,
        why=why,
        confinement=plan.confinement,
    )


def _usage(plan: _Plan) -> tuple[float | None, float | None]:
    """The job's CPU seconds and its seconds waiting for a core, from its cgroup (None, None without one)."""
    if plan.group is None:
        return None, None
    return plan.group.cpu_seconds(), plan.group.waited_seconds()


#: Signals the kernel raises on a process's own account: a fault in native code, an abort, a bad
#: instruction, a closed pipe, a file-size limit, its own timers.  Under the seccomp filter a job can send
#: no signal, so every other signal came from outside it.
_OWN_SIGNALS = {signal.SIGSEGV, signal.SIGABRT, signal.SIGFPE, signal.SIGBUS, signal.SIGILL, signal.SIGSYS,
                signal.SIGTRAP, signal.SIGPIPE, signal.SIGXFSZ, signal.SIGALRM, signal.SIGPROF,
                signal.SIGVTALRM}  # fmt: skip


@dataclass(frozen=True)
class _Ending:
    """What the grader saw of a child's end: the evidence :meth:`cause` is judged from."""

    stopped: str | None  # "wall" or "cpu" when this process killed it at that limit
    returncode: int
    setup: bytes  # what the helper wrote on its set-up pipe: "ok" before the student's program ran, or why not
    cpu: float
    waited: float | None  # seconds ready to run but waiting for a core (cgroup pressure), if known
    seconds: float
    max_rss: int
    oom_kills: int

    @property
    def started(self) -> bool:
        return self.setup == b"ok"

    def cause(self, limits: Limits) -> tuple[str, str]:
        """``(cause, why)``: a key of :data:`CAUSES`, and for the grader's own failures the reason in words.

        Nothing the child wrote counts: not its output, and not an exit
        status it chose (a child that catches ``MemoryError`` and exits says
        nothing about memory that the grader can believe).
        """
        code = self.returncode
        if self.stopped == "cpu":
            return "cpu", ""
        if self.stopped == "wall":
            idle = max(0.0, self.seconds - self.cpu)
            if self.waited is not None and self.waited >= max(_STARVED_SHARE * self.seconds, 0.5 * idle):
                return "busy", (f"the machine was too busy: in {self.seconds:.0f} s of wall clock the job ran "
                                f"{self.cpu:.1f} s and waited {self.waited:.1f} s for a core")  # fmt: skip
            return "wall", ""
        if not self.started:
            if code < 0:  # killed before the student's code ran: it cannot have been the student's doing
                return "outside", _killed_from_outside(code)
            text = self.setup.decode(errors="replace").strip().removeprefix("ok").removeprefix("failed: ")
            return "setup", "the sandbox could not start the job: " + (text or f"its set-up ended (exit {code})")
        if code == -signal.SIGXCPU or (code == -signal.SIGKILL and self.cpu >= limits.cpu_s):
            return "cpu", ""
        if code >= 0:
            return "exit", ""
        if self.oom_kills or (code == -signal.SIGKILL and self.max_rss >= 0.8 * limits.memory_mb * 1024 * 1024):
            return "memory", ""  # the kernel's OOM killer
        if -code in _OWN_SIGNALS:
            return "crash", ""
        return "outside", _killed_from_outside(code)


def _killed_from_outside(code: int) -> str:
    name = signal.Signals(-code).name if -code in signal.Signals._value2member_map_ else f"signal {-code}"
    return (f"the job was killed by {name}, which the grader did not send (another user, an operator or the "
            "machine's OOM killer), before it reached a limit")


def _end_tree(proc: subprocess.Popen, plan: _Plan) -> None:
    """Kill every process the child left behind, once it has been reaped (its cgroup, its session, its uid)."""
    if plan.group is not None:
        plan.group.end()  # every process of the job, and only those
        return
    try:
        os.killpg(proc.pid, signal.SIGKILL)
    except (ProcessLookupError, PermissionError):
        pass
    if plan.uid is not None and not plan.label.startswith("bubblewrap"):
        kill_uid(plan.uid)  # under bubblewrap the pid namespace took them all


def _wait(proc: subprocess.Popen):
    _, status_word, rusage = os.wait4(proc.pid, 0)
    proc.returncode = os.waitstatus_to_exitcode(status_word)
    return status_word, rusage


def _returncode(status_word: int, label: str) -> int:
    code = os.waitstatus_to_exitcode(status_word)
    # bubblewrap reports a command killed by signal N as exit status 128 + N
    if label.startswith("bubblewrap") and 128 < code < 128 + signal.NSIG:
        return -(code - 128)
    return code


def _text(data: bytearray, total: int, cap: int) -> str:
    if total <= cap:
        return data.decode(errors="replace")
    note = f"\n[output truncated: {total} bytes, the first {cap} kept]\n"
    return data[: max(0, cap - len(note))].decode(errors="replace") + note
