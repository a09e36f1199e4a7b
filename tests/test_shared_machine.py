"""Grades that hold on a shared machine: other graders, kills from outside and load change no score.

Every hostile or busy child here is bounded on its own (forks that exit within seconds, busy loops
with a deadline), and the synthetic load is killed when its test ends, so a sandbox that fails these
tests cannot take the machine down.
"""

from __future__ import annotations

import csv
import os
import queue
import re
import signal
import subprocess
import sys
import textwrap
import threading
import time
from dataclasses import replace
from pathlib import Path

import pytest

from cgfs.teaching.checking.checker import Checker
from cgfs.teaching.checking.runner import GRADER_ERROR, run_tasks
from cgfs.teaching.isolation import sandbox, supervisor, uid_leases
from cgfs.teaching.isolation.sandbox import Limits

from .teaching import CHAPTER4, chapter, checker
from .test_integrity import small_task

ROOT = os.geteuid() == 0
RIGHT_REFLECT = (
    "def reflect_ray(R, N):\n    return tuple(2 * sum(n * r for n, r in zip(N, R)) * n - r for n, r in zip(N, R))\n"
)


def _leases_taken_here() -> bool:
    if not ROOT:
        return False
    try:
        return sandbox.probe().endswith("+uid")
    except sandbox.SandboxError:  # no level works here: the sandbox's own tests say why
        return False


needs_uids = pytest.mark.skipif(not _leases_taken_here(), reason="uid leases are taken by a root grader's +uid levels")


# ---- Leases: one job per uid, machine-wide ----

HOLDER = """
import os, signal, sys
from cgfs.teaching.isolation import uid_leases
lease = uid_leases.acquire()
lease.start("rlimits+uid")
print(lease.uid, flush=True)
signal.pause()
"""


@pytest.fixture
def pool(tmp_path, monkeypatch):
    """A lock folder and uid range of this test's own (the leases are taken, never run under)."""
    folder = tmp_path / "locks"
    monkeypatch.setenv("CGFS_SANDBOX_LOCKS", str(folder))
    monkeypatch.setenv("CGFS_SANDBOX_UID_BASE", "3000000")
    return folder


def holder() -> tuple[subprocess.Popen, int]:
    proc = subprocess.Popen([sys.executable, "-c", HOLDER], stdout=subprocess.PIPE, text=True)
    return proc, int(proc.stdout.readline())


def test_a_uid_leased_by_another_process_is_never_handed_out_until_its_holder_dies(pool):
    proc, held = holder()
    try:
        taken = [uid_leases.acquire() for _ in range(20)]
        assert held not in {lease.uid for lease in taken}
        assert len({lease.uid for lease in taken}) == 20  # held at once: all different
        assert uid_leases.orphans() == []  # the other job is running, not orphaned
    finally:
        proc.kill()  # SIGKILL: no clean-up of its own; the kernel drops its lock
        proc.wait()
    (orphan,) = uid_leases.orphans()
    assert (orphan.uid, orphan.left) == (held, "rlimits+uid")  # marked: its job's leftovers are to be cleared
    orphan.clean()
    orphan.release()
    assert uid_leases.orphans() == []
    for lease in taken:
        lease.release()


def test_uids_are_handed_out_in_turn_machine_wide(pool):
    proc, first = holder()
    proc.kill()
    proc.wait()
    seen = []
    for _ in range(5):
        with uid_leases.acquire() as lease:
            seen.append(lease.uid)
    base = uid_leases.uid_base()
    assert first == base and seen == [base + 1 + k for k in range(5)]  # never the uid the last job had


def test_the_lock_folder_must_be_root_only(pool):
    pool.mkdir(mode=0o755)
    pool.chmod(0o755)
    with pytest.raises(uid_leases.LeaseError, match="must be owned by uid .* with mode 0700 .*mode 0755"):
        uid_leases.acquire()
    pool.rmdir()
    pool.symlink_to(pool.parent)
    with pytest.raises(uid_leases.LeaseError, match="is not a folder"):
        uid_leases.acquire()


# ---- Why a child ended: the evidence ----


