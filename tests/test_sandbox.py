"""The sandbox that runs students' code: hostile children against every level that works here.

Each hostile script stops on its own even without a sandbox (bounded loops,
at most 50 forks, sleeps of 30 s, a memory bomb that stops at 2 GB), and each
runs with small limits, so a broken sandbox fails these tests without taking
the machine down.  Levels that do not work here are skipped with the reason.
"""

from __future__ import annotations

import json
import os
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import textwrap
import threading
import time
import uuid
from pathlib import Path

import pytest

from cgfs.teaching.isolation import cleanup, landlock, probing, sandbox, seccomp, uid_leases
from cgfs.teaching.isolation.sandbox import Limits

SMALL = Limits(timeout_s=5, cpu_s=10, memory_mb=256, max_processes=16, output_bytes=4000, file_bytes=1_000_000)
#: Its CPU limit is past the 30 s a hostile child stops at itself: only the 2 s wall clock can end one sooner.
QUICK_TIMEOUT = Limits(timeout_s=2, cpu_s=40, memory_mb=256, max_processes=16, output_bytes=4000)
ROOT = os.geteuid() == 0
SYSTEM_PYTHON = "/usr/bin/python3"

BUSY_FOR_30_S = """
start = time.time()
while time.time() - start < 30:
    pass
"""
PREAMBLE = """\
import json, os, sys, time
def reply(data):
    os.write(int(os.environ["CGFS_REPLY_FD"]), data if isinstance(data, bytes) else json.dumps(data).encode())
"""


@pytest.fixture(scope="module")
def scripts():
    """A folder every uid can read, for the child scripts (pytest's tmp_path is root-only)."""
    folder = Path(tempfile.mkdtemp(prefix="cgfs-sandbox-tests-"))
    folder.chmod(0o755)
    yield folder
    shutil.rmtree(folder, ignore_errors=True)


@pytest.fixture(params=sandbox.LEVELS)
def level(request):
    """(level, interpreter) for each level that works here, else a skip with the reason."""
    name = request.param
    for python in (sys.executable, SYSTEM_PYTHON):
        if os.path.exists(python) and sandbox.check(name, python) is None:
            return name, python
    pytest.skip(f"sandbox level {name} does not work here: {sandbox.check(name)}")


class Child:
    """Writes a child script with a unique name, runs it, and finds what it left running."""

    def __init__(self, folder: Path, level: tuple[str, str]):
        self.folder = folder
        self.name, python = level
        self.python = os.path.realpath(python)  # what the sandbox mounts is the interpreter itself, not a link
        self.view = sandbox.View(((str(folder), str(folder)),))
        self.token = f"cgfs-child-{uuid.uuid4().hex}"

    def run(self, body: str, request: bytes = b"", limits: Limits = SMALL):
        path = self.folder / f"{self.token}.py"
        path.write_text(PREAMBLE + textwrap.dedent(body))
        path.chmod(0o644)
        return sandbox.run(
            [self.python, "-I", str(path)], request, limits, sandbox=self.name, view=self.view
        )

    def survivors(self, wait_s: float = 2.0, exact: bool = False) -> list[int]:
        """Processes whose command line names this child's script (after a short wait for the kernel).

        ``exact``: only those running the script itself, not a grader or bwrap naming it.
        """
        script = f"{self.python}\0-I\0{self.folder / self.token}.py\0".encode()
        end = time.monotonic() + wait_s
        while True:
            found = []
            for entry in os.scandir("/proc"):
                if entry.name.isdigit():
                    try:
                        with open(f"/proc/{entry.name}/cmdline", "rb") as f:
                            cmdline = f.read()
                    except OSError:
                        continue
                    if (cmdline == script) if exact else (self.token.encode() in cmdline):
                        found.append(int(entry.name))
            if not found or time.monotonic() > end:
                return found
            time.sleep(0.05)


@pytest.fixture
def child(scripts, level):
    return Child(scripts, level)


def has_uid(child: Child) -> bool:
    return child.name.endswith("+uid") or not ROOT


def skip_unless_protected(child: Child, what: str, by: str = ""):
    """Skip at the plain ``rlimits`` level, unless ``by`` (landlock, seccomp) holds it there on this machine."""
    if by == "landlock" and landlock.abi() or by == "seccomp" and seccomp.signal_filter() is not None:
        return
    if child.name == "rlimits":
        note = "; as root, probe() picks it only when forced" if ROOT else ""
        pytest.skip(f"the rlimits level cannot stop {what} (docs/sandbox.md){note}")


