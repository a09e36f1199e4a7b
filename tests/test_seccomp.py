"""The jobs' seccomp filter: the BPF program run by a small interpreter here, then for real in a sandbox."""

from __future__ import annotations

import json
import platform
import struct

import pytest

from cgfs.teaching.isolation import child_runtime, sandbox, seccomp
from cgfs.teaching.isolation.seccomp import DENIED, signal_filter

ALLOW, EPERM = 0x7FFF0000, 0x00050001


def run_filter(program: bytes, nr: int, arch: int, args=(0, 0, 0, 0, 0, 0)) -> int:
    """What the kernel would do with syscall ``nr``: the classic BPF subset the filter uses, interpreted."""
    data = struct.pack("=iIQ6Q", nr, arch, 0, *[a & (2**64 - 1) for a in args])
    records = [struct.unpack("=HBBI", program[i:i + 8]) for i in range(0, len(program), 8)]
    pc, acc = 0, 0
    for _ in range(len(records) + 1):
        code, jt, jf, k = records[pc]
        if code == 0x20:  # ld [k]
            acc = struct.unpack_from("=I", data, k)[0]
            pc += 1
        elif code in (0x15, 0x35):  # jeq, jge
            taken = acc == k if code == 0x15 else acc >= k
            pc += 1 + (jt if taken else jf)
        elif code == 0x06:
            return k
        else:
            raise AssertionError(f"unexpected BPF code {code:#x}")
    raise AssertionError("the program did not return")


@pytest.mark.parametrize("machine", sorted(seccomp._TABLES))
def test_the_filter_refuses_signals_and_the_denied_syscalls_and_allows_the_rest(machine):
    arch, foreign, signals, numbers = seccomp._TABLES[machine]
    program = signal_filter(machine)
    for nr, argument in signals.items():
        for sig in (9, 15, 6, 1):
            args = [0] * 6
            args[argument] = sig
            assert run_filter(program, nr, arch, args) == EPERM, (nr, sig)
        assert run_filter(program, nr, arch) == ALLOW  # signal 0: does the process exist?
    for name in DENIED:
        assert run_filter(program, numbers[name], arch) == EPERM, name
    refused = set(signals) | {numbers[n] for n in DENIED}
    for nr in range(0, 460):  # read, write, mmap, clone, ... everything else passes
        if nr not in refused:
            assert run_filter(program, nr, arch, (1, 9, 9, 0, 0, 0)) == ALLOW, nr
    assert run_filter(program, 0, arch ^ 1) == EPERM  # another ABI
    if foreign is not None:
        assert run_filter(program, foreign + 1, arch) == EPERM  # x32's numbering


PROBE = """
import ctypes, json, mmap, os, threading
libc = ctypes.CDLL(None, use_errno=True)
numbers = json.loads(%(numbers)r)
def call(name, *args):
    result = libc.syscall(numbers[name], *args)
    return "allowed" if result >= 0 else os.strerror(ctypes.get_errno())
page = mmap.mmap(-1, 4096)
address = ctypes.addressof(ctypes.c_char.from_buffer(page))
vector = ctypes.create_string_buffer(1)
said = {
    "add_key": call("add_key", b"user", b"relay", b"secret", 6, ctypes.c_int(-4)),
    "keyctl": call("keyctl", 0, ctypes.c_int(-4), 0),
    "shmget": call("shmget", 0, 4096, 0o1600),
    "msgget": call("msgget", 0, 0o1600),
    "mincore": call("mincore", ctypes.c_void_p(address), 4096, vector),
    "ptrace": call("ptrace", 0, 0, 0, 0),
    "unshare": call("unshare", 0),
}
try:
    with open(os.devnull) as f:
        os.posix_fadvise(f.fileno(), 0, 0, os.POSIX_FADV_WILLNEED)
    said["fadvise64"] = "allowed"
except OSError as e:
    said["fadvise64"] = e.strerror
worker = threading.Thread(target=lambda: None)  # what a student's Python does use still works
worker.start()
worker.join()
said["thread"] = "allowed"
os.write(int(os.environ["CGFS_REPLY_FD"]), json.dumps(said).encode())
"""


def test_a_job_can_keep_nothing_in_the_kernel_for_the_next_nor_probe_the_page_cache():
    machine = platform.machine()
    if machine not in seccomp._TABLES:
        pytest.skip(f"no seccomp filter for {machine}")
    numbers = seccomp._TABLES[machine][3]
    staged = child_runtime.stage()
    result = sandbox.run(staged.command()[:4] + [PROBE % {"numbers": json.dumps(numbers)}], b"",
                         view=sandbox.View(staged.mounts))  # fmt: skip
    assert result.status == "ok", result.stderr
    said = json.loads(result.reply)
    assert said.pop("thread") == "allowed"
    assert set(said.values()) == {"Operation not permitted"}, said
