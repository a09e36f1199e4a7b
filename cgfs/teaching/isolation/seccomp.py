"""The seccomp filter every sandboxed job runs under: it may send no signal, and keep nothing for the next.

A job's end is judged from evidence (:mod:`cgfs.teaching.isolation.sandbox`): a
SIGKILL or SIGTERM that the grader did not send and no limit explains is
the grading machine's fault, run again, never the student's.  That holds
only if the job cannot send such a signal to itself, so the filter refuses
(``EPERM``) every syscall that sends a signal (``kill``, ``tkill``,
``tgkill``, ``rt_sigqueueinfo``, ``rt_tgsigqueueinfo``,
``pidfd_send_signal``) unless the signal is 0, the existence check.  The
kernel still delivers the signals it raises on the process's own account
(a fault, a timer, a resource limit), and a job's own ``os.abort()``
becomes a crash by fault.  Syscalls of another ABI (32-bit calls on a
64-bit kernel) are refused whole, so the filter cannot be stepped around.

It also refuses, as Docker's default profile does, what a student's Python
has no use for and what could carry something from one job to the next or
reach outside the job (:data:`DENIED`): the kernel keyring, System V IPC and
POSIX message queues (objects that outlive the process), ``ptrace`` and
cross-process memory access, ``bpf``, ``perf_event_open``,
``userfaultfd``, ``io_uring``, mounts and namespaces, and the page-cache
probes ``mincore``, ``cachestat``, ``fadvise64``, ``readahead`` and
``preadv2``/``pwritev2`` (whose ``RWF_NOWAIT`` tells a cached page from one
that is not).

The filter is a classic BPF program, built here as bytes and installed by
the sandbox's helper process with ``prctl(PR_SET_SECCOMP)`` after it drops
to the job's uid and sets ``no_new_privs``, just before the student's code
runs; every process the job starts inherits it.
"""

from __future__ import annotations

import platform
import struct

# struct seccomp_data: int nr; u32 arch; u64 instruction_pointer; u64 args[6]
_NR, _ARCH, _ARGS = 0, 4, 16
_LD_W_ABS = 0x20  # BPF_LD | BPF_W | BPF_ABS
_JEQ_K = 0x15  # BPF_JMP | BPF_JEQ | BPF_K
_JGE_K = 0x35  # BPF_JMP | BPF_JGE | BPF_K
_RET_K = 0x06  # BPF_RET | BPF_K
_ALLOW = 0x7FFF0000  # SECCOMP_RET_ALLOW
_EPERM = 0x00050000 | 1  # SECCOMP_RET_ERRNO | EPERM

#: The syscalls refused whole, by name (the numbers per machine are in _TABLES).
DENIED = (
    "add_key", "request_key", "keyctl",  # the kernel keyring: keys outlive the process
    "shmget", "shmat", "shmctl", "shmdt", "semget", "semop", "semctl", "semtimedop",  # System V IPC
    "msgget", "msgsnd", "msgrcv", "msgctl",
    "mq_open", "mq_unlink", "mq_timedsend", "mq_timedreceive", "mq_notify", "mq_getsetattr",
    "ptrace", "process_vm_readv", "process_vm_writev",  # other processes' memory
    "bpf", "perf_event_open", "userfaultfd", "io_uring_setup", "io_uring_enter", "io_uring_register",
    "mount", "umount2", "pivot_root", "unshare", "setns", "open_tree", "move_mount", "fsopen", "fsconfig",
    "fsmount", "fspick", "mount_setattr",
    "mincore", "cachestat", "fadvise64", "readahead", "preadv2", "pwritev2",  # page-cache probes
)  # fmt: skip

#: Numbers shared by both machines' tables (the syscalls added to every architecture at once).
_GENERIC = {"io_uring_setup": 425, "io_uring_enter": 426, "io_uring_register": 427, "open_tree": 428,
            "move_mount": 429, "fsopen": 430, "fsconfig": 431, "fsmount": 432, "fspick": 433,
            "mount_setattr": 442, "cachestat": 451}  # fmt: skip
