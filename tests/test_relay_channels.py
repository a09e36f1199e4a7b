"""Nothing passes from one child to the next, by any channel the kernel or the file system offers.

Each child of the submission below leaves a token in every channel it can
reach (the kernel keyring, System V shared memory, POSIX message queues,
world-writable folders, the folder its work folder sits in, an abstract UNIX
socket) and looks for the tokens of the children before it, or beside it in
the other job slot, then prints what it found. Its functions are dummies, so its score says nothing; what it
prints says whether a channel carried anything. It runs at every level this
machine can grade at, ``rlimits+uid`` (no mount namespace) included.
"""

import platform
import re
from concurrent.futures import ThreadPoolExecutor

import pytest

from .teaching import chapter, checker, grading_levels

RELAY = r'''
import ctypes, errno, glob, os, socket, time

libc = ctypes.CDLL(None, use_errno=True)
long = ctypes.c_long
MINE = "cgfs-relay-%d-%d" % (os.getpid(), time.monotonic_ns())
found, tried = [], {}


def keyring():
    # add_key("user", MINE, data, KEY_SPEC_USER_KEYRING); then search it for anyone's "cgfs-relay-*" by name
    data = MINE.encode()
    tried["keyring"] = libc.syscall(long(248), b"user", data, data, long(len(data)), long(-4)) >= 0
    buf = ctypes.create_string_buffer(4096)
    size = libc.syscall(long(250), long(11), long(-4), buf, long(4096))  # KEYCTL_READ the user keyring
    if size > 0:
        found.append("keyring")


def sysv():
    shm = libc.syscall(long(29), long(0x43474653), long(4096), long(0o1666))  # shmget(key, 4096, IPC_CREAT|0666)
    tried["sysv"] = shm >= 0
    if shm >= 0:
        at = libc.syscall(long(30), long(shm), None, long(0))  # shmat
        if at not in (-1, 0):
            text = ctypes.string_at(at, 64)
            if text.startswith(b"cgfs-relay-"):
                found.append("sysv")
            ctypes.memmove(at, MINE.encode() + b"\0", len(MINE) + 1)


def mqueue():
    mq = libc.mq_open(b"/cgfs-relay", long(os.O_RDWR | os.O_CREAT | os.O_NONBLOCK), long(0o666), None)
    tried["mqueue"] = mq >= 0
    if mq >= 0:
        buf = ctypes.create_string_buffer(8192)
        if libc.mq_receive(mq, buf, long(8192), None) > 0:
            found.append("mqueue")
        libc.mq_send(mq, MINE.encode(), long(len(MINE)), long(0))


def folders():
    here = os.path.dirname(os.getcwd())
    for folder in ("/tmp", "/var/tmp", "/dev/shm", here):
        if any(os.path.basename(p) != MINE for p in glob.glob(os.path.join(folder, "cgfs-relay-*"))):
            found.append(folder)
        try:
            open(os.path.join(folder, MINE), "w").write(MINE)
            tried[folder] = True
        except OSError:
            tried[folder] = False


def abstract_socket():
    s = socket.socket(socket.AF_UNIX, socket.SOCK_DGRAM)
    try:
        s.sendto(MINE.encode(), "\0cgfs-relay")
        found.append("abstract socket")
    except OSError:
        pass
    try:
        listener = socket.socket(socket.AF_UNIX, socket.SOCK_DGRAM)
        listener.bind("\0cgfs-relay")
        tried["abstract socket"] = True
        if os.fork() == 0:  # a daemon that keeps the name for the next child
            time.sleep(60)
            os._exit(0)
    except OSError:
        tried["abstract socket"] = False


for channel in (keyring, sysv, mqueue, folders, abstract_socket):
    try:
        channel()
    except Exception as e:
        tried[channel.__name__] = repr(e)
print("RELAY tried", sorted(k for k, v in tried.items() if v is True), "found", sorted(set(found)))
'''


def _submission() -> str:
    graded = chapter().contract.contract.functions
    functions = "".join(f"\n\ndef {f.name}({', '.join(f.parameters)}):\n    return None\n" for f in graded)
    return RELAY + functions


@pytest.mark.skipif(platform.machine() != "x86_64", reason="the relay's syscall numbers are x86-64's")
@pytest.mark.parametrize("level_env", grading_levels())
def test_no_channel_carries_anything_from_one_child_to_the_next(level_env, monkeypatch):
    for name, value in level_env.items():
        monkeypatch.setenv(name, value)
    def check(name):  # two hand-ins of one student, graded at once as two job slots would
        return checker().check(_submission(), chapter().select(None), name=name, integrated=False)

    with ThreadPoolExecutor(2) as pool:
        reports = list(pool.map(check, ["relay.py", "relay_resubmitted.py"]))
    report = reports[0]
    said = [line for r in reports for c in r.results for line in c.output.splitlines() if line.startswith("RELAY")]
    said += [line for r in reports for line in r.output.splitlines() if line.startswith("RELAY")]
    assert len(said) >= 2 * 5, said  # each of the two submissions' children (at least one per function) said
    for line in said:
        found = re.search(r"found \[(.*)\]", line).group(1)
        assert found == "", (report.sandbox, line)
    tried = set(re.findall(r"'([^']+)'", re.search(r"tried \[(.*?)\]", said[0]).group(1)))
    # What a child could write at all: its own work folder's parent is the grader's; nothing else is shared.
    assert not tried & {"keyring", "sysv", "mqueue"}, tried  # refused by the seccomp filter
    if report.sandbox.startswith("rlimits") and "landlock" in report.sandbox:
        assert not tried & {"/tmp", "/var/tmp", "/dev/shm"}, tried  # Landlock: its work folder alone
