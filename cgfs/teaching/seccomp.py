"""The seccomp filter every sandboxed job runs under: it may send no signal.

A job's end is judged from evidence (:mod:`cgfs.teaching.sandbox`): a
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

#: Per machine: the audit arch, the first number of a foreign ABI (x32), and the signal-sending
#: syscalls with the index of their signal argument.
_TABLES = {
    "x86_64": (0xC000003E, 0x40000000, {62: 1, 200: 1, 129: 1, 424: 1, 234: 2, 297: 2}),
    "aarch64": (0xC00000B7, None, {129: 1, 130: 1, 138: 1, 424: 1, 131: 2, 240: 2}),
}


def signal_filter(machine: str | None = None) -> bytes | None:
    """The filter as ``struct sock_filter`` records, or None on a machine it has no table for."""
    table = _TABLES.get(machine or platform.machine())
    if table is None:
        return None
    arch, foreign, calls = table
    program = [
        (_LD_W_ABS, 0, 0, _ARCH),
        (_JEQ_K, 1, 0, arch),
        (_RET_K, 0, 0, _EPERM),  # another ABI: refused whole
        (_LD_W_ABS, 0, 0, _NR),
    ]
    if foreign is not None:
        program += [(_JGE_K, 0, 1, foreign), (_RET_K, 0, 0, _EPERM)]
    tests = sorted(calls.items(), key=lambda item: item[1])  # (syscall, index of its signal argument)
    m = len(tests)
    # tests[k] jumps to the check of its argument: after the m tests come "allow" (1 record), the
    # check of argument 1 (4 records), then the check of argument 2
    for k, (number, argument) in enumerate(tests):
        program.append((_JEQ_K, m - k + (0 if argument == 1 else 4), 0, number))
    program.append((_RET_K, 0, 0, _ALLOW))
    for argument in (1, 2):
        program += [
            (_LD_W_ABS, 0, 0, _ARGS + 8 * argument),  # the low 32 bits (little-endian): the signal number
            (_JEQ_K, 0, 1, 0),
            (_RET_K, 0, 0, _ALLOW),  # signal 0 only asks whether the process exists
            (_RET_K, 0, 0, _EPERM),
        ]
    return b"".join(struct.pack("=HBBI", *record) for record in program)


__all__ = ["signal_filter"]