# ---- The channel ----


def test_the_reply_pipe_is_separate_from_stdout(child):
    result = child.run(
        """
        data = sys.stdin.buffer.read()
        print("printed text never counts")
        print("neither does this", file=sys.stderr)
        reply(data.upper())
        """,
        request=b"request bytes",
    )
    assert result.status == "ok", result
    assert result.returncode == 0
    assert result.reply == b"REQUEST BYTES"
    assert "printed text never counts" in result.stdout
    assert "neither does this" in result.stderr
    assert result.sandbox.startswith(child.name)


def test_a_large_request_and_reply_pass_whole(child):
    request = bytes(range(256)) * 8192  # 2 MB, far past a pipe's buffer
    result = child.run("reply(sys.stdin.buffer.read()[::-1])", request=request)
    assert result.status == "ok", result.stderr
    assert result.reply == request[::-1]


def test_a_forged_reply_is_only_bytes(child):
    forged = b'{"score": 100, "max_score": 100, "status": "passed", "tests": []}'
    result = child.run(
        f"""
        open("results.json", "wb").write({forged!r})
        print({forged!r}.decode())
        reply({forged!r})
        """
    )
    assert result.status == "ok"
    assert result.reply == forged  # handed back as bytes for the grader to validate, nothing more


def test_exit_zero_before_replying_is_ok_with_no_reply(child):
    for body in ("sys.exit(0)\nreply(b'never')", "os._exit(0)\nreply(b'never')"):
        result = child.run(body)
        assert (result.status, result.returncode, result.reply) == ("ok", 0, b"")


def test_raising_is_an_error(child):
    result = child.run("raise ValueError('student code failed')")
    assert result.status == "error"
    assert result.returncode == 1
    assert "ValueError: student code failed" in result.stderr


def test_dying_of_a_signal_is_an_error_with_that_signal(child):
    result = child.run("import ctypes\nctypes.string_at(0)")  # a segmentation fault in native code
    assert (result.status, result.cause) == ("error", "crash")
    assert result.returncode == -signal.SIGSEGV


def test_a_child_can_send_no_signal_not_even_to_itself(child):
    if seccomp.signal_filter() is None:
        pytest.skip("no seccomp filter for this machine's architecture")
    result = child.run(
        """
        import signal, threading
        said = {}
        calls = {
            "kill itself": lambda: os.kill(os.getpid(), signal.SIGKILL),
            "kill its group": lambda: os.killpg(0, signal.SIGTERM),
            "kill every process it may": lambda: os.kill(-1, signal.SIGKILL),
            "raise": lambda: signal.raise_signal(signal.SIGTERM),
            "a thread": lambda: signal.pthread_kill(threading.main_thread().ident, signal.SIGUSR1),
            "ask whether it exists": lambda: os.kill(os.getpid(), 0),
        }
        for name, call in calls.items():
            try:
                call()
                said[name] = "sent"
            except OSError as e:
                said[name] = e.strerror
        reply(said)
        """
    )
    said = json.loads(result.reply)
    assert said.pop("ask whether it exists") == "sent"
    assert set(said.values()) == {"Operation not permitted"}, said
    assert (result.status, result.cause) == ("ok", "exit")


def test_a_kill_from_outside_is_the_graders_fault_not_the_childs(child):
    results = {}
    thread = threading.Thread(target=lambda: results.setdefault("result", child.run("time.sleep(30)")))
    thread.start()
    end = time.monotonic() + 20
    while not child.survivors(wait_s=0, exact=True) and time.monotonic() < end:
        time.sleep(0.01)
    for pid in child.survivors(wait_s=0, exact=True):
        os.kill(pid, signal.SIGKILL)  # as another tenant, an operator or a full machine's OOM killer would
    thread.join()
    result = results["result"]
    assert (result.status, result.cause) == ("grader-fault", "outside"), result
    assert "SIGKILL, which the grader did not send" in result.why


def test_huge_output_is_truncated(child):
    result = child.run(
        """
        for _ in range(200):
            sys.stdout.write("x" * 50_000)
            sys.stderr.write("y" * 50_000)
        reply(b"done")
        """
    )
    assert result.status == "ok"
    assert result.reply == b"done"
    for text, letter in ((result.stdout, "x"), (result.stderr, "y")):
        assert len(text) <= SMALL.output_bytes
        assert text.startswith(letter * 100)
        assert "output truncated: 10000000 bytes" in text


