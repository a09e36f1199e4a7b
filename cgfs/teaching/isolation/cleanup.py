"""Whatever a job's uid may leave behind, removed: its processes, files, cgroup and kernel objects.

After every job, and before a uid whose last grader died is used again
(:mod:`cgfs.teaching.isolation.uid_leases`): the uid's processes are killed
by a reaper that becomes that uid, its files in the world-writable folders
(found once per process by a bounded walk) are removed at the levels without
a mount namespace, and its System V IPC, message queues and keys are purged.
"""

from __future__ import annotations

import os
import shutil
import stat
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

from . import cgroups, child_runtime, kernel_objects, uid_leases
from .helper import processes_of, signal_filter
from .mounts import unmount

_REAP_WAIT_S = 2.0  # how long the processes of a killed uid are given to be reaped



# Folders walked for world-writable folders (the rlimits levels sweep those after each job), and
# the bounds of that walk: it runs once per process.
_SWEEP_ROOTS = ("/tmp", "/var", "/run", "/dev/shm", "/srv", "/home", "/opt", "/mnt", "/media", "/")  # likeliest first



_SWEEP_SKIP = ("/proc", "/sys", "/dev", "/usr", "/boot", "/snap", "/nix")



_SWEEP_MAX_ENTRIES = 400_000



_SWEEP_SECONDS = 5.0



def clear_uid(uid: int, level: str) -> None:
    """Everything a job of ``uid`` may have left when its grader died: processes, its cgroup, its files."""
    found = cgroups.support()
    if found is not None:
        cgroups.JobGroup(found, uid).end()
    kill_uid(uid)
    for workdir in Path(tempfile.gettempdir()).glob(f"cgfs-sandbox-{uid}-*"):  # the dead grader's, not removed
        unmount(str(workdir))
        shutil.rmtree(workdir, ignore_errors=True)
    if not level.startswith("bubblewrap"):
        remove_files_of(uid)
    purge_kernel_objects(uid, level)



def purge_kernel_objects(uid: int, level: str) -> None:
    """What a job of ``uid`` left in the kernel (:mod:`.kernel_objects`): System V IPC and message queues
    without bubblewrap's IPC namespace, keyrings (never in a namespace of their own here) without the filter."""
    keyrings = signal_filter() is None
    if keyrings or not level.startswith("bubblewrap"):
        kernel_objects.purge(uid, keyrings=keyrings, python=child_runtime.child_interpreter())



# Started as root, becomes the job's uid, and only then kill(-1): that reaches
# every process of that uid and nothing else.
_REAPER = r"""
import os, sys
uid = int(sys.argv[1])
if uid <= 0:
    sys.exit(3)
os.setgroups([]); os.setgid(uid); os.setuid(uid)
if os.getuid() != uid or os.geteuid() != uid:
    sys.exit(3)
for _ in range(1000):
    try:
        os.kill(-1, 9)
    except ProcessLookupError:
        break
"""



def kill_uid(uid: int) -> None:
    if uid <= 0:
        raise ValueError("refusing to kill every process of root")
    if not processes_of(uid):
        return  # the usual case: nothing left, no reaper to start
    subprocess.run(
        [sys.executable, "-I", "-S", "-c", _REAPER, str(uid)],
        env={}, cwd="/", stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, timeout=30,
    )
    # Killed processes count against the uid's RLIMIT_NPROC until init reaps them:
    # let the uid's next job start with its whole allowance.
    end = time.monotonic() + _REAP_WAIT_S
    while processes_of(uid) and time.monotonic() < end:
        time.sleep(0.01)



def remove_files_of(uid: int) -> None:
    """Remove what the job's uid left in world-writable folders (only the rlimits levels can leave anything).

    Without a mount namespace the job could write wherever any uid may: the
    world-writable folders.  Everything it made in one of them is owned by its
    uid (a folder it made holds the rest), so removing the top-level entries of
    those folders that the uid owns removes all it left, before the next job
    of that uid could read it.
    """
    for folder in world_writable_folders():
        try:
            entries = list(os.scandir(folder))
        except OSError:
            continue
        for entry in entries:
            try:
                if entry.stat(follow_symlinks=False).st_uid != uid:
                    continue
                if entry.is_dir(follow_symlinks=False):
                    shutil.rmtree(entry.path, ignore_errors=True)
                else:
                    os.unlink(entry.path)
            except OSError:
                pass



