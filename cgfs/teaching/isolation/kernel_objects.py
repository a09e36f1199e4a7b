"""Kernel objects a job's uid may leave behind, removed after each job: System V IPC, message queues, keys.

Such objects outlive the process that made them, so one job could leave a
message for the next. The seccomp filter (:mod:`cgfs.teaching.isolation.seccomp`)
refuses every syscall that makes them, and bubblewrap gives each job an IPC
namespace of its own; this module is the clean-up for what neither covers (a
machine without the filter, a job without an IPC namespace). After a job of
uid ``U`` (as root):

- every System V shared memory segment, semaphore set and message queue
  whose owner or creator is ``U`` is removed (``IPC_RMID``), found in
  ``/proc/sysvipc``;
- every POSIX message queue of ``U`` in ``/dev/mqueue`` is unlinked;
- ``U``'s user and user-session keyrings are cleared (by a short process run
  as ``U``: a key's permissions bind root too), where :func:`purge` is asked
  to (only without the filter, since it costs a process start).
"""

from __future__ import annotations

import ctypes
import os
import subprocess

_IPC_RMID = 0
#: The /proc/sysvipc tables and their id columns; each kind is removed by its ``<kind>ctl``.
_TABLES = (("shm", "shmid"), ("sem", "semid"), ("msg", "msqid"))
_MQUEUE = "/dev/mqueue"
#: keyctl's syscall number per machine (asm-generic's 219 on the newer ones).
_KEYCTL = {"x86_64": 250, "aarch64": 219, "riscv64": 219, "loongarch64": 219, "ppc64le": 271, "ppc64": 271,
           "s390x": 280, "i686": 288, "armv7l": 311}  # fmt: skip
#: keyctl(KEYCTL_CLEAR, KEY_SPEC_USER_KEYRING), then the same for KEY_SPEC_USER_SESSION_KEYRING.
_CLEAR_KEYRINGS = (
    "import ctypes; libc = ctypes.CDLL(None)\n"
    "for ring in (-4, -5): libc.syscall(ctypes.c_long(%d), ctypes.c_long(7), ctypes.c_long(ring))"
)


def sysv_objects(uid: int) -> list[tuple[str, int]]:
    """The System V IPC objects ``uid`` owns or made: (kind, id)."""
    found = []
    for kind, column in _TABLES:
        try:
            with open(f"/proc/sysvipc/{kind}", encoding="ascii") as f:
                header, *rows = f.read().splitlines()
        except OSError:
            continue
        names = header.split()
        for row in rows:
            fields = dict(zip(names, row.split()))
            try:
                if uid in (int(fields["uid"]), int(fields["cuid"])):
                    found.append((kind, int(fields[column])))
            except (KeyError, ValueError):
                continue
    return found


def purge(uid: int, *, keyrings: bool = False, python: str = "/usr/bin/python3") -> int:
    """Remove what ``uid`` left in System V IPC and ``/dev/mqueue`` (and its keyrings if asked); how many objects.

    ``python`` clears the keyrings as ``uid``: an interpreter that uid can run (the children's).
    """
    libc = ctypes.CDLL(None, use_errno=True)
    removed = 0
    for kind, ident in sysv_objects(uid):
        if kind == "sem":
            done = libc.semctl(ctypes.c_int(ident), ctypes.c_int(0), ctypes.c_int(_IPC_RMID))
        else:
            done = getattr(libc, f"{kind}ctl")(ctypes.c_int(ident), ctypes.c_int(_IPC_RMID), None)
        removed += done == 0
    try:
        entries = list(os.scandir(_MQUEUE))
    except OSError:
        entries = []
    for entry in entries:
        try:
            if entry.stat(follow_symlinks=False).st_uid == uid:
                os.unlink(entry.path)
                removed += 1
        except OSError:
            continue
    number = _KEYCTL.get(os.uname().machine)
    if keyrings and number and os.geteuid() == 0:
        try:
            subprocess.run([python, "-I", "-S", "-c", _CLEAR_KEYRINGS % number], user=uid, group=uid, extra_groups=[],
                           env={}, cwd="/", capture_output=True, timeout=10, check=False)  # fmt: skip
        except (OSError, subprocess.TimeoutExpired):
            pass
    return removed