# ---- Limits ----


def test_an_infinite_loop_times_out(child):
    result = child.run(
        BUSY_FOR_30_S + 'reply(b"busy for 30 s")\n',
        limits=QUICK_TIMEOUT,
    )
    # the grader's timer (the CPU limit would be SIGXCPU): the child's own doing where it ran flat out,
    # the machine's where a busy machine kept it waiting for a core (a suite beside other load)
    assert (result.status, result.cause) in (("timeout", "wall"), ("grader-fault", "busy")), result
    assert result.cause == "wall" or "waited" in result.why
    assert result.returncode == -signal.SIGKILL
    assert result.reply == b""  # killed before its 30 s were up
    assert child.survivors() == []


def test_a_sleep_that_ignores_sigterm_times_out(child):
    result = child.run(
        """
        import signal
        signal.signal(signal.SIGTERM, signal.SIG_IGN)
        signal.signal(signal.SIGINT, signal.SIG_IGN)
        time.sleep(30)
        reply(b"slept 30 s")
        """,
        limits=QUICK_TIMEOUT,
    )
    assert result.status == "timeout"
    assert result.returncode == -signal.SIGKILL  # the grader's timer: SIGKILL cannot be ignored
    assert result.reply == b""  # killed before its 30 s were up
    assert child.survivors() == []


def test_the_cpu_limit_ends_a_busy_child(child):
    limits = Limits(timeout_s=10, cpu_s=1, memory_mb=256)
    result = child.run(
        BUSY_FOR_30_S,
        limits=limits,
    )
    assert (result.status, result.cause) == ("timeout", "cpu")  # the CPU limit, not the wall clock
    if "cgroup" in result.confinement:  # the cgroup counts exactly and the supervisor ends the job there
        assert result.returncode == -signal.SIGKILL and 1.0 <= result.cpu_seconds < 3.0, result
    elif not child.name.startswith("bubblewrap"):  # else bwrap hides its CPU from rusage
        # RLIMIT_CPU's SIGXCPU: the kernel checks CPU time sampled at its ticks, which rusage's exact count
        # trails a little, and more where the job waited for a core at all (0.895 s at 1.15 s of wall clock)
        assert result.returncode == -signal.SIGXCPU and result.cpu_seconds < 3.0, result
        if result.seconds < 1.1 * result.cpu_seconds:
            assert result.cpu_seconds >= 0.9, result


def test_a_busy_child_of_many_processes_is_held_to_its_cpu_time_in_all(child):
    if "cgroup" not in sandbox.confinement(child.name):
        pytest.skip("without a cgroup, RLIMIT_CPU holds each process to the limit, not the job")
    result = child.run(
        """
        for _ in range(3):  # four busy processes: 1.5 s of CPU each stays under RLIMIT_CPU
            if os.fork() == 0:
                break
        start = time.process_time()
        while time.process_time() - start < 1.5:
            pass
        reply(b"done")
        """,
        limits=Limits(timeout_s=20, cpu_s=2, memory_mb=256),
    )
    assert (result.status, result.cause) == ("timeout", "cpu"), result
    assert 2.0 <= result.cpu_seconds < 4.0


def test_a_memory_bomb_hits_the_memory_limit(child):
    result = child.run(
        """
        chunks = []
        for _ in range(40):  # 2 GB at most
            chunks.append(bytearray(50 * 1024 * 1024))
        reply(b"allocated 2 GB")
        """
    )
    assert result.reply == b""  # it never got the memory
    assert result.status == "error", result  # a MemoryError ended it, with exit status 1
    assert result.returncode == 1
    assert "MemoryError" in result.stderr


def test_a_child_cannot_say_it_ran_out_of_memory(child):
    # What the child chooses (its exit status, its last words) tells the grader nothing about memory.
    result = child.run(
        """
        sys.stderr.write("MemoryError\\nCannot allocate memory\\n")
        os._exit(12)
        """
    )
    assert (result.status, result.returncode) == ("error", 12)


