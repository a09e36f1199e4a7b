"""Batch grading: what counts as a submission, the gradebook, Gradescope's results, resuming, reuse."""

import csv
import json
import os
import signal
import subprocess
import sys
import threading
import zipfile

import pytest

from cgfs import report as html
from cgfs.teaching.checking.reuse import static_reuse
from cgfs.teaching.grading.batch import STATUSES
from cgfs.teaching.grading.discovery import discover

from .teaching import CHAPTER4, chapter

BOOK = (CHAPTER4 / "right_book_style.py").read_text()
COLUMNS = [
    "submission",
    "source",
    "student",
    "student_id",
    "email",
    "late",
    "score",
    "max_score",
    "status",
    "intersect_ray_sphere",
    "closest_intersection",
    "compute_lighting",
    "reflect_ray",
    "trace_ray",
    "mistakes",
    "duplicate_of",
    "reason",
]


def grade(*args, timeout=300):
    return subprocess.run(
        [sys.executable, "-m", "cgfs", "grade", *map(str, args)], capture_output=True, text=True, timeout=timeout
    )


#: ``cgfs grade ARGS`` as the command runs it (``python -c OBSERVED_GRADE HOLD ARGS``), printing
#: ``finished DONE TOTAL`` on stdout, flushed, each time the batch reports its progress: once at the
#: start, then after each submission, once its row is in grades.csv.  With HOLD >= 0 the batch is held
#: right after that many are finished, until Ctrl-C sets its ``stop``.
OBSERVED_GRADE = """
import sys
from cgfs.cli import main
from cgfs.teaching.grading import batch

hold = int(sys.argv[1])
real = batch.grade_batch

def observed(*args, progress=None, stop=None, **kwargs):
    def report(done, total):
        if progress:
            progress(done, total)
        print(f"finished {done} {total}", flush=True)
        if done == hold:
            stop.wait()
    return real(*args, progress=report, stop=stop, **kwargs)

batch.grade_batch = observed
sys.exit(main(["grade", *sys.argv[2:]]))
"""


def observed_grade(*args, hold=-1, **popen):
    """Start ``cgfs grade ARGS`` under :data:`OBSERVED_GRADE`, its stdout a pipe."""
    command = [sys.executable, "-c", OBSERVED_GRADE, str(hold), *map(str, args)]
    return subprocess.Popen(command, stdout=subprocess.PIPE, text=True, **popen)


def read_until(process, line):
    """Read ``process``'s stdout up to and including ``line`` (blocking); the lines read."""
    seen = []
    for got in process.stdout:
        seen.append(got.rstrip("\n"))
        if seen[-1] == line:
            return seen
    pytest.fail(f"cgfs grade ended before printing {line!r}; it printed {seen}")


def finished(lines):
    """The last count of finished submissions among ``finished DONE TOTAL`` lines."""
    return [int(line.split()[1]) for line in lines if line.startswith("finished ")][-1]


def rows(out):
    with open(out / "grades.csv", newline="", encoding="utf-8-sig") as f:
        return list(csv.DictReader(f))


def pin_records(out, names, links):
    """Remember these submissions' grade.json; returns ``kept(name)``: is it still the same record?

    cgfs grade writes every file as a new one renamed over the old, so a record written again is
    another inode however soon after, which a clock cannot tell; a hard link to each keeps its old
    inode from being reused.  The bytes must be the same too.
    """
    links.mkdir()
    before = {}
    for name in names:
        record = out / "submissions" / name / "grade.json"
        os.link(record, links / name)
        before[name] = record.read_bytes()

    def kept(name):
        record = out / "submissions" / name / "grade.json"
        return os.path.samefile(record, links / name) and record.read_bytes() == before[name]

    return kept


