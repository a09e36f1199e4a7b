"""Job uids leased machine-wide: one job at a time under each uid of the pool, whoever runs it.

At the ``+uid`` sandbox levels every child runs under a uid of its own, and
what is counted or killed per uid (``RLIMIT_NPROC``, the reaper's
``kill(-1)``, the sweep of the files a uid left) is only safe while nothing
else runs under that uid.  Two graders, a grader and the test suite, or a
grader and the autograder may share one machine, so a uid is not a job
slot's by arithmetic: before a job runs under a uid, its grader takes an
exclusive ``flock`` on that uid's lock file in a root-only folder
(:func:`lock_folder`).  The lock goes when the job is done, or with the
grader's process: the kernel drops it when a grader is killed, even with
SIGKILL.

The pool is ``CGFS_SANDBOX_UID_BASE`` (default 64000) and the
:data:`POOL_SIZE` uids above it.  Uids are handed out in turn, machine-wide
(a counter in the lock folder, under a lock of its own), so the next job
never gets the uid the last job had.

While a job runs, a marker ``running/uid-N`` in the lock folder says so (and
names the job's sandbox level); the job's clean-up removes it.  A marker
whose lock nobody holds is a job whose grader died: :func:`orphans` hands
such uids out, locked, so that the next job to start anywhere on the machine
first clears what they left (processes, cgroup, files).
"""

from __future__ import annotations

import errno
import fcntl
import os
import stat
import threading
from dataclasses import dataclass

from ...errors import CgfsError

POOL_SIZE = 1000
"""How many uids the pool holds, from the base up."""

_COUNTER = "next-uid"
_RUNNING = "running"  # the lock folder's folder of markers, one per job whose clean-up is not done


class LeaseError(CgfsError):
    """The uid pool or its lock folder is set up wrong (a bad base, a folder not root's own or not private)."""

    exit_code = 2  # the machine's configuration, given by the user


def uid_base() -> int:
    """The pool's first uid: ``$CGFS_SANDBOX_UID_BASE``, default 64000 (read on every call)."""
    text = os.environ.get("CGFS_SANDBOX_UID_BASE", "64000")
    try:
        base = int(text)
    except ValueError:
        raise LeaseError(f"CGFS_SANDBOX_UID_BASE={text}: not a whole number") from None
    if not 1 <= base <= 2**31 - POOL_SIZE:
        raise LeaseError(f"CGFS_SANDBOX_UID_BASE={text}: must be from 1 to {2**31 - POOL_SIZE}")
    return base


def pool() -> range:
    """Every uid a job may be given."""
    base = uid_base()
    return range(base, base + POOL_SIZE)


def lock_folder() -> str:
    """The root-only folder of the uids' lock files, made if missing: ``$CGFS_SANDBOX_LOCKS``, else
    ``/run/cgfs-sandbox`` (or ``/var/lock/cgfs-sandbox`` where ``/run`` is missing).

    It must be a real folder (not a link), owned by this process's user and
    closed to every other (mode 0700): a job's uid could otherwise take or
    forge leases.  Anything else is refused with the reason.
    """
    folder = os.environ.get("CGFS_SANDBOX_LOCKS") or (
        "/run/cgfs-sandbox" if os.path.isdir("/run") else "/var/lock/cgfs-sandbox"
    )
    try:
        os.mkdir(folder, 0o700)
    except FileExistsError:
        pass
    except OSError as e:
        raise LeaseError(f"{folder}: cannot make the sandbox's lock folder: {e.strerror}") from None
    info = os.lstat(folder)
    if not stat.S_ISDIR(info.st_mode):
        raise LeaseError(f"{folder}: the sandbox's lock folder is not a folder (a link?); remove it")
    if info.st_uid != os.geteuid() or info.st_mode & 0o077:
        raise LeaseError(
            f"{folder}: the sandbox's lock folder must be owned by uid {os.geteuid()} with mode 0700 "
            f"(it is uid {info.st_uid}, mode {stat.S_IMODE(info.st_mode):04o}); remove it or fix it"
        )
    try:
        os.mkdir(os.path.join(folder, _RUNNING), 0o700)
    except FileExistsError:
        pass
    return folder