def ending(**evidence):
    fields = dict(stopped=None, returncode=0, setup=b"ok", cpu=0.1, waited=0.0, seconds=1.0, max_rss=0, oom_kills=0)
    return supervisor._Ending(**{**fields, **evidence}).cause(Limits(timeout_s=10, cpu_s=5, memory_mb=100))[0]


def test_the_cause_of_an_end_is_judged_from_what_the_grader_saw():
    assert ending() == "exit"
    assert ending(returncode=3) == "exit"
    assert ending(stopped="wall", cpu=0.05, waited=0.1, seconds=10) == "wall"  # it slept
    assert ending(stopped="wall", cpu=9.5, waited=0.2, seconds=10) == "wall"  # it ran flat out
    assert ending(stopped="wall", cpu=1.0, waited=8.0, seconds=10) == "busy"  # it waited for a core
    assert ending(stopped="wall", cpu=1.0, waited=None, seconds=10) == "wall"  # no pressure accounting
    assert ending(stopped="cpu", returncode=-9, cpu=5.0) == "cpu"
    assert ending(returncode=-signal.SIGXCPU, cpu=5.0) == "cpu"
    assert ending(returncode=-9, cpu=5.2) == "cpu"  # RLIMIT_CPU's hard limit
    assert ending(returncode=-9, oom_kills=1) == "memory"
    assert ending(returncode=-9, max_rss=95 * 2**20) == "memory"
    assert ending(returncode=-signal.SIGSEGV) == "crash"
    assert ending(returncode=-9) == "outside"  # no limit reached: nobody here sent it
    assert ending(returncode=-signal.SIGTERM) == "outside"
    assert ending(returncode=1, setup=b"failed: cgfs sandbox: uid: still root") == "setup"
    assert ending(returncode=1, setup=b"") == "setup"  # bubblewrap failed before the helper ran
    assert ending(returncode=-9, setup=b"") == "outside"  # killed during the set-up: not the student's code
    for cause in ("outside", "setup", "busy"):
        assert sandbox.CAUSES[cause] == "grader-fault"


# ---- Kills from outside ----


class OutsideKiller:
    """Kills every process of the next ``times`` jobs this process leases a uid for, from outside the sandbox.

    It waits (bounded) for the job's uid to have a process, which only the job's own code runs as,
    and sends SIGKILL to all of them: as another tenant, an operator or the OOM killer would.
    """

    def __init__(self, monkeypatch, times: int):
        self.uids: queue.Queue = queue.Queue()
        self.killed: list[int] = []
        real = uid_leases.acquire

        def acquire(*args, **kwargs):
            lease = real(*args, **kwargs)
            self.uids.put(lease.uid)
            return lease

        monkeypatch.setattr(uid_leases, "acquire", acquire)
        self.thread = threading.Thread(target=self._run, args=(times,), daemon=True)
        self.thread.start()

    def _run(self, times: int):
        for _ in range(times):
            try:
                uid = self.uids.get(timeout=120)
            except queue.Empty:
                return
            end = time.monotonic() + 30
            while time.monotonic() < end:
                pids = [p for p in _pids() if _owner(p) == uid]
                if pids:
                    for pid in pids:
                        try:
                            os.kill(pid, signal.SIGKILL)
                        except ProcessLookupError:
                            pass
                    self.killed.append(uid)
                    break
                time.sleep(0.005)


def _pids() -> list[int]:
    return [int(e.name) for e in os.scandir("/proc") if e.name.isdigit()]


def _owner(pid: int) -> int | None:
    try:
        return os.stat(f"/proc/{pid}").st_uid
    except OSError:
        return None


#: A right answer whose loading takes a second: a kill from outside lands in it, even on a busy machine.
SLOW_LOADING_RIGHT_REFLECT = "import time\ntime.sleep(1.0)\n" + RIGHT_REFLECT


@needs_uids
def test_a_child_killed_from_outside_is_run_again_and_the_student_keeps_every_point(monkeypatch):
    killer = OutsideKiller(monkeypatch, times=1)
    run = run_tasks(SLOW_LOADING_RIGHT_REFLECT, [small_task()], task_seconds=5.0)
    assert len(killer.killed) == 1
    answer = run.answers["t"]
    assert answer.ok and answer.value == pytest.approx((-1.0, 2.0, -3.0)), answer
    assert run.status == "ok" and not run.load_error
    assert len(run.faults) == 1 and "SIGKILL, which the grader did not send" in run.faults[0]