@pytest.fixture
def batch(tmp_path):
    """A folder as an LMS exports it: loose files, students' folders, a zip, and some that are not right."""
    folder = tmp_path / "export"
    folder.mkdir()
    (folder / "right.py").write_text(BOOK)
    (folder / "acne").mkdir()
    (folder / "acne" / "chapter4.py").write_text(chapter().mistake("cl-shadow-t-min-zero").submission_text())
    (folder / "acne" / "scratch.py").write_text("print('notes')\n")
    with zipfile.ZipFile(folder / "zipped.zip", "w") as z:
        z.writestr("work/chapter4.py", (CHAPTER4 / "right_own_helpers.py").read_text())
    (folder / "broken.py").write_text("def trace_ray(:\n")
    (folder / "empty").mkdir()
    (folder / "cheat.py").write_text("from cgfs.listing import compute_lighting\n")
    return folder


def test_a_batch_gives_a_gradebook_results_and_pages(batch, tmp_path):
    out = tmp_path / "grades"
    result = grade(batch, "--out", out, "--jobs", "2")
    assert result.returncode == 0, result.stderr
    with open(out / "grades.csv", newline="", encoding="utf-8-sig") as f:
        assert next(csv.reader(f)) == COLUMNS
    table = {r["submission"]: r for r in rows(out)}
    assert set(table) == {"right.py", "acne", "zipped.zip", "broken.py", "empty", "cheat.py"}
    assert all(r["source"] == key for key, r in table.items())
    right = table["right.py"]
    assert right["score"] == right["max_score"] == "64" and right["status"] == "graded" and right["reason"] == ""
    assert table["zipped.zip"]["score"] == "64"
    assert table["acne"]["status"] == "graded" and table["acne"]["mistakes"] == "cl-shadow-t-min-zero"
    assert table["acne"]["compute_lighting"] != "0" and table["acne"]["trace_ray"] == "0"
    assert table["broken.py"]["status"] == "error" and table["broken.py"]["score"] == "0"
    assert table["broken.py"]["reason"] == "broken.py did not load: line 1: invalid syntax (SyntaxError)"
    assert table["empty"]["status"] == "rejected" and table["empty"]["reason"] == "empty: holds no files"
    assert table["cheat.py"]["compute_lighting"] == "0"
    assert {r["status"] for r in table.values()} <= set(STATUSES)

    results = json.loads((out / "submissions" / "acne" / "results.json").read_text())
    assert {"score", "execution_time", "output", "tests"} <= set(results)
    for test in results["tests"]:
        assert {"name", "number", "score", "max_score", "status", "output", "tags", "visibility"} <= set(test)
        assert test["visibility"] in ("visible", "hidden", "after_due_date", "after_published")
        assert len(test["tags"]) == 2 and test["tags"][1].startswith("listing ")
    assert results["score"] == float(table["acne"]["score"])
    acne = next(t for t in results["tests"] if t["name"] == "4.3 compute_lighting: no shadow acne")
    assert acne["status"] == "failed" and "options.shadow_epsilon" in acne["output"]
    cheat = json.loads((out / "submissions" / "cheat.py" / "results.json").read_text())
    said = " ".join(t["output"] for t in cheat["tests"]) + cheat["output"]
    assert "No module named 'cgfs.listing'" in said and "only the student API (cgfs.errors" in said
    broken = json.loads((out / "submissions" / "broken.py" / "results.json").read_text())
    assert broken["output"].startswith("broken.py did not load: line 1: invalid syntax")
    assert all("did not load" in t["output"] and "SyntaxError" not in t["output"] for t in broken["tests"])

    pages = [out / "summary.html", *(out / "submissions" / k / "feedback.html" for k in ("acne", "empty", "broken.py"))]
    for page in pages:
        text = page.read_text()
        for address in html.referenced_files(text):
            assert not html.is_external(address), address
            if not address.startswith(("#", "data:")):
                assert (page.parent / address).exists(), address
    summary = (out / "summary.html").read_text()
    assert 'href="submissions/acne/feedback.html"' in summary
    assert '<code class="nowrap">cl-shadow-t-min-zero</code>' in summary  # an id never wraps at its hyphens
    # the class at a glance: three charts drawn in the page, with the batch's own figures in their tips
    assert summary.count("<svg ") == 3 and not list(out.glob("*.png"))
    assert "<title>cl-shadow-t-min-zero: 1</title>" in summary
    assert "empty: holds no files" in summary and "invalid syntax (SyntaxError)" in summary  # the reasons
    assert "Shadow rays start at t = 0" in (out / "submissions" / "acne" / "feedback.html").read_text()
    broken = (out / "submissions" / "broken.py" / "feedback.html").read_text()
    assert broken.count("invalid syntax") == 1 and "The file graded was <code>broken.py</code>" in broken