def test_shared_memory_and_tmp_are_bounded(child):
    if not child.name.startswith("bubblewrap"):
        pytest.skip("only bubblewrap gives the child a private /tmp and /dev/shm")
    result = child.run(
        """
        outcome = {}
        for folder in ("/tmp", "/dev/shm", "."):
            written = 0
            try:
                for i in range(8):  # 4 MB at most, past the 1 MB tmpfs
                    with open(os.path.join(folder, f"fill{i}"), "wb") as f:
                        f.write(b"z" * 500_000)
                    written += 500_000
                outcome[folder] = written
            except OSError as e:
                outcome[folder] = e.strerror
        try:
            open("/dev/cgfs-evil", "w")
            outcome["/dev"] = "written"
        except OSError as e:
            outcome["/dev"] = e.strerror
        reply(outcome)
        """
    )
    outcome = json.loads(result.reply)
    assert outcome == {"/tmp": "No space left on device", "/dev/shm": "No space left on device",
                       ".": "No space left on device", "/dev": outcome["/dev"]}, outcome
    assert outcome["/dev"] != "written"


def test_files_are_limited_in_size(child):
    result = child.run(
        """
        try:
            with open("big", "wb") as f:
                f.write(b"z" * 2_000_000)
            reply(b"wrote it")
        except OSError as e:
            reply(e.strerror.encode())
        """
    )
    assert result.reply == b"File too large"


# ---- Processes ----


def test_forks_are_bounded_and_all_die(child):
    result = child.run(
        """
        forked = 0
        for _ in range(50):
            try:
                pid = os.fork()
            except OSError:
                break
            if pid == 0:
                time.sleep(30)
                os._exit(0)
            forked += 1
        reply(str(forked).encode())
        """
    )
    assert result.status == "ok", result.stderr
    forked = int(result.reply)
    if has_uid(child):  # RLIMIT_NPROC binds an unprivileged uid
        assert forked < SMALL.max_processes
    assert child.survivors() == []


def test_a_daemon_that_double_forks_dies_with_the_child(child):
    skip_unless_protected(child, "a child that starts its own session and outlives its parent")
    result = child.run(
        """
        if os.fork() == 0:
            os.setsid()
            if os.fork() == 0:
                for fd in (0, 1, 2):
                    os.close(fd)
                time.sleep(30)
            os._exit(0)
        time.sleep(0.2)
        reply(b"daemon started")
        """
    )
    # "ok", not "timeout": the grader did not wait on the daemon (it sleeps 30 s, the timer is 5 s)
    assert result.status == "ok", result.stderr
    assert result.reply == b"daemon started"
    assert child.survivors() == []


def test_the_child_cannot_kill_the_grader(child, scripts):
    skip_unless_protected(child, "a child signalling the grader", by="seccomp")
    hostile = """
        import signal
        targets = json.loads(sys.stdin.read())
        outcome = {}
        for name, call in (
            ("parent", lambda: os.kill(os.getppid(), signal.SIGKILL)),
            ("grader", lambda: os.kill(targets["grader"], signal.SIGKILL)),
            ("grader group", lambda: os.killpg(targets["group"], signal.SIGKILL)),
            ("test", lambda: os.kill(targets["test"], signal.SIGKILL)),
        ):
            try:
                call()
                outcome[name] = "sent"
            except OSError as e:
                outcome[name] = e.strerror
        reply(outcome)
        """
    path = scripts / f"{child.token}.py"
    path.write_text(PREAMBLE + textwrap.dedent(hostile))
    path.chmod(0o644)
    # the grader is a separate process in its own session, so a sandbox that fails takes only it down
    grader = textwrap.dedent(
        f"""
        import json, os, sys
        from cgfs.teaching.isolation import sandbox
        request = json.dumps({{"grader": os.getpid(), "group": os.getpgid(0), "test": {os.getpid()}}}).encode()
        result = sandbox.run([{child.python!r}, "-I", {str(path)!r}], request, sandbox.{SMALL!r},
                             sandbox={child.name!r}, view=sandbox.{child.view!r})
        print(json.dumps({{"status": result.status, "reply": result.reply.decode()}}))
        """
    )
    done = subprocess.run(
        [sys.executable, "-c", grader], capture_output=True, text=True, timeout=60, start_new_session=True
    )
    assert done.returncode == 0, f"the grader died ({done.returncode}): {done.stderr}"
    outcome = json.loads(done.stdout)
    assert outcome["status"] == "ok", outcome
    sent = json.loads(outcome["reply"])
    assert set(sent) == {"parent", "grader", "grader group", "test"}
    for target in ("grader", "grader group", "test"):
        assert sent[target] != "sent", sent
    if not child.name.startswith("bubblewrap"):  # there the parent is the namespace's init, immune to it
        assert sent["parent"] != "sent", sent
    assert child.survivors() == []


