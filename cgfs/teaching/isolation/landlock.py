"""Landlock: the files a job may open where it has no mount namespace of its own (the ``rlimits`` levels).

Without bubblewrap a job sees the host's file system, and its uid may read
whatever the host leaves world-readable: a virtual environment with the
listings, an export folder of classmates' files, the grader's outputs, and
``/proc``. Landlock (Linux 5.13 and later, unprivileged, available in most
containers) lets the sandbox's helper process restrict itself, and so every
process the job starts, to an allow-list before the student's code runs:

- read (and run) the interpreter, its standard library, the shared libraries
  these and numpy load (found once, as ``ldd`` finds them), and the folders
  the caller names (:class:`cgfs.teaching.isolation.sandbox.View`: the staged runtime
  and numpy);
- read and write its own work folder, and ``/dev/null``;
- nothing else: no ``/tmp`` or ``/dev/shm`` of the host, no ``/proc``, no
  other job's folder, no home folder.

Where the kernel's Landlock knows them (ABI 6), the job may also neither
connect to abstract UNIX sockets nor signal processes outside its own
domain. :func:`abi` says what this kernel has; ``CGFS_SANDBOX_LANDLOCK=off``
turns it off (``confinement`` then says so). The rules are computed here and
installed by the helper (:data:`cgfs.teaching.isolation.helper._HELPER`) with the
three ``landlock_*`` syscalls, after ``no_new_privs`` and before the
seccomp filter.
"""

from __future__ import annotations

import ctypes
import functools
import os
import stat
from collections.abc import Sequence

#: Syscall numbers, the same on every architecture (they were added to all at once).
CREATE_RULESET, ADD_RULE, RESTRICT_SELF = 444, 445, 446
_CREATE_RULESET_VERSION = 1

# Access rights (include/uapi/linux/landlock.h), with the ABI that introduced each.
EXECUTE, WRITE_FILE, READ_FILE, READ_DIR = 1 << 0, 1 << 1, 1 << 2, 1 << 3
TRUNCATE, IOCTL_DEV = 1 << 14, 1 << 15
_RIGHTS_BY_ABI = {1: (1 << 13) - 1, 2: (1 << 14) - 1, 3: (1 << 15) - 1, 4: (1 << 15) - 1}  # ABI 5 on: (1 << 16) - 1
#: The rights that apply to a file (the others concern folders: listing, making and removing entries).
_FILE_RIGHTS = EXECUTE | WRITE_FILE | READ_FILE | TRUNCATE | IOCTL_DEV
SCOPE_ABSTRACT_UNIX_SOCKET, SCOPE_SIGNAL = 1 << 0, 1 << 1

#: Devices a job may use: read and write /dev/null; read the random sources and zeros.
DEVICES = (("/dev/null", WRITE_FILE | READ_FILE | TRUNCATE | IOCTL_DEV), ("/dev/urandom", READ_FILE),
           ("/dev/random", READ_FILE), ("/dev/zero", READ_FILE))  # fmt: skip


@functools.cache
def abi() -> int:
    """The kernel's Landlock ABI version; 0 where there is none (or ``CGFS_SANDBOX_LANDLOCK=off``)."""
    if os.environ.get("CGFS_SANDBOX_LANDLOCK", "").strip().lower() in ("off", "0", "no", "false"):
        return 0
    try:
        libc = ctypes.CDLL(None, use_errno=True)
        version = libc.syscall(ctypes.c_long(CREATE_RULESET), None, ctypes.c_size_t(0),
                               ctypes.c_uint32(_CREATE_RULESET_VERSION))  # fmt: skip
    except (OSError, AttributeError):
        return 0
    return max(0, int(version))


def handled(version: int) -> int:
    """Every file-system right that ABI ``version`` knows: each is refused unless a rule grants it."""
    return _RIGHTS_BY_ABI.get(version, (1 << 16) - 1) if version >= 1 else 0


def rules(read: Sequence[str], write: Sequence[str], listed: Sequence[str] = (),
          version: int | None = None) -> dict | None:  # fmt: skip
    """The helper's Landlock configuration for a job: ``read`` paths read-only, ``write`` folders read-write.

    ``listed`` folders (and those beneath) may be listed, their files not read
    unless ``read`` grants them.
    None where the kernel has no Landlock.  Paths that do not exist are left
    out; a file gets only the rights that apply to files.
    """
    version = abi() if version is None else version
    if version < 1:
        return None
    every = handled(version)
    readable = EXECUTE | READ_FILE | READ_DIR
    table: dict[str, int] = {}
    for paths, rights in ((read, readable), (write, every), (listed, READ_DIR)):
        for path in paths:
            try:
                mode = os.stat(path).st_mode
            except OSError:
                continue
            allowed = rights & every & (_FILE_RIGHTS if not stat.S_ISDIR(mode) else ~0)
            table[path] = table.get(path, 0) | allowed
    for path, rights in DEVICES:
        if os.path.exists(path):
            table[path] = table.get(path, 0) | (rights & every)
    scoped = SCOPE_ABSTRACT_UNIX_SOCKET | SCOPE_SIGNAL if version >= 6 else 0
    return {"handled": every, "scoped": scoped, "rules": sorted(table.items())}


def describe(version: int | None = None) -> str:
    """What Landlock holds a job to, in words (for :func:`cgfs.teaching.isolation.sandbox.confinement`)."""
    version = abi() if version is None else version
    if version < 1:
        return ""
    scoped = ", no signal or abstract socket outside the job" if version >= 6 else ""
    return f"Landlock ABI {version} (files: the allow-list read-only, its work folder{scoped})"
