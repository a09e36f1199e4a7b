"""The helper: the first program in every child, which confines it and then becomes the job's program.

It runs as ``python -I -S -c HELPER CONFIG PROGRAM ARG...`` in a fresh,
single-threaded process (a ``preexec_fn`` would be unsafe in a threaded
grader): it sets the resource limits, the network namespace, the job's uid,
Landlock's allow-list and the seccomp filter, says "ok" on the set-up pipe,
and execs the program (or runs it in itself when it is this interpreter).
Here too: the job's environment, resource limits and process count.
"""

from __future__ import annotations

import functools
import json
import math
import os
import resource
import subprocess
import sys
import threading

from . import seccomp
from .limits import Limits

# Run as `python -I -S -c _HELPER CONFIG PROGRAM ARG...`: sets the limits, the
# network namespace and the uid in a fresh single-threaded process (no
# preexec_fn, which is unsafe in a threaded grader), then becomes PROGRAM.
_HELPER = r"""
import ctypes, json, os, resource, sys
c = json.loads(sys.argv[1])
started = c["started"]  # the grader's evidence that the set-up worked: "ok" here, before the program runs
def fail(what, err):
    text = ("cgfs sandbox: %s: %s\n" % (what, err)).encode()
    os.write(2, text)
    if started is not None:
        try:
            os.write(started, b"failed: " + text)
        except OSError:
            pass
    os._exit(125)
libc = ctypes.CDLL(None, use_errno=True)
if c["netns"] and libc.unshare(0x40000000) != 0:
    fail("no network namespace", os.strerror(ctypes.get_errno()))
try:
    for res, soft, hard in c["rlimits"]:
        resource.setrlimit(res, (soft, hard))
    if c["uid"] is not None:
        os.setgroups([]); os.setgid(c["uid"]); os.setuid(c["uid"])
        if os.getuid() == 0 or os.geteuid() == 0:
            fail("uid", "still root")
    os.chdir(c["cwd"])
except OSError as e:
    fail("setting up", e)
if libc.prctl(38, 1, 0, 0, 0) != 0:  # PR_SET_NO_NEW_PRIVS: setuid programs give nothing
    fail("no_new_privs", os.strerror(ctypes.get_errno()))
if c["parent"] and (libc.prctl(1, 9, 0, 0, 0) != 0 or os.getppid() != c["parent"]):  # PR_SET_PDEATHSIG
    fail("parent", "gone")
if c["landlock"]:  # the files it may open from here on (cgfs.teaching.isolation.landlock)
    import struct
    ll, long = c["landlock"], ctypes.c_long
    size = 24 if ll["scoped"] else 8
    ruleset = libc.syscall(long(444), struct.pack("=QQQ", ll["handled"], 0, ll["scoped"]), long(size), long(0))
    if ruleset < 0:
        fail("landlock", os.strerror(ctypes.get_errno()))
    for path, access in ll["rules"]:
        try:
            fd = os.open(path, os.O_PATH | os.O_CLOEXEC)
        except OSError:
            continue  # gone, or not for this uid: not readable anyway
        if libc.syscall(long(445), long(ruleset), long(1), struct.pack("=Qi", access, fd), long(0)) != 0:
            fail("landlock rule for %s" % path, os.strerror(ctypes.get_errno()))
        os.close(fd)
    if libc.syscall(long(446), long(ruleset), long(0)) != 0:
        fail("landlock", os.strerror(ctypes.get_errno()))
    os.close(ruleset)
    del ll, long, struct
if c["seccomp"]:  # no signal may be sent from here on (cgfs.teaching.isolation.seccomp)
    program = ctypes.create_string_buffer(bytes.fromhex(c["seccomp"]))
    class Program(ctypes.Structure):
        _fields_ = [("len", ctypes.c_ushort), ("filter", ctypes.c_void_p)]
    if libc.prctl(22, 2, ctypes.byref(Program(len(c["seccomp"]) // 16, ctypes.addressof(program))), 0, 0) != 0:
        fail("seccomp", os.strerror(ctypes.get_errno()))  # PR_SET_SECCOMP, SECCOMP_MODE_FILTER
    del program, Program
if c["inline"]:  # PROGRAM is this interpreter with -I -S -c CODE: run CODE here, one start fewer
    os.environ.clear(); os.environ.update(c["env"])
    code, sys.argv = sys.argv[6], ["-c", *sys.argv[7:]]
    if started is not None:
        os.write(started, b"ok"); os.close(started)
    del c, fail, libc, started
    exec(compile(code, "<string>", "exec"), {"__name__": "__main__", "__builtins__": __builtins__})
    sys.exit(0)
if started is not None:
    os.set_inheritable(started, False)  # closed by a successful exec
    os.write(started, b"ok")
try:
    os.execve(sys.argv[2], sys.argv[2:], c["env"])
except OSError as e:
    fail("cannot run %s" % sys.argv[2], e.strerror)
"""