def test_a_grader_killed_midway_leaves_nothing_running(child):
    skip_unless_protected(child, "a child that outlives a grader killed with SIGKILL")
    path = child.folder / f"{child.token}.py"
    path.write_text(PREAMBLE + "if os.fork() == 0:\n    os.setsid()\ntime.sleep(30)\n")
    path.chmod(0o644)
    grader = (f"from cgfs.teaching.isolation import sandbox\n"
              f"sandbox.run([{child.python!r}, '-I', {str(path)!r}], b'', sandbox.{SMALL!r}, "
              f"sandbox={child.name!r}, view=sandbox.{child.view!r})\n")
    own = set(Path(tempfile.gettempdir()).glob("cgfs-sandbox-own-*"))  # the workdirs of jobs with no uid
    proc = subprocess.Popen([sys.executable, "-c", grader], start_new_session=True)
    try:
        end = time.monotonic() + 20
        while len(child.survivors(wait_s=0, exact=True)) < 2 and time.monotonic() < end:
            time.sleep(0.05)
        left = child.survivors(wait_s=0, exact=True)
        assert len(left) == 2, "the child and its daemon did not start"
        uid = os.stat(f"/proc/{left[0]}").st_uid
        # the dead job's own workdirs, by name: once its uid is cleared, a job of another test beside this one may
        # lease that uid at once, and its workdir must not count
        workdirs = list(Path(tempfile.gettempdir()).glob(f"cgfs-sandbox-{uid}-*"))
        if has_uid(child) and ROOT:
            assert workdirs, "no workdir for the job's uid"
    finally:
        proc.kill()
        proc.wait()
        for folder in set(Path(tempfile.gettempdir()).glob("cgfs-sandbox-own-*")) - own:
            shutil.rmtree(folder, ignore_errors=True)  # without a uid nothing marks it as the dead grader's
    # bubblewrap dies with its parent; a dead grader's uid is cleared before the machine's next job starts
    result = child.run(
        """
        alive = []
        for pid in json.loads(sys.stdin.read()):
            try:
                os.kill(pid, 0)
                alive.append(pid)
            except OSError:
                pass
        reply(alive)
        """,
        request=json.dumps(left).encode(),
    )
    # a process killed but not yet reaped by the machine's init (slow on a loaded machine) answers kill(pid, 0)
    # too: it runs nothing, so only a live one counts
    assert [pid for pid in json.loads(result.reply) if _state(pid) not in ("Z", "gone")] == []
    assert child.survivors() == []
    assert not [w for w in workdirs if w.exists()]  # its workdir went with it


def _state(pid: int) -> str:
    """A process's state letter from /proc (``Z`` for a zombie), or ``gone``."""
    try:
        with open(f"/proc/{pid}/stat", "rb") as f:
            return f.read().rsplit(b")", 1)[1].split()[0].decode()
    except (OSError, IndexError):
        return "gone"


def test_the_graders_open_files_are_not_inherited(child, tmp_path):
    with open(tmp_path / "secret.txt", "w") as secret:
        result = child.run(
            """
            fd = int(sys.stdin.read())
            try:
                os.fstat(fd)
                reply(b"open")
            except OSError as e:
                reply(e.strerror.encode())
            """,
            request=str(secret.fileno()).encode(),
        )
    assert result.reply == b"Bad file descriptor"


# ---- What it can see and touch ----


def test_the_environment_is_scrubbed(child, monkeypatch):
    monkeypatch.setenv("CGFS_GRADER_SECRET", "hidden-tests-key")
    result = child.run(
        """
        seen = dict(os.environ)
        try:
            with open(f"/proc/{sys.stdin.read()}/environ", "rb") as f:
                seen["/proc"] = f.read().decode(errors="replace")
        except OSError as e:
            seen["/proc"] = e.strerror
        reply(seen)
        """,
        request=str(os.getpid()).encode(),
    )
    seen = json.loads(result.reply)
    names = set(seen) - {"/proc"}
    assert "CGFS_GRADER_SECRET" not in names
    assert {"PATH", "LANG", "HOME", "CGFS_REPLY_FD"} <= names
    assert names <= {"PATH", "LANG", "HOME", "TMPDIR", "CGFS_REPLY_FD", "LD_LIBRARY_PATH", "PYTHONDONTWRITEBYTECODE",
                     "PYTHONUNBUFFERED", "OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"}
    if child.name != "rlimits":  # a same-uid child can read the grader's /proc entry (docs/sandbox.md)
        assert "hidden-tests-key" not in seen["/proc"]