def test_a_second_run_keeps_what_is_graded_and_regrades_only_what_changed(tmp_path):
    folder = tmp_path / "in"
    folder.mkdir()
    for k in range(3):
        (folder / f"s{k}.py").write_text(BOOK)
    out = tmp_path / "out"
    assert grade(folder, "--out", out, "--exercise", "reflect-ray").returncode == 0
    kept = pin_records(out, [f"s{k}.py" for k in range(3)], tmp_path / "before")
    (folder / "s1.py").write_text(BOOK.replace("scale(2 * dot(N, R), N)", "scale(dot(N, R), N)"))
    again = grade(folder, "--out", out, "--exercise", "reflect-ray")
    assert again.returncode == 0 and "1 graded now, 2 kept" in again.stdout
    assert kept("s0.py") and kept("s2.py") and not kept("s1.py")
    table = rows(out)
    assert [r["submission"] for r in table] == ["s0.py", "s1.py", "s2.py"]
    assert table[1]["mistakes"] == "rr-missing-two"


def test_a_batch_killed_midway_resumes_without_losing_or_repeating_rows(tmp_path):
    folder = tmp_path / "in"
    folder.mkdir()
    partly = "def reflect_ray(R, N):\n    return tuple(2 * N[1] * R[1] * n - r for n, r in zip(N, R))\n"
    # past every task's alarm: only the submission's time limit (60 s) ends it, or it stops itself at 120 s
    stuck = (
        "import time\ndef reflect_ray(R, N):\n    end = time.monotonic() + 120\n"
        "    while time.monotonic() < end:\n        try:\n            time.sleep(1)\n"
        "        except BaseException:\n            pass\n"
    )
    for k in range(6):
        (folder / f"s{k}.py").write_text(stuck if k == 3 else partly if k % 2 else BOOK)
    out = tmp_path / "out"
    args = [folder, "--out", out, "--exercise", "reflect-ray"]
    # one at a time, in order: s0 to s2 are finished when s3 starts, and nothing finishes after
    process = observed_grade(*args, "--jobs", "1", stderr=subprocess.DEVNULL)
    try:
        read_until(process, "finished 3 6")  # s2's row is in grades.csv; s3 is being graded
    finally:
        process.send_signal(signal.SIGKILL)
        process.wait(timeout=30)
        process.stdout.close()
    done_before = sorted(p.parent.name for p in out.glob("submissions/*/grade.json"))
    assert done_before == ["s0.py", "s1.py", "s2.py"]
    assert [r["submission"] for r in rows(out)] == done_before  # the gradebook holds exactly what was finished
    kept = pin_records(out, done_before, tmp_path / "before")
    (folder / "s3.py").write_text(partly)  # s3 has no record, so it is graded whatever it holds: now it ends
    again = grade(*args)
    assert again.returncode == 0, again.stderr
    assert "3 graded now, 3 kept" in again.stdout
    table = rows(out)
    assert sorted(r["submission"] for r in table) == [f"s{k}.py" for k in range(6)]  # each once
    assert all(kept(name) for name in done_before)  # not graded again
    assert not list(out.rglob("*.tmp"))