@dataclass
class Lease:
    """The exclusive right to run one job under ``uid``, until :meth:`release`."""

    uid: int
    left: str | None  #: the level of a job of this uid whose grader died before its clean-up (clear it first)
    _fd: int
    _marker: str = ""

    def start(self, level: str) -> None:
        """Mark the uid as running a job at ``level`` until :meth:`clean`."""
        fd = os.open(self._marker, os.O_WRONLY | os.O_CREAT | os.O_TRUNC | os.O_NOFOLLOW | os.O_CLOEXEC, 0o600)
        try:
            os.write(fd, level.encode())
        finally:
            os.close(fd)

    def clean(self) -> None:
        """Record that everything this uid's job left is gone."""
        try:
            os.unlink(self._marker)
        except FileNotFoundError:
            pass
        self.left = None

    def release(self) -> None:
        """Give the uid back (still marked as running a job unless :meth:`clean` was called)."""
        if self._fd >= 0:
            fd, self._fd = self._fd, -1
            os.close(fd)  # closing the only descriptor of the open file drops its flock

    def __enter__(self) -> Lease:
        return self

    def __exit__(self, *exc) -> None:
        self.release()


_turn_lock = threading.Lock()


def acquire(wait: threading.Event | None = None) -> Lease:
    """Lease the next free uid of the pool, machine-wide; waits while every uid is taken.

    ``wait``: an event that ends the wait (with :class:`InterruptedError`)
    when set, such as a batch's stop.
    """
    folder = lock_folder()
    uids = pool()
    with _turn_lock:  # threads of this process take turns on the counter too
        start = _next_turn(folder, len(uids))
    pause = threading.Event() if wait is None else wait
    delay = 0.005
    while True:
        for k in range(len(uids)):
            index = (start + k) % len(uids)
            lease = _try(folder, uids[index])
            if lease is not None:
                return lease
        # every uid of the pool runs a job now (a thousand at once): wait for one to end
        if pause.wait(delay):
            raise InterruptedError("stopped while waiting for a free sandbox uid")
        delay = min(0.2, delay * 2)


def orphans() -> list[Lease]:
    """Leases of the uids whose job's grader died before its clean-up (marked, and nobody holds their lock).

    Each comes locked, with the level its job ran at in ``left``: clear what
    it left, :meth:`Lease.clean` and :meth:`Lease.release` it.
    """
    folder = lock_folder()
    found = []
    for entry in os.scandir(os.path.join(folder, _RUNNING)):
        name = entry.name
        if not (name.startswith("uid-") and name[4:].isdigit()):
            continue
        lease = _try(folder, int(name[4:]))  # held: that job is running now
        if lease is not None:
            if lease.left is None:  # cleaned between the listing and the lock
                lease.release()
            else:
                found.append(lease)
    return found


def _try(folder: str, uid: int) -> Lease | None:
    path = os.path.join(folder, f"uid-{uid}.lock")
    fd = os.open(path, os.O_RDWR | os.O_CREAT | os.O_NOFOLLOW | os.O_CLOEXEC, 0o600)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError as e:
        os.close(fd)
        if e.errno in (errno.EWOULDBLOCK, errno.EAGAIN):
            return None
        raise
    marker = os.path.join(folder, _RUNNING, f"uid-{uid}")
    try:
        with open(marker, "rb") as f:
            left = f.read(64).decode(errors="replace") or "unknown"
    except FileNotFoundError:
        left = None
    except BaseException:
        os.close(fd)
        raise
    return Lease(uid, left, fd, marker)


def _state(fd: int, word: bytes) -> None:
    os.pwrite(fd, word, 0)
    os.ftruncate(fd, len(word))


def _next_turn(folder: str, size: int) -> int:
    """The index to start looking from, advanced by one for every lease taken on the machine."""
    fd = os.open(os.path.join(folder, _COUNTER), os.O_RDWR | os.O_CREAT | os.O_NOFOLLOW | os.O_CLOEXEC, 0o600)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX)  # held for a read and a write: microseconds
        try:
            turn = int(os.pread(fd, 32, 0) or b"0") % size
        except ValueError:
            turn = 0
        _state(fd, b"%d\n" % ((turn + 1) % size))
        return turn
    finally:
        os.close(fd)


__all__ = ["Lease", "LeaseError", "POOL_SIZE", "acquire", "lock_folder", "orphans", "pool", "uid_base"]