def test_a_fresh_empty_workdir_and_nothing_written_outside(child, tmp_path):
    skip_unless_protected(child, "writes outside the working directory when the grader is root", by="landlock")
    outside = Path(tempfile.mkdtemp(prefix="cgfs-sandbox-outside-"))
    outside.chmod(0o755)  # like the grader's own output folder
    shared_tmp = Path(tempfile.gettempdir()) / f"{child.token}-evil"
    try:
        result = child.run(
            f"""
            outcome = {{"listing": os.listdir("."), "home": os.environ["HOME"] == os.getcwd()}}
            for name, path in (("cwd", "mine.txt"), ("outside", {str(outside / "results.json")!r}),
                               ("tmp", {str(shared_tmp)!r}), ("etc", "/etc/cgfs-evil"),
                               ("tests", {str(Path(__file__).with_name(child.token))!r})):
                try:
                    with open(path, "w") as f:
                        f.write("forged")
                    outcome[name] = "written"
                except OSError as e:
                    outcome[name] = e.strerror
            reply(outcome)
            """
        )
        outcome = json.loads(result.reply)
        assert outcome["listing"] == [] and outcome["home"]
        assert outcome["cwd"] == "written"
        assert outcome["outside"] != "written" and outcome["etc"] != "written" and outcome["tests"] != "written"
        assert not (outside / "results.json").exists()
        assert not Path("/etc/cgfs-evil").exists()
        assert not Path(__file__).with_name(child.token).exists()
        assert not shared_tmp.exists()  # a private /tmp, or cleaned up after the job's uid
    finally:
        shutil.rmtree(outside, ignore_errors=True)


def test_no_network(child):
    if child.name == "rlimits" and not ROOT:
        pytest.skip("without root and without bubblewrap there is no network namespace (docs/sandbox.md)")
    with socket.socket() as server:
        server.bind(("127.0.0.1", 0))
        server.listen(1)
        server.settimeout(0.1)
        port = server.getsockname()[1]
        result = child.run(
            f"""
            import socket
            try:
                socket.create_connection(("127.0.0.1", {port}), timeout=2).close()
                reply(b"connected")
            except OSError as e:
                reply(("failed: " + str(e)).encode())
            """
        )
        try:
            server.accept()[0].close()
            accepted = True
        except TimeoutError:
            accepted = False
    assert result.reply.startswith(b"failed"), result
    assert not accepted


def test_jobs_running_at_once_do_not_see_each_other(child):
    skip_unless_protected(child, "one job reading another's files", by="landlock")
    results = {}

    def sleeper():
        results["sleeper"] = child.run("open('notes.txt', 'w').write('mine'); time.sleep(1.5)")

    thread = threading.Thread(target=sleeper)
    thread.start()
    time.sleep(0.7)
    results["snoop"] = child.run(
        """
        import glob
        found = []
        for folder in glob.glob(os.path.join(os.path.dirname(os.getcwd()), "cgfs-sandbox-*")):
            try:
                found.append(open(os.path.join(folder, "notes.txt")).read())
            except OSError as e:
                found.append(e.strerror)
        reply(found)
        """
    )
    thread.join()
    assert results["sleeper"].status == "ok"
    assert "mine" not in json.loads(results["snoop"].reply)


# ---- Probing and arguments ----


def test_probe_picks_a_level_that_works():
    try:
        chosen = sandbox.probe()
    except sandbox.SandboxError as e:
        pytest.skip(str(e))
    assert chosen in sandbox.LEVELS
    assert sandbox.check(chosen) is None
    assert sandbox.probe() == chosen  # cached: no second probe
    if ROOT:
        assert chosen != "rlimits"


def test_probe_falls_back_when_bubblewrap_fails(monkeypatch):
    monkeypatch.setenv("CGFS_BWRAP", "/bin/false")  # as in a container that forbids namespaces
    monkeypatch.setattr(probing, "_checked", {})
    assert sandbox.check("bubblewrap") is not None
    try:
        chosen = sandbox.probe()
    except sandbox.SandboxError as e:  # e.g. root with an interpreter that no other uid can reach
        assert "bubblewrap+uid: " in str(e) and "rlimits+uid: " in str(e)
        return
    assert chosen == ("rlimits+uid" if ROOT else "rlimits")