_writable: list[tuple[str, ...]] = []
_writable_lock = threading.Lock()



def world_writable_folders() -> tuple[str, ...]:
    """The folders a job's uid may write in, found once per process by a bounded walk.

    Every mounted file system but the kernel's (proc, sysfs, cgroup, ...) is
    walked, the likeliest places first, skipping the read-only system trees
    (``/usr``, ``/boot``), up to :data:`_SWEEP_MAX_ENTRIES` entries or
    :data:`_SWEEP_SECONDS`; ``/tmp``, ``/var/tmp`` and ``/dev/shm`` are always
    included.  The walk goes only where a job can (:func:`writable_below`).
    """
    with _writable_lock:
        if not _writable:
            found = {f for f in ("/tmp", "/var/tmp", "/dev/shm") if os.path.isdir(f)}
            tops = [t for t in dict.fromkeys(_mounted_folders() + _SWEEP_ROOTS)
                    if t not in _SWEEP_SKIP or t == "/dev/shm"]  # fmt: skip
            jobs = uid_leases.pool()
            found |= writable_below(tops, jobs, _SWEEP_MAX_ENTRIES, _SWEEP_SECONDS)
            _writable.append(tuple(sorted(found)))
        return _writable[0]



def writable_below(tops: list[str], uids: range, max_entries: int, seconds: float) -> set[str]:
    """The world-writable folders under ``tops`` that a process of one of ``uids`` can reach.

    Such a process has no groups but its own (a job's uid and gid are the
    same, and no account has them), so it enters a folder only where the
    folder lets others search it (``o+x``), or where it owns the folder or has
    its group: a folder below one it cannot enter is out of its reach whatever
    its mode, and is not walked.  Links are not followed; the trees of
    :data:`_SWEEP_SKIP` are left out; the walk stops after ``max_entries``
    entries or ``seconds``.
    """
    found: set[str] = set()
    end = time.monotonic() + seconds
    budget = max_entries
    walked: set[str] = set()
    for top in tops:
        pending = [top]
        try:
            info = os.lstat(top)
        except OSError:
            continue
        if not stat.S_ISDIR(info.st_mode):
            continue
        if info.st_mode & stat.S_IWOTH:
            found.add(top)
        while pending and budget > 0 and time.monotonic() < end:
            folder = pending.pop()
            if folder in walked:
                continue
            walked.add(folder)
            try:
                entries = list(os.scandir(folder))
            except OSError:
                continue
            budget -= len(entries)
            for entry in entries:
                try:
                    if not entry.is_dir(follow_symlinks=False) or entry.path in _SWEEP_SKIP:
                        continue
                    info = entry.stat(follow_symlinks=False)
                except OSError:
                    continue
                if not (info.st_mode & stat.S_IXOTH or info.st_uid in uids or info.st_gid in uids):
                    continue  # no job gets in, nor below
                if info.st_mode & stat.S_IWOTH:
                    found.add(entry.path)
                pending.append(entry.path)
    return found



_KERNEL_FILE_SYSTEMS = {"proc", "sysfs", "cgroup", "cgroup2", "devpts", "mqueue", "debugfs", "tracefs", "securityfs",
                        "pstore", "bpf", "configfs", "fusectl", "binfmt_misc", "hugetlbfs", "autofs", "nsfs"}



def _mounted_folders() -> tuple[str, ...]:
    try:
        with open("/proc/self/mounts", encoding="utf-8", errors="replace") as f:
            rows = [line.split() for line in f]
    except OSError:
        return ()
    return tuple(r[1] for r in rows if len(r) > 2 and r[1] != "/" and r[2] not in _KERNEL_FILE_SYSTEMS
                 and not r[1].startswith(_SWEEP_SKIP))