@needs_uids
def test_a_child_killed_every_time_is_the_graders_error_never_a_score(monkeypatch):
    killer = OutsideKiller(monkeypatch, times=3)
    run = run_tasks(SLOW_LOADING_RIGHT_REFLECT, [small_task()], task_seconds=5.0)
    assert len(killer.killed) == 3  # the first try and the two tries again
    answer = run.answers["t"]
    assert (answer.ok, answer.status) == (False, "grader-error")
    assert answer.error == f"not run: {GRADER_ERROR}" and "signal" not in answer.error
    assert run.status == "grader-error" and not run.load_error


@needs_uids
def test_cgfs_check_says_which_checks_the_machine_could_not_run(monkeypatch):
    from cgfs.teaching.checking.report_views import summary_line

    OutsideKiller(monkeypatch, times=6)  # every try of both children: the formula's, then the image's (run last)
    report = checker().check(SLOW_LOADING_RIGHT_REFLECT, chapter().select(["reflect-ray"]), integrated=False)
    assert report.status == "grader-error" and report.score == 0
    assert report.lost == len(report.results) > 0 and report.mistakes == []  # no diagnosis of lost answers
    assert f"{report.lost} could not be run (the machine stopped them, not your code)" in summary_line(report)


#: ``cgfs grade ARGS`` with an outside killer of its first KILLS jobs (``python -c KILLED_GRADE KILLS ARGS``).
KILLED_GRADE = """
import sys
sys.path.insert(0, %(repo)r)
from tests.test_shared_machine import OutsideKiller

class Patch:
    def setattr(self, owner, name, value):
        setattr(owner, name, value)

OutsideKiller(Patch(), int(sys.argv[1]))
from cgfs.cli import main
sys.exit(main(["grade", *sys.argv[2:]]))
"""


@needs_uids
def test_cgfs_grade_reports_lost_checks_as_grader_error_and_a_rerun_grades_them(tmp_path):
    export = tmp_path / "export"
    export.mkdir()
    for name in ("ada.py", "grace.py"):
        (export / name).write_text(SLOW_LOADING_RIGHT_REFLECT)
    out = tmp_path / "grades"
    args = [str(export), "--out", str(out), "--exercise", "reflect-ray", "--jobs", "1", "-q"]
    script = KILLED_GRADE % {"repo": str(Path(__file__).resolve().parents[1])}
    # every child of the first hand-in is killed (three tries): its row is the grader's error
    done = subprocess.run([sys.executable, "-c", script, "3", *args], capture_output=True, text=True, timeout=300)
    assert done.returncode == 3, done.stderr
    assert "1 submission needs a rerun" in done.stderr and "Traceback" not in done.stderr
    rows = {r["submission"]: r for r in csv.DictReader((out / "grades.csv").open(encoding="utf-8-sig", newline=""))}
    lost = [r for r in rows.values() if r["status"] == "grader-error"]
    kept = [r for r in rows.values() if r["status"] == "graded"]
    assert len(lost) == 1 and len(kept) == 1
    assert lost[0]["score"] == "" and lost[0]["reflect_ray"] == ""  # no grade rather than a wrong one
    assert "SIGKILL, which the grader did not send" in lost[0]["reason"] and "run the same command" in lost[0]["reason"]
    assert re.search(r"the grader could not run [1-9]\d* of its checks", lost[0]["reason"])
    assert kept[0]["score"] == kept[0]["max_score"]
    feedback = (out / "submissions" / lost[0]["submission"] / "feedback.html").read_text()
    assert "killed by signal" not in feedback and "could not be run" in feedback
    # the same command again, on a quiet machine: the lost row is graded, the other kept
    done = subprocess.run([sys.executable, "-m", "cgfs", "grade", *args], capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    rows = list(csv.DictReader((out / "grades.csv").open(encoding="utf-8-sig", newline="")))
    assert [(r["status"], r["score"] == r["max_score"]) for r in rows] == [("graded", True)] * 2


# ---- Two graders at once ----

#: A right answer whose loading starts a pool of 12 worker processes (within the sandbox's 16), as some
#: do, and keeps them for the second its loading takes.
BUSY_RIGHT_REFLECT = textwrap.dedent("""
    import os, time
    workers = []
    for _ in range(12):
        pid = os.fork()
        if pid == 0:
            time.sleep(2.0)
            os._exit(0)
        workers.append(pid)
    time.sleep(1.0)
    """) + RIGHT_REFLECT


@needs_uids
def test_two_graders_at_once_give_every_right_answer_full_marks(tmp_path):
    """Beside each other: one grader whose jobs have cgroups, one held by its leased uids' rlimits alone."""
    runs = []
    for batch, cgroups in (("monday", "on"), ("tuesday", "off")):
        export = tmp_path / batch
        export.mkdir()
        for k in range(4):
            (export / f"student{k}.py").write_text(BUSY_RIGHT_REFLECT + f"# {batch} {k}\n")
        command = [sys.executable, "-m", "cgfs", "grade", str(export), "--out", str(tmp_path / f"{batch}-grades"),
                   "--exercise", "reflect-ray", "--jobs", "2", "-q"]  # fmt: skip
        env = {**os.environ, "CGFS_SANDBOX_CGROUPS": cgroups}
        runs.append(subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env))
    for proc in runs:
        _, err = proc.communicate(timeout=300)
        assert proc.returncode == 0, err
    for batch in ("monday", "tuesday"):
        with (tmp_path / f"{batch}-grades" / "grades.csv").open(encoding="utf-8-sig", newline="") as f:
            rows = list(csv.DictReader(f))
        assert len(rows) == 4
        assert all((r["status"], r["score"]) == ("graded", r["max_score"]) for r in rows), rows


