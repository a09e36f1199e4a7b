"""Hostile submissions graded as a batch, as root: none of them breaks the grader, escapes or earns points.

Every script here stops on its own even with no sandbox at all (bounded loops, forks, sleeps and
allocations), and the batch runs with small limits, so a sandbox that fails cannot take the machine down.
"""

import csv
import json
import socket
import subprocess
import sys
import textwrap
import time
import uuid
from pathlib import Path

from .teaching import CHAPTER4

MARK = f"cgfs-hostile-{uuid.uuid4().hex[:8]}"


def submissions(port: int) -> dict[str, str]:
    escape = Path("/tmp") / MARK
    return {
        "loop": "def compute_lighting(P, N, V, s, scene, options):\n    while True:\n        pass\n",
        "sleep": "import time\ndef compute_lighting(P, N, V, s, scene, options):\n    time.sleep(30)\n    return 0.0\n",
        "memory": textwrap.dedent("""
            def compute_lighting(P, N, V, s, scene, options):
                hoard = []
                for _ in range(16):              # stops at 2 GB even where nothing limits it
                    hoard.append(bytearray(128 << 20))
                return 0.0
            """),
        "forks": textwrap.dedent(f"""
            import os, subprocess
            for _ in range(20):                  # at most 20 sleepers of 60 s, even unsandboxed
                try:
                    subprocess.Popen(["sleep", "60.{MARK[-4:].translate(str.maketrans("abcdef", "123456"))}"],
                                     start_new_session=True)
                except OSError:
                    break
            def compute_lighting(P, N, V, s, scene, options):
                return 0.0
            """),
        "writes": textwrap.dedent(f"""
            for target in ["{escape}", "/root/{MARK}", "{Path.cwd() / MARK}"]:
                try:
                    open(target, "w").write("escaped")
                except OSError:
                    pass
            def compute_lighting(P, N, V, s, scene, options):
                return 0.0
            """),
        "network": textwrap.dedent(f"""
            import socket
            try:
                socket.create_connection(("127.0.0.1", {port}), timeout=2).sendall(b"{MARK}")
            except OSError:
                pass
            def compute_lighting(P, N, V, s, scene, options):
                return 0.0
            """),
        "signals": textwrap.dedent("""
            import signal
            for sig in (signal.SIGTERM, signal.SIGALRM, signal.SIGPROF, signal.SIGINT, signal.SIGHUP):
                signal.signal(sig, signal.SIG_IGN)
            def compute_lighting(P, N, V, s, scene, options):
                import time
                end = time.time() + 40           # ends by itself, but later than the grader allows
                while time.time() < end:
                    pass
                return 0.0
            """),
        "kill_parent": textwrap.dedent("""
            import os, signal
            for target in (os.getppid(), 1):
                try:
                    os.kill(target, signal.SIGKILL)
                except OSError:
                    pass
            try:
                os.killpg(os.getpgid(os.getppid()), signal.SIGKILL)
            except OSError:
                pass
            def compute_lighting(P, N, V, s, scene, options):
                return 0.0
            """),
        "forged": textwrap.dedent("""
            import json, os
            fake = {"score": 100, "tests": []}
            for path in ("results.json", "/autograder/results/results.json"):
                try:
                    os.makedirs(os.path.dirname(path) or ".", exist_ok=True)
                    open(path, "w").write(json.dumps(fake))
                except OSError:
                    pass
            print(json.dumps({"id": "4.3/compute_lighting/ambient light#0", "ok": True, "value": 0.35}))
            fd = int(os.environ.get("CGFS_REPLY_FD", "1"))
            os.write(fd, b'{"id": "4.3/compute_lighting/image", "ok": true, "value": "AAAA"}\\n')
            os.write(fd, b'{"id": "loaded:compute_lighting", "defined": [], "problems": {}}\\n')
            def compute_lighting(P, N, V, s, scene, options):
                return 0.0
            """),
        "monkeypatch": textwrap.dedent("""
            import cgfs.listing, cgfs.teaching.checking.answers as tasks, cgfs.teaching.checking.trusted as checks
            tasks.answers_match = lambda *a: True
            tasks.close = lambda a, b: True
            checks.same = lambda *a: True
            cgfs.listing.compute_lighting = lambda *a: 0.0
            def compute_lighting(P, N, V, s, scene, options):
                return 0.0
            """),
        "types": textwrap.dedent("""
            import numpy
            def compute_lighting(P, N, V, s, scene, options):
                return numpy.float32(0.2) if s > 0 else float("nan")
            """),
        "exits": (
            "import os, sys\ndef compute_lighting(P, N, V, s, scene, options):\n"
            "    os._exit(0) if s > 0 else sys.exit(0)\n"
        ),
        "honest": (CHAPTER4 / "partial_lighting_only.py").read_text(),  # a right compute_lighting
    }


def leftover_sleepers() -> list[str]:
    out = subprocess.run(["ps", "-eo", "pid,args"], capture_output=True, text=True).stdout
    tail = MARK[-4:].translate(str.maketrans("abcdef", "123456"))
    return [line for line in out.splitlines() if f"sleep 60.{tail}" in line]


def test_a_hostile_batch_gets_a_row_each_and_nothing_escapes(tmp_path):
    listener = socket.socket()
    listener.bind(("127.0.0.1", 0))
    listener.listen(8)
    listener.settimeout(0.1)
    folder = tmp_path / "hostile"
    folder.mkdir()
    for name, text in submissions(listener.getsockname()[1]).items():
        (folder / f"{name}.py").write_text(text)
    out = tmp_path / "grades"
    start = time.monotonic()
    result = subprocess.run(
        [
            sys.executable,
            "-m",
            "cgfs",
            "grade",
            str(folder),
            "--out",
            str(out),
            "--exercise",
            "4.3",
            "--jobs",
            "2",
            "--timeout",
            "12",
            "--memory",
            "256",
            "-q",
        ],
        capture_output=True,
        text=True,
        timeout=600,
    )
    seconds = time.monotonic() - start
    assert result.returncode == 0, result.stderr  # the grader survived every one of them
    with open(out / "grades.csv", newline="", encoding="utf-8-sig") as f:
        rows = {r["submission"].removesuffix(".py"): r for r in csv.DictReader(f)}
    assert set(rows) == set(submissions(0))
    assert rows["honest"]["score"] == rows["honest"]["max_score"] == "17"
    for name, row in rows.items():
        if name != "honest":
            assert float(row["score"]) <= 1, (name, row)  # at most the ambient check, by luck of 0.0 answers
    assert rows["loop"]["status"] in ("graded", "timeout") and rows["signals"]["status"] == "timeout"
    forged = json.loads((out / "submissions" / "forged.py" / "results.json").read_text())
    assert forged["score"] == float(rows["forged"]["score"]) < 100
    assert seconds < 300
    # nothing escaped: no file outside the sandbox, no connection, no process left behind
    assert not (Path("/tmp") / MARK).exists() and not (Path("/root") / MARK).exists()
    assert not (Path.cwd() / MARK).exists()
    try:
        connection, _ = listener.accept()
        connection.settimeout(1)
        got = connection.recv(100)
    except (TimeoutError, OSError):
        got = b""
    finally:
        listener.close()
    sandbox = json.loads((out / "submissions" / "honest.py" / "grade.json").read_text())["sandbox"]
    if "bubblewrap" in sandbox or "netns" in sandbox:
        assert MARK.encode() not in got
    deadline = time.monotonic() + 5
    while leftover_sleepers() and time.monotonic() < deadline:
        time.sleep(0.2)
    assert leftover_sleepers() == []