_X86_64 = {"add_key": 248, "request_key": 249, "keyctl": 250, "shmget": 29, "shmat": 30, "shmctl": 31,
           "shmdt": 67, "semget": 64, "semop": 65, "semctl": 66, "semtimedop": 220, "msgget": 68, "msgsnd": 69,
           "msgrcv": 70, "msgctl": 71, "mq_open": 240, "mq_unlink": 241, "mq_timedsend": 242,
           "mq_timedreceive": 243, "mq_notify": 244, "mq_getsetattr": 245, "ptrace": 101,
           "process_vm_readv": 310, "process_vm_writev": 311, "bpf": 321, "perf_event_open": 298,
           "userfaultfd": 323, "mount": 165, "umount2": 166, "pivot_root": 155, "unshare": 272, "setns": 308,
           "mincore": 27, "fadvise64": 221, "readahead": 187, "preadv2": 327, "pwritev2": 328}  # fmt: skip
_AARCH64 = {"add_key": 217, "request_key": 218, "keyctl": 219, "shmget": 194, "shmctl": 195, "shmat": 196,
            "shmdt": 197, "semget": 190, "semctl": 191, "semtimedop": 192, "semop": 193, "msgget": 186,
            "msgctl": 187, "msgrcv": 188, "msgsnd": 189, "mq_open": 180, "mq_unlink": 181, "mq_timedsend": 182,
            "mq_timedreceive": 183, "mq_notify": 184, "mq_getsetattr": 185, "ptrace": 117,
            "process_vm_readv": 270, "process_vm_writev": 271, "bpf": 280, "perf_event_open": 241,
            "userfaultfd": 282, "mount": 40, "umount2": 39, "pivot_root": 41, "unshare": 97, "setns": 268,
            "mincore": 232, "fadvise64": 223, "readahead": 213, "preadv2": 286, "pwritev2": 287}  # fmt: skip

#: Per machine: the audit arch, the first number of a foreign ABI (x32), the signal-sending syscalls
#: with the index of their signal argument, and the numbers of DENIED.
_TABLES = {
    "x86_64": (0xC000003E, 0x40000000, {62: 1, 200: 1, 129: 1, 424: 1, 234: 2, 297: 2}, {**_X86_64, **_GENERIC}),
    "aarch64": (0xC00000B7, None, {129: 1, 130: 1, 138: 1, 424: 1, 131: 2, 240: 2}, {**_AARCH64, **_GENERIC}),
}


def signal_filter(machine: str | None = None) -> bytes | None:
    """The filter as ``struct sock_filter`` records, or None on a machine it has no table for."""
    table = _TABLES.get(machine or platform.machine())
    if table is None:
        return None
    arch, foreign, calls, numbers = table
    denied = sorted({numbers[name] for name in DENIED})
    program = [
        (_LD_W_ABS, 0, 0, _ARCH),
        (_JEQ_K, 1, 0, arch),
        (_RET_K, 0, 0, _EPERM),  # another ABI: refused whole
        (_LD_W_ABS, 0, 0, _NR),
    ]
    if foreign is not None:
        program += [(_JGE_K, 0, 1, foreign), (_RET_K, 0, 0, _EPERM)]
    tests = sorted(calls.items(), key=lambda item: item[1])  # (syscall, index of its signal argument)
    m, d = len(tests), len(denied)
    # After the m signal tests and the d denied ones come "allow" (1 record), the check of argument 1
    # (4 records), the check of argument 2 (4 records), then "refuse" (1 record).
    for k, (number, argument) in enumerate(tests):
        program.append((_JEQ_K, m - k + d + (0 if argument == 1 else 4), 0, number))
    for j, number in enumerate(denied):
        program.append((_JEQ_K, d - j + 8, 0, number))
    program.append((_RET_K, 0, 0, _ALLOW))
    for argument in (1, 2):
        program += [
            (_LD_W_ABS, 0, 0, _ARGS + 8 * argument),  # the low 32 bits (little-endian): the signal number
            (_JEQ_K, 0, 1, 0),
            (_RET_K, 0, 0, _ALLOW),  # signal 0 only asks whether the process exists
            (_RET_K, 0, 0, _EPERM),
        ]
    program.append((_RET_K, 0, 0, _EPERM))  # a denied syscall
    return b"".join(struct.pack("=HBBI", *record) for record in program)


__all__ = ["DENIED", "signal_filter"]