# ---- Load ----


def test_a_top_level_infinite_loop_costs_one_loading_limit_of_cpu_time():
    source = "while True:\n    pass\n" + RIGHT_REFLECT
    tasks = [small_task(), replace(small_task(), id="u", target="trace_ray", function="trace_ray")]  # two children
    run = run_tasks(source, tasks, Limits.for_cpu(30), task_seconds=1.0)
    assert {a.status for a in run.answers.values()} == {"timeout"}
    assert "top level did not finish within the 1 s of CPU time" in run.load_error
    assert run.status == "timeout"
    if "cgroup" in run.confinement or not run.sandbox.startswith("bubblewrap"):  # CPU counted
        # one child loaded it, not one per function (two would be 1.8 s or more); the timer fires within the
        # tolerance the runner allows between its CPU count and the kernel's timer
        assert 0.9 <= run.cpu_seconds < 1.6


@pytest.fixture
def load():
    """Eight busy processes beside the test (load 8), each ending itself within 5 min.

    Each leads a session of its own, as other tenants' work does: the scheduler shares the cores
    between sessions (autogroups), so load from inside the test's own session would barely slow a
    sandboxed child, which leads its own.
    """
    burner = "import time\nend = time.monotonic() + 300\nwhile time.monotonic() < end:\n    pass\n"
    procs = [subprocess.Popen([sys.executable, "-c", burner], start_new_session=True) for _ in range(8)]
    yield procs
    for proc in procs:
        proc.kill()
        proc.wait()


def test_a_right_answer_keeps_full_marks_at_load_8(load):
    source = (CHAPTER4 / "right_book_style.py").read_text()
    exercises = chapter().select(None)
    quiet = checker().check(source, exercises, name="quiet.py")
    assert quiet.score == quiet.max_score
    # Limits a few times the CPU a whole-chapter check takes: at load 8 its wall clock is several
    # times that, which a wall-clock limit would have counted against the student.
    limits = Limits.for_cpu(max(4.0, 3 * quiet.cpu_seconds))
    busy = Checker(chapter(), limits, task_seconds=limits.cpu_s)
    report = busy.check(source, exercises, name="busy.py")
    failed = [r.message for r in report.results if not r.passed]
    assert (report.score, report.status) == (report.max_score, "ok"), failed
    assert report.seconds > limits.cpu_s  # the load made it take longer than a wall-clock limit would allow