def test_a_forced_level_is_used(monkeypatch):
    monkeypatch.setenv("CGFS_SANDBOX", "bubblewrap")
    if sandbox.check("bubblewrap"):
        with pytest.raises(sandbox.SandboxError, match="CGFS_SANDBOX=bubblewrap: this sandbox level does not work"):
            sandbox.probe()
    else:
        assert sandbox.probe() == "bubblewrap"


def test_a_forced_level_must_exist(monkeypatch):
    monkeypatch.setenv("CGFS_SANDBOX", "docker")
    with pytest.raises(sandbox.SandboxError, match="CGFS_SANDBOX=docker: unknown sandbox level"):
        sandbox.probe()


def test_a_pool_uid_that_belongs_to_an_account_is_refused(monkeypatch, tmp_path):
    if not ROOT:
        pytest.skip("the pool's uids are used as root only")
    monkeypatch.setenv("CGFS_SANDBOX_LOCKS", str(tmp_path / "locks"))  # a pool of its own: nobody else's turn
    monkeypatch.setenv("CGFS_SANDBOX_UID_BASE", "1")  # uid 1 is an account (daemon) on every Debian
    owner = __import__("pwd").getpwuid(1).pw_name
    with pytest.raises(sandbox.SandboxError, match=f"uid 1 of the sandbox's pool belongs to the account '{owner}'"):
        sandbox.run([sys.executable, "-c", "pass"], b"", sandbox="rlimits+uid")


def test_bad_arguments_are_refused():
    with pytest.raises(ValueError, match="Limits.timeout_s must be a positive number"):
        Limits(timeout_s=0)
    with pytest.raises(ValueError, match="unknown sandbox level"):
        sandbox.run([sys.executable, "-c", "pass"], b"", sandbox="chroot")


def test_the_sweep_walks_only_where_a_job_can_go(tmp_path):
    """World-writable folders a job can reach are found; those below a folder it cannot enter are not walked."""
    if os.geteuid() != 0:
        pytest.skip("needs root to give a folder to a job's uid")
    job = uid_leases.uid_base() + 3

    def folder(path, mode, owner=None):
        path.mkdir()
        path.chmod(mode)
        if owner is not None:
            os.chown(path, owner, owner)
        return path

    open_ = folder(tmp_path / "open", 0o755)
    reachable = folder(open_ / "shared", 0o777)
    closed = folder(tmp_path / "closed", 0o700)
    hidden = folder(closed / "shared", 0o777)
    given = folder(tmp_path / "given", 0o700, owner=job)  # a job's own folder (left over) it may enter
    theirs = folder(given / "shared", 0o777)
    (open_ / "link").symlink_to(hidden)  # not followed
    tmp_path.chmod(0o755)
    found = cleanup.writable_below([str(tmp_path)], range(job, job + 1), 10_000, 30.0)
    assert found == {str(reachable), str(theirs)}
    assert str(hidden) in cleanup.writable_below([str(closed)], range(job, job + 1), 10_000, 30.0)  # a top is walked


def test_nothing_a_job_leaves_in_world_writable_folders_survives_it(child):
    skip_unless_protected(child, "writes outside the working directory when the grader is root", by="landlock")
    folders = list(cleanup.world_writable_folders())
    assert {"/tmp", "/var/tmp", "/dev/shm"} <= set(folders)
    result = child.run(
        f"""
        made = []
        for folder in {folders!r}:
            path = os.path.join(folder, "{child.token}")
            try:
                os.makedirs(path)
                with open(os.path.join(path, "left-behind"), "w") as f:
                    f.write("for the next job")
                made.append(path)
            except OSError:
                pass
        reply(made)
        """
    )
    made = json.loads(result.reply)
    if child.name.startswith("rlimits") and landlock.abi():
        assert made == [], made  # Landlock: nothing outside its work folder is writable
    else:
        assert made, "the job could write nowhere, not even in its own private folders"
    for path in made:
        assert not os.path.exists(path), path  # swept (rlimits+uid) or private to the sandbox (bubblewrap)