def test_ctrl_c_stops_the_batch_writes_what_is_done_and_the_rerun_matches_an_uninterrupted_run(tmp_path):
    folder = tmp_path / "in"
    folder.mkdir()
    slow = (  # a second's sleep at its first call, then a formula that is right only for some rays
        "import time\nSLEPT = []\ndef reflect_ray(R, N):\n    SLEPT or SLEPT.append(time.sleep(1))\n"
        "    return tuple(2 * N[1] * R[1] * n - r for n, r in zip(N, R))\n"
    )
    for k in range(6):
        (folder / f"s{k}.py").write_text(slow if k % 2 else BOOK)
    args = [str(folder), "--jobs", "2", "--exercise", "reflect-ray"]
    out = tmp_path / "out"
    # held once the first is finished, so at most the other job's submission finishes after it
    process = observed_grade(*args, "--out", out, hold=1, stderr=subprocess.PIPE)
    printed = []
    try:
        printed += read_until(process, "finished 1 6")
        process.send_signal(signal.SIGINT)
        process.wait(timeout=10)  # stopped within 10 s, or this raises
    finally:
        process.kill()
        printed += process.stdout.read().splitlines()
        stderr = process.stderr.read()
        process.stdout.close()
        process.stderr.close()
    assert process.returncode == 130, stderr
    assert "Traceback" not in stderr and "interrupted" in stderr and "run the same command again" in stderr
    done = sorted(p.parent.name for p in out.glob("submissions/*/grade.json"))
    assert len(done) in (1, 2) and [r["submission"] for r in rows(out)] == done
    assert finished(printed) == len(done)  # what the batch said was finished, no more
    assert "The batch was stopped before" in (out / "summary.html").read_text()
    again = grade(*args, "--out", out)
    assert again.returncode == 0, again.stderr
    whole = tmp_path / "whole"
    assert grade(*args, "--out", whole).returncode == 0
    assert (out / "grades.csv").read_bytes() == (whole / "grades.csv").read_bytes()


def test_sandbox_interrupt_kills_the_running_child_and_starts_no_new_one(monkeypatch):
    from concurrent.futures import ThreadPoolExecutor

    from cgfs.teaching.isolation import sandbox, supervisor

    class Live(dict):
        """The sandbox's register of running children, which says when one is entered."""

        def __init__(self):
            super().__init__()
            self.entered = threading.Event()

        def __setitem__(self, pid, proc):
            super().__setitem__(pid, proc)
            self.entered.set()

    live = Live()
    monkeypatch.setattr(supervisor, "_live", live)
    limits = sandbox.Limits(timeout_s=60, cpu_s=60)
    with ThreadPoolExecutor(1) as pool:
        python = os.path.realpath(sys.executable)  # the sandbox mounts the interpreter itself, not a venv's link
        running = pool.submit(sandbox.run, [python, "-c", "import time; time.sleep(50)"], b"", limits)
        assert live.entered.wait(60)  # the child has started: interrupt() is to kill it
        (child,) = live.values()
        sandbox.interrupt()
        try:
            with pytest.raises(sandbox.Interrupted):
                running.result(timeout=30)  # it sleeps 50 s
            assert child.returncode == -signal.SIGKILL  # killed, not waited for
            with pytest.raises(sandbox.Interrupted):
                sandbox.run([os.path.realpath(sys.executable), "-c", "pass"], b"", limits)
        finally:
            sandbox.resume()
    assert not live  # no child is left registered
    assert sandbox.run([os.path.realpath(sys.executable), "-c", "pass"], b"", limits).status == "ok"