def helper_argv(config: dict, program: list[str]) -> list[str]:
    return [interpreter(), "-I", "-S", "-c", _HELPER, json.dumps(config), *program]



@functools.cache
def signal_filter() -> str | None:
    """The job's seccomp filter (:mod:`.seccomp`) as hex for the helper, None where there is none."""
    program = seccomp.signal_filter()
    return None if program is None else program.hex()



@functools.cache
def interpreter() -> str:
    """This interpreter's real file (a virtual environment's ``python`` is a link to it), found once."""
    return os.path.realpath(sys.executable)



def environment(workdir: str, reply_fd: int, tmp: str) -> dict[str, str]:
    env = {
        "PATH": "/usr/local/bin:/usr/bin:/bin",
        "LANG": "C.UTF-8",
        "HOME": workdir,
        "TMPDIR": tmp,
        "CGFS_REPLY_FD": str(reply_fd),
        "PYTHONDONTWRITEBYTECODE": "1",
        "PYTHONUNBUFFERED": "1",
        # one thread each: thread pools reserve address space and count as processes
        "OMP_NUM_THREADS": "1",
        "OPENBLAS_NUM_THREADS": "1",
        "MKL_NUM_THREADS": "1",
    }
    if "LD_LIBRARY_PATH" in os.environ:  # some interpreters are built to need it
        env["LD_LIBRARY_PATH"] = os.environ["LD_LIBRARY_PATH"]
    return env



def rlimits(limits: Limits, nproc: int | None, counted: bool = False) -> list[list[int]]:
    """The job's resource limits. ``counted``: a cgroup counts its CPU time exactly and the supervisor ends it
    there, so RLIMIT_CPU is only a backstop, set past the limit: the kernel checks it against CPU time sampled
    at each tick, which on a contended machine runs ahead of the exact count (a 1 s limit fired at 0.83 s)."""
    memory = int(limits.memory_mb * 1024 * 1024)
    cpu = math.ceil(limits.cpu_s * 1.25) + 1 if counted else math.ceil(limits.cpu_s)
    size = int(limits.file_bytes)
    table = [
        [resource.RLIMIT_CPU, cpu, cpu + 1],  # SIGXCPU, then SIGKILL a second later
        [resource.RLIMIT_AS, memory, memory],
        [resource.RLIMIT_FSIZE, size, size],
        [resource.RLIMIT_CORE, 0, 0],
    ]
    if nproc is not None:
        table.append([resource.RLIMIT_NPROC, nproc, nproc])
    return table



def nproc(limits: Limits, uid: int | None) -> int | None:
    """RLIMIT_NPROC for the child: it counts every task of the uid, and never binds root."""
    if uid is not None:
        return int(limits.max_processes)  # the job's leased uid: nothing else runs under it
    if os.geteuid() == 0:
        return None
    return int(limits.max_processes) + processes_of(os.getuid())



def processes_of(uid: int) -> int:
    """Tasks (threads count for RLIMIT_NPROC) that ``uid`` has now."""
    count = 0
    for entry in os.scandir("/proc"):
        if entry.name.isdigit():
            try:
                with open(f"/proc/{entry.name}/status", "rb") as f:
                    fields = dict(line.split(b":", 1) for line in f.read().splitlines() if b":" in line)
                if int(fields[b"Uid"].split()[0]) == uid:
                    count += int(fields[b"Threads"])
            except (OSError, KeyError, ValueError):
                continue
    return count



_netns: list[bool] = []
_netns_lock = threading.Lock()



def netns_works() -> bool:
    """Whether this (root) process's children can have a network namespace of their own."""
    with _netns_lock:
        if not _netns:
            config = {"rlimits": [], "uid": None, "cwd": "/", "netns": True, "parent": 0, "env": {}, "inline": False,
                      "started": None, "seccomp": None, "landlock": None}
            done = subprocess.run(helper_argv(config, ["/bin/true"]), capture_output=True, timeout=30)
            _netns.append(done.returncode == 0)
        return _netns[0]