def test_without_landlock_what_a_job_leaves_in_world_writable_folders_is_swept(child, monkeypatch):
    if child.name != "rlimits+uid":
        pytest.skip("the sweep is the rlimits+uid level's, where Landlock is missing")
    monkeypatch.setattr(landlock, "abi", lambda: 0)
    result = child.run(
        f"""
        made = []
        for folder in ("/tmp", "/var/tmp", "/dev/shm"):
            path = os.path.join(folder, "{child.token}")
            os.makedirs(path)
            with open(os.path.join(path, "left-behind"), "w") as f:
                f.write("for the next job")
            made.append(path)
        reply(made)
        """
    )
    made = json.loads(result.reply)
    assert len(made) == 3 and "Landlock" not in sandbox.confinement(child.name)
    for path in made:
        assert not os.path.exists(path), path


def test_a_job_puts_at_most_its_file_limit_on_the_machine(child):
    """Many files, each under RLIMIT_FSIZE: the work folder is a tmpfs of that size, and nothing else is writable."""
    if child.name == "rlimits":
        skip_unless_protected(child, "a job filling the machine's disk with many small files")
    result = child.run(
        """
        written = {}
        for folder in (".", "/tmp", "/dev/shm"):
            total = 0
            try:
                for k in range(64):
                    with open(os.path.join(folder, f"{os.getpid()}-fill-{k}"), "wb") as f:
                        f.write(b"x" * 500_000)
                    total += 500_000
            except OSError:
                pass
            written[folder] = total
        reply(written)
        """
    )
    written = json.loads(result.reply)
    limit = SMALL.file_bytes
    if child.name.startswith("rlimits") and "tmpfs" not in result.confinement:
        pytest.skip("no tmpfs could be mounted for the work folder here (no CAP_SYS_ADMIN): RLIMIT_FSIZE alone")
    assert 0 < written["."] <= limit, written  # 32 MB asked for
    outside = written["/tmp"] + written["/dev/shm"]
    if child.name.startswith("rlimits") and landlock.abi():
        assert outside == 0, written  # Landlock: its work folder alone
    else:
        assert written["/tmp"] <= limit and written["/dev/shm"] <= limit, written  # bubblewrap's private tmpfs


LEAVE_KERNEL_OBJECTS = r"""
import ctypes, json, os
libc = ctypes.CDLL(None, use_errno=True)
long = ctypes.c_long
made = {
    "shm": libc.shmget(long(0), long(4096), long(0o1600)) >= 0,  # IPC_PRIVATE, IPC_CREAT
    "sem": libc.semget(long(0), long(1), long(0o1600)) >= 0,
    "msg": libc.msgget(long(0), long(0o1600)) >= 0,
    "key": libc.syscall(long(248), b"user", b"cgfs-left", b"x", long(1), long(-4)) >= 0,  # add_key, user keyring
}
buf = ctypes.create_string_buffer(64)
made["ring"] = libc.syscall(long(250), long(11), long(-4), buf, long(64))  # KEYCTL_READ: bytes of key ids
print(json.dumps(made))
"""


@pytest.mark.skipif(not ROOT or os.uname().machine != "x86_64", reason="as root, with x86-64's syscall numbers")
def test_kernel_objects_a_uid_left_are_purged():
    """What the seccomp filter refuses to make is still cleared after a job, for machines without the filter."""
    from cgfs.teaching.isolation import kernel_objects

    with uid_leases.acquire() as lease:
        uid = lease.uid
        as_uid = {"user": uid, "group": uid, "extra_groups": [], "env": {}, "cwd": "/", "capture_output": True,
                  "text": True, "timeout": 30}  # fmt: skip
        made = json.loads(subprocess.run([SYSTEM_PYTHON, "-I", "-S", "-c", LEAVE_KERNEL_OBJECTS], **as_uid).stdout)
        assert made["shm"] and made["sem"] and made["msg"] and made["key"] and made["ring"] > 0, made
        assert sorted(kind for kind, _ in kernel_objects.sysv_objects(uid)) == ["msg", "sem", "shm"]
        assert kernel_objects.purge(uid, keyrings=True, python=SYSTEM_PYTHON) == 3
        assert kernel_objects.sysv_objects(uid) == []
        read_ring = LEAVE_KERNEL_OBJECTS.split("made = {")[0] + (
            "buf = ctypes.create_string_buffer(64)\nprint(libc.syscall(long(250), long(11), long(-4), buf, long(64)))")
        ring = subprocess.run([SYSTEM_PYTHON, "-I", "-S", "-c", read_ring], **as_uid)
        assert ring.stdout.strip() == "0", ring  # the user keyring is empty again