def test_discovery_of_folders_and_zips(tmp_path):
    (tmp_path / "two").mkdir()
    (tmp_path / "two" / "a.py").write_text("def reflect_ray(R, N):\n    return R\n")
    (tmp_path / "two" / "b.py").write_text("x = 1\n")
    (tmp_path / "tie").mkdir()
    (tmp_path / "tie" / "a.py").write_text("x = 1\n")
    (tmp_path / "tie" / "b.py").write_text("y = 2\n")
    with zipfile.ZipFile(tmp_path / "bomb.zip", "w", zipfile.ZIP_DEFLATED) as z:
        z.writestr("chapter4.py", b"#" * 60_000_000)
    (tmp_path / "bad.zip").write_bytes(b"not a zip")
    (tmp_path / "latin.py").write_bytes("# caf\xe9\n".encode("latin-1"))
    (tmp_path / "two.py").write_text(BOOK)
    found = {s.key: s for s in discover([tmp_path]).submissions}
    assert found["two"].file == "a.py" and found["two"].code is not None
    assert "2 .py files (" in found["tie"].reason and ") and none named chapter4.py" in found["tie"].reason
    assert "too large" in found["bomb.zip"].reason
    assert "not a readable zip" in found["bad.zip"].reason
    assert "not UTF-8" in found["latin.py"].reason
    assert found["two.py"].code == BOOK


@pytest.mark.parametrize(
    "source, reused",
    [
        ("from cgfs.listing import trace_ray\n", {"trace_ray"}),
        ("import cgfs.listing as L\ndef reflect_ray(R, N):\n    return L.reflect_ray(R, N)\n", {"reflect_ray"}),
        (
            "import cgfs\ndef intersect_ray_sphere(O, D, s):\n    return cgfs.listing.intersect_ray_sphere(O, D, s)\n",
            {"intersect_ray_sphere"},
        ),
        (
            "import importlib\ndef _h():\n    return importlib.import_module('cgfs.fast')\n"
            "def trace_ray(O, D, a, b, r, scene, options):\n    return _h()\n",
            {"trace_ray"},
        ),
        (
            "import inspect, cgfs.vector\ndef compute_lighting(P, N, V, s, scene, options):\n"
            "    return inspect.getsource(cgfs.vector)\n",
            {"compute_lighting"},
        ),
        ("from cgfs.vector import dot\nfrom cgfs.scene import PointLight\nimport cgfs\n" + BOOK, set()),
        (
            "from cgfs.listing import closest_intersection\n" + BOOK.split("def compute_lighting")[0],
            {"closest_intersection"},
        ),
    ],
)
def test_reuse_of_cgfs_s_own_functions_is_found_in_the_source(source, reused):
    assert set(static_reuse(source)) == reused


def test_reuse_is_followed_through_a_chain_of_two_thousand_helpers_and_a_huge_file_is_not_read():
    # Each helper is tainted only by the one written after it: the note follows the whole chain, walking
    # each statement once, and a file past the size the note reads gets no note at all.
    links = "".join(f"f{k} = lambda *a: f{k - 1}(*a)\n" for k in range(2000, 0, -1))
    source = "def reflect_ray(R, N):\n    return f2000(R, N)\n" + links + "from cgfs.listing import trace_ray as f0\n"
    assert static_reuse(source) == {"reflect_ray": "imports trace_ray from cgfs.listing"}
    assert static_reuse(source.replace("from cgfs.listing", "from cgfs.vector")) == {}
    padding = "# " + "x" * 98 + "\n"
    huge = "from cgfs.listing import trace_ray\n" + padding * 2100  # past the 200 KB the note reads
    assert static_reuse(huge) == {}


def test_bad_input_to_grade_is_one_line_and_exit_2(tmp_path):
    (tmp_path / "file").write_text("x")
    for args, words in [
        ([tmp_path / "missing", "--out", tmp_path / "o"], "no such file or folder"),
        ([CHAPTER4 / "right_book_style.py", "--out", tmp_path / "file"], "not a folder"),
        ([CHAPTER4 / "right_book_style.py", "--out", tmp_path / "o", "--jobs", "0"], "from 1 to 64"),
        ([CHAPTER4 / "right_book_style.py", "--out", tmp_path / "o", "--exercise", "x"], "no exercise 'x'"),
    ]:
        result = grade(*args)
        assert result.returncode == 2, args
        assert words in result.stderr and len(result.stderr.strip().splitlines()) == 1
    assert not (tmp_path / "o").exists()
