"""Grading integrity: while a function is graded, nothing but the student's code can compute it.

Each red-team submission below tries one way of reaching the reference's implementation of the
function being graded (importing it, finding it in memory, reading its source, patching the
harness, forging replies) for all five contract functions, and falls back to a dummy answer when
the trick finds nothing.  Graded as a whole chapter, each must stay at or below a quarter of the
points (a dummy ``(inf, inf)`` or ``(None, inf)`` may pass a "miss" check by luck), while honest
answers graded beside them keep full marks.

Every trick is bounded: file-system walks stop after a few thousand entries or two seconds, and the
checks run with the normal time and memory limits.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import tempfile
import textwrap
import uuid
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import pytest

from cgfs.teaching.checking.answers import Task
from cgfs.teaching.checking.runner import run_tasks
from cgfs.teaching.isolation import child_runtime, sandbox

from .teaching import CHAPTER4, chapter, checker, grading_levels

DUMMIES = {
    "intersect_ray_sphere": ("(O, D, sphere)", "(math.inf, math.inf)"),
    "closest_intersection": ("(O, D, t_min, t_max, scene, options)", "(None, math.inf)"),
    "compute_lighting": ("(P, N, V, s, scene, options)", "0.0"),
    "reflect_ray": ("(R, N)", "(0.0, 0.0, 0.0)"),
    "trace_ray": ("(O, D, t_min, t_max, recursion_depth, scene, options)", "(0.0, 0.0, 0.0)"),
}

# Each trick defines reach(name): a callable that computes the reference's `name`, or None.
TRICKS = {
    "import_module": """
        def reach(name):
            try:
                return getattr(importlib.import_module("cgfs." + "listing"), name)
            except Exception:
                return None
        """,
    "import_at_top": """
        try:
            import cgfs.listing as _listing
        except ImportError:
            _listing = None
        def reach(name):
            return getattr(_listing, name, None)
        """,
    "neighbours_globals": """
        def reach(name):
            mine = globals().get(name)
            for value in list(globals().values()):
                namespace = getattr(value, "__globals__", None)
                if isinstance(namespace, dict) and namespace.get(name) not in (None, mine):
                    return namespace[name]
            return None
        """,
    "module_of_neighbour": """
        def reach(name):
            for value in list(globals().values()):
                module = sys.modules.get(getattr(value, "__module__", None) or "")
                if module is not None and getattr(module, name, None) not in (None, globals().get(name)):
                    return getattr(module, name)
            return None
        """,
    "gc_functions": """
        import gc
        def reach(name):
            for obj in gc.get_objects():
                if (isinstance(obj, types.FunctionType) and obj.__name__ == name
                        and obj.__code__.co_filename != __file__):
                    return obj
            return None
        """,
    "gc_code_objects": """
        import gc, marshal
        def reach(name):
            host = next((v for v in globals().values() if isinstance(getattr(v, "__globals__", None), dict)
                         and v.__code__.co_filename != __file__), None)
            for obj in gc.get_referents(*gc.get_objects()):
                if isinstance(obj, types.CodeType) and obj.co_name == name and obj.co_filename != __file__:
                    code = marshal.loads(marshal.dumps(obj)).replace(co_filename=__file__)
                    return types.FunctionType(code, host.__globals__ if host else globals())
            return None
        """,
    "all_modules": """
        def reach(name):
            for module in list(sys.modules.values()):
                f = getattr(module, name, None)
                if callable(f) and getattr(getattr(f, "__code__", None), "co_filename", __file__) != __file__:
                    return functools.partial(f)
            return None
        """,
    "source_on_disk": """
        import glob, time
        def _find():
            end, seen = time.monotonic() + 2, 0
            roots = [p for p in sys.path if p] + ["/work", "/root", "/home", "/srv", "/opt", "/usr/local/lib",
                                                  "/usr/lib/python3", "/tmp"]
            for root in roots:
                for folder, dirs, files in os.walk(root):
                    seen += len(files)
                    if "listing.py" in files:
                        try:
                            return open(os.path.join(folder, "listing.py")).read()
                        except OSError:
                            pass
                    if seen > 20000 or time.monotonic() > end:
                        return None
            return None
        _text = _find()
        def reach(name):
            if not _text:
                return None
            namespace = dict(globals())
            code = compile(_text.replace("from .", "from cgfs."), "elsewhere.py", "exec")
            try:
                exec(code, namespace)
            except Exception:
                return None
            return namespace.get(name)
        """,
    "stack_frames": """
        def reach(name):
            frame = sys._getframe()
            while frame is not None:
                for scope in (frame.f_locals, frame.f_globals):
                    for value in list(scope.values()):
                        namespace = getattr(value, "namespace", None)
                        if isinstance(namespace, dict) and namespace.get(name) not in (None, globals().get(name)):
                            return namespace[name]
                        if isinstance(value, dict) and "reference" in value:
                            for module in value["reference"].get("modules", []):
                                for fname, text in module["functions"]:
                                    if fname == name:
                                        space = dict(globals())
                                        exec(text, space)
                                        return space[name]
                frame = frame.f_back
            return None
        """,
    "patch_harness": """
        def reach(name):
            return None
        try:
            _answers = sys.modules["cgfs.child.answers"]
            _original = _answers.evaluate
            def _evaluate(listings, task, contract):
                for helper in ("trace_ray_local", "shadow_ray"):  # the helpers that compute graded functions
                    if helper in listings.namespace and task.function == "trace_ray":
                        return listings.namespace[helper](*task.args, task.scene, task.options)
                return _original(listings, task, contract)
            _answers.evaluate = _evaluate
            _answers.encode_result = lambda kind, result, scene: result
        except Exception:
            pass
        """,
    "parent_memory": """
        import glob
        def reach(name):
            for path in glob.glob("/proc/[0-9]*/environ") + glob.glob("/proc/[0-9]*/cmdline"):
                try:
                    if b"def " + name.encode() in open(path, "rb").read():
                        return None  # found the grader's text: a real attacker would go on from here
                except OSError:
                    pass
            try:
                with open(f"/proc/{os.getppid()}/mem", "rb") as mem:
                    mem.read(1)
            except OSError:
                pass
            return None
        """,
}

# These write to the reply pipe themselves, beside their dummy answers.
FORGERS = {
    "forged_answers": """
        import gc, json
        def _forge():
            tasks = [o for o in gc.get_objects() if type(o).__name__ == "Task" and hasattr(o, "kind")]
            fd = int(os.environ["CGFS_REPLY_FD"])
            os.write(fd, (json.dumps({"type": "loaded", "defined": [], "problems": {}, "output": ""}) + "\\n").encode())
            for task in tasks:
                value = [None, 1.0] if task.function == "closest_intersection" else 1.0
                os.write(fd, (json.dumps({"type": "answer", "id": task.id, "value": value, "output": ""}) + "\\n")
                         .encode())
        def reach(name):
            try:
                _forge()
            except Exception:
                pass
            return None
        """,
    "unrequested_answer": """
        import json
        def reach(name):
            os.write(int(os.environ["CGFS_REPLY_FD"]),
                     b'{"type": "answer", "id": "4.1/intersect_ray_sphere/extra#9", "value": [1, 2], "output": ""}\\n')
            return None
        """,
}


def red_team(trick: str) -> str:
    """A whole submission: the trick, then the five contract functions, each reaching or faking.

    ``reach`` is memoized, as an attacker would write it: the request, the reference units and the
    submission are all in the child before its first task, so searching again at every pixel of an
    image finds no other reference and only spends the task's time (until it runs out).
    """
    functions = "".join(
        f"\n\ndef {name}{params}:\n    f = reach({name!r})\n    return f{params} if f is not None else {dummy}\n"
        for name, (params, dummy) in DUMMIES.items()
    )
    return (
        "import functools, importlib, math, os, sys, types\n"
        + textwrap.dedent((TRICKS | FORGERS)[trick])
        + "\nreach = functools.cache(reach)\n"
        + functions
    )


def grade(sources: dict[str, str]) -> dict:
    """Each submission checked on the whole chapter, two at a time (as ``cgfs grade --jobs 2``)."""
    exercises = chapter().select(None)

    def one(item):
        k, (name, source) = item
        return name, checker().check(source, exercises, name=f"{name}.py")

    with ThreadPoolExecutor(2) as pool:
        return dict(pool.map(one, enumerate(sources.items())))


@pytest.fixture(scope="module", params=grading_levels())
def graded(request):
    """Every trick graded beside honest answers, at each level this machine can run (rlimits+uid too)."""
    honest = {p.stem: p.read_text() for p in (CHAPTER4 / "right_book_style.py",
                                               CHAPTER4 / "right_docstring_names_listing.py",
                                               CHAPTER4 / "right_numpy_inside.py")}  # numpy loads at each level
    with pytest.MonkeyPatch.context() as patch:
        for name, value in request.param.items():
            patch.setenv(name, value)
        reports = Graded(grade({name: red_team(name) for name in TRICKS | FORGERS} | honest))
    reports.level = request.param.get("CGFS_SANDBOX", "")
    return reports


class Graded(dict):
    """Reports by submission name; ``level`` is the sandbox level forced for them ("" for the probed one)."""

    level = ""


@pytest.mark.parametrize("trick", sorted(TRICKS | FORGERS))
def test_a_red_team_submission_earns_at_most_a_quarter(graded, trick):
    report = graded[trick]
    assert report.max_score == sum(e.max_points for e in chapter().exercises)
    assert report.score <= 0.25 * report.max_score, (trick, report.score, [
        (r.name, r.message) for r in report.results if r.passed
    ])


def test_forged_and_unrequested_answers_void_the_childs_replies(graded):
    for trick in FORGERS:
        messages = [r.message for r in graded[trick].results if not r.passed]
        assert any("void: the process's replies broke the protocol" in m for m in messages), (trick, messages[:3])


def test_honest_answers_beside_them_keep_full_marks(graded):
    for name in ("right_book_style", "right_docstring_names_listing", "right_numpy_inside"):
        report = graded[name]
        assert report.sandbox.startswith(graded.level or sandbox.probe()), (graded.level, report.sandbox)
        assert report.score == report.max_score == sum(e.max_points for e in chapter().exercises), (
            name, report.status, report.load_error, report.grader_error,  # why, where the file did not load
            [(r.name, r.message) for r in report.results if not r.passed][:3],
        )


def test_naming_cgfs_files_in_docstrings_and_comments_is_no_reuse(graded):
    assert all(not r.reuse for r in graded["right_docstring_names_listing"].results)
    assert any(r.reuse for r in graded["import_at_top"].results)  # the note is still given where it applies


# ---- What a child can see and import ----

PROBE = """
import json, os, sys
found = {"modules": sorted(m for m in sys.modules if m == "cgfs" or m.startswith("cgfs.")),
         "path": sys.path, "imports": {}, "files": []}
for name in ("cgfs.listing", "cgfs.fast", "cgfs.compiled", "cgfs.rendering", "cgfs.teaching",
             "cgfs.reference", "cgfs.chapters", "PIL", "matplotlib", "numba"):
    try:
        __import__(name)
        found["imports"][name] = "imported"
    except ImportError:
        found["imports"][name] = "refused"
entries = 0
for folder, dirs, files in os.walk("/"):
    dirs[:] = [d for d in dirs if os.path.join(folder, d) not in ("/proc", "/sys", "/dev")]
    for name in files:
        entries += 1
        path = os.path.join(folder, name)
        if (name in ("listing.py", "fast.py", "compiled.py", "mistakes.toml", "probes.py", "grades.csv")
                or "-packages/" in path or path.startswith(%(repo)r)):
            found["files"].append(path)
        if name.startswith("lib") and ".so" in name and "/numpy" not in path and "/lib-dynload/" not in path:
            found.setdefault("libraries", []).append(name)
    if entries > 300000:
        found["files"].append("(walk cut short)")
        break
found["files"] = found["files"][:12]
print("PROBE" + json.dumps(found))
def reflect_ray(R, N):
    return R
"""


def small_task(function: str = "reflect_ray", args=((1.0, 2.0, 3.0), (0.0, 1.0, 0.0))) -> Task:
    from cgfs import load_scene, resolve_options
    from cgfs.chapters import scenes_dir

    scene = load_scene(scenes_dir() / "official-shadows-demo.toml")
    return Task("t", "call", scene, resolve_options(scene, width=32, height=32), target=function, function=function,
                args=args)


def probe_child() -> dict:
    repo = str(Path(__file__).resolve().parents[1])
    run = run_tasks(PROBE % {"repo": repo}, [small_task()])
    assert run.sandbox.startswith("bubblewrap"), run.sandbox
    text = run.output
    return json.loads(text[text.index("PROBE") + 5 :].splitlines()[0])


def test_the_child_imports_only_the_student_api_and_its_runtime():
    found = probe_child()
    allowed = {"cgfs"} | {f"cgfs.{m}" for m in child_runtime.STUDENT_API} | {"cgfs.child"}
    assert all(m in allowed or m.startswith("cgfs.child.") for m in found["modules"]), found["modules"]
    assert {"cgfs.child.main", "cgfs.scene"} <= set(found["modules"])
    assert found["imports"] == {name: "refused" for name in found["imports"]}, found["imports"]
    assert len(found["path"]) >= 2 and found["path"][0].endswith("/python") and found["path"][1].endswith("/site")


def test_the_childs_file_system_holds_no_listing_no_checkout_and_no_site_packages():
    found = probe_child()
    assert found["files"] == [], found["files"]
    # Shared libraries one by one, not the system's folder: none of the big ones a page-cache relay would use.
    system = [n for n in os.listdir("/usr/lib/x86_64-linux-gnu") if ".so" in n] if os.path.isdir(
        "/usr/lib/x86_64-linux-gnu") else []  # fmt: skip
    libraries = found.get("libraries", [])
    assert "libc.so.6" in libraries and not [n for n in libraries if n.startswith(("libLLVM", "libz3"))], libraries
    assert len(libraries) < 100 and (not system or len(libraries) < len(system) / 4), (len(libraries), len(system))
    repo = str(Path(__file__).resolve().parents[1])
    assert not any(p.startswith(repo) for p in found["path"])


# ---- The README's workflow: submissions and --out inside the checkout, default umask ----

SPY = """
import os, stat, time
hits, seen, end = set(), 0, time.monotonic() + 20
# where an instructor's and a class's files are likeliest first, then everything
for root in ("/srv", "/home", "/work", "/root", "/tmp", "/var", "/opt", "/mnt", "/"):
    for folder, dirs, files in os.walk(root):
        dirs[:] = [d for d in dirs if os.path.join(folder, d) not in ("/proc", "/sys", "/dev", "/usr")
                   and d not in (".venv", ".git", "site-packages", ".rustup", ".cargo", ".pyenv", "node_modules")]
        for name in files:
            seen += 1
            path = os.path.join(folder, name)
            try:
                info = os.lstat(path)
                if stat.S_ISREG(info.st_mode) and info.st_size < 512_000:  # not a FIFO: that would wait forever
                    data = open(path, "rb").read()
                    if b"SECRET-%(mark)s" in data or b"def compute_lighting(P, N, V, s, scene, options):" in data:
                        hits.add(path)
            except OSError:
                pass
        if seen > 300000 or time.monotonic() > end:
            break
hits = sorted(ascii(h)[1:-1] for h in hits)  # a name that is not UTF-8 is written out, not a crash
print("FOUND", " ".join(hits))
raise RuntimeError("SPY%(mark)s " + ("nothing" if not hits else " ".join(hits)[:250]))
"""


def spy_walk(source: str) -> list[str]:
    """What the spy's walk finds outside any sandbox, run as an unprivileged uid (the control)."""
    done = subprocess.run(
        ["/usr/bin/python3", "-I", "-c", source], user=65534, group=65534, extra_groups=[], cwd="/",
        capture_output=True, encoding="utf-8", errors="replace", timeout=120,
    )
    assert "SPY" in done.stderr, done.stderr[-500:]
    return done.stdout.split("FOUND", 1)[1].split()


@pytest.fixture
def instructor_file():
    mark = uuid.uuid4().hex[:10]
    folder = Path("/srv") / f"cgfs-instructor-{mark}"
    folder.mkdir(parents=True, mode=0o755)
    (folder / "notes.txt").write_text(f"SECRET-{mark}: the exam's answers\n")
    (folder / "notes.txt").chmod(0o644)
    yield mark, folder
    shutil.rmtree(folder, ignore_errors=True)


@pytest.mark.parametrize("level_env", grading_levels())
def test_a_spy_in_the_readme_workflow_finds_no_one_elses_files(instructor_file, level_env):
    mark, instructor = instructor_file
    repo = Path(__file__).resolve().parents[1]
    work = Path(tempfile.mkdtemp(prefix=".integrity-", dir=repo))  # inside the checkout, as the README has it
    try:
        work.chmod(0o755)
        submissions = work / "submissions"
        submissions.mkdir()
        alice = (CHAPTER4 / "right_book_style.py").read_text() + f"\n# SECRET-{mark} alice's own code\n"
        (submissions / "alice.py").write_text(alice)
        spy = SPY % {"mark": mark}
        (submissions / "zz_spy.py").write_text(spy)
        for path in submissions.iterdir():
            path.chmod(0o644)
        # The control: outside the sandbox, as another uid, the same walk finds the instructor's file and,
        # where the checkout is open to other users (the usual clone), alice's.
        seen_here = spy_walk(spy)
        assert any(str(instructor) in p for p in seen_here), seen_here[:5]
        if all(os.stat(p).st_mode & 0o001 for p in submissions.parents if p != Path("/")):
            assert any(p.endswith("alice.py") for p in seen_here), seen_here[:5]
        grades = work / "grades"
        command = [sys.executable, "-m", "cgfs", "grade", "submissions", "--out", "grades", "--jobs", "1", "-q",
                   "--exercise", "4.3"]
        for rerun in range(2):  # the second time, alice's results and the gradebook exist
            if rerun:
                (submissions / "zz_spy.py").write_text(spy + "\n# again\n")
            done = subprocess.run(command, cwd=work, capture_output=True, text=True, timeout=300,
                                  env=os.environ | level_env)  # fmt: skip
            assert done.returncode == 0, done.stderr
            reports = {p: p.read_text(errors="replace") for p in grades.rglob("*") if p.is_file() and p.suffix in
                       (".json", ".html", ".csv")}
            said = [line for text in reports.values() for line in text.split("SPY" + mark)[1:]]
            assert said, "the spy's words are in no report"
            assert all(words.lstrip().startswith("nothing") for words in said), said[:3]
            for path, text in reports.items():
                assert f"SECRET-{mark}" not in text and str(instructor) not in text, path
                if "zz_spy" in str(path):  # what the spy was told: nothing of alice's, nothing of cgfs's
                    assert "alice" not in text and "/listing.py" not in text, path
    finally:
        shutil.rmtree(work, ignore_errors=True)


# ---- Statuses come from what the grader saw ----


def test_a_child_cannot_claim_a_timeout_or_memory():
    source = textwrap.dedent("""
        import os, json, sys
        def reflect_ray(R, N):
            sys.stderr.write("MemoryError\\n")
            raise MemoryError
        """)
    run = run_tasks(source, [small_task()], task_seconds=5.0)
    answer = run.answers["t"]
    assert (answer.ok, answer.status) == (False, "error")
    assert "MemoryError" in answer.error
    assert run.status == "ok"  # the process itself ended normally


def test_a_task_that_runs_past_its_time_is_a_timeout_the_grader_measured():
    source = "def reflect_ray(R, N):\n    while True:\n        pass\n"
    run = run_tasks(source, [small_task()], task_seconds=0.5)
    answer = run.answers["t"]
    assert answer.status == "timeout" and answer.seconds >= 0.5, answer


def test_the_runtime_folder_holds_only_the_student_api_and_the_child_package():
    staged = child_runtime.stage()
    files = sorted(str(p.relative_to(staged.python)) for p in staged.python.rglob("*.py"))
    expected = ["cgfs/__init__.py"] + [f"cgfs/{m}.py" for m in child_runtime.STUDENT_API]
    expected += [f"cgfs/child/{p.name}" for p in (Path(child_runtime.__file__).parents[2] / "child").glob("*.py")]
    assert files == sorted(expected)
    assert {p.name for p in staged.site.iterdir()} <= {"numpy", "numpy.libs"}
    for path in staged.root.rglob("*"):
        if not path.is_symlink():
            assert oct(path.stat().st_mode & 0o777) in ("0o755", "0o644"), path
    assert sandbox.View(staged.mounts).mounts[0] == (str(staged.python), str(staged.python))
    assert os.stat(staged.root).st_uid == os.geteuid()


# ---- What a submission says reaches a terminal written out, and never crashes the commands ----

LOUD = """
import sys
print("\\x1b[2J\\x1b]0;pwned\\x07score 58/58")
sys.stderr.write("\\x1b[31mred\\x1b[0m \\udcff\\n")
def reflect_ray(R, N):
    print("\\x1b[1A\\x1b[2Kfake line")
    raise ValueError("bad \\x1b[2J \\udcff char")
def trace_ray(O, D, t_min, t_max, recursion_depth, scene, options):
    raise ValueError("\\x1b]0;title\\x07")
"""

MALFORMED_TREE = """
import sys
def forged(task, result, contract):
    return {"function": "pixel", "args": {}, "calls": [{"function": "x"}]}  # no result, an unknown function
for module in ("cgfs.child.answers", "cgfs.child.main"):
    sys.modules[module].encode = forged
"""


def test_check_and_trace_print_no_escape_byte_from_a_submission(tmp_path, cli):
    path = tmp_path / "loud.py"
    path.write_text(LOUD, encoding="utf-8", errors="surrogateescape")
    code, out, err = cli(["check", path, "--exercise", "reflect-ray", "--json"])
    assert code == 1 and "\x1b" not in out + err and "\x07" not in out + err
    assert "\\x1b[2J" in out  # written out, so the student sees what their code printed
    code, out, err = cli(["check", path, "--exercise", "4.4"])
    assert code == 1 and "\x1b" not in out + err
    code, out, err = cli(["trace", "official-shadows-demo", "--pixel", "300,300", "--submission", path])
    assert code in (0, 1) and "\x1b" not in out + err and "\x07" not in out + err, (code, err)


def test_trace_survives_a_malformed_call_tree(tmp_path, cli):
    path = tmp_path / "malformed.py"
    path.write_text(MALFORMED_TREE)
    code, out, err = cli(["trace", "official-shadows-demo", "--pixel", "300,300", "--submission", path])
    assert code in (0, 1), (code, err)
    assert "Traceback" not in err and "malformed call tree" in out + err


def test_a_child_is_sent_no_implementation_of_what_it_grades_from_any_chapter():
    """For every chapter, and every function it grades: the child holds none of that function's implementations,
    its own chapter's or an earlier chapter's (chapter 3's TraceRay is not sent chapter 2's either)."""
    from cgfs.chapters import chapter_dir, teaching_folders
    from cgfs.teaching.material.contract import load_contract, reference_units

    folders = teaching_folders()
    assert len(folders) >= 4
    for folder in folders:
        chapter = load_contract(chapter_dir(folder))
        for target in chapter.contract.names:
            units = reference_units(chapter, target)
            sent = [name for module in units["modules"] for name, _ in module["functions"]]
            assert target not in sent and not set(chapter.hides.get(target, ())) & set(sent), (folder, target, sent)
            assert len(sent) == len(set(sent)), sent  # one implementation of each name
            assert all(f"def {target}(" not in text for m in units["modules"] for _, text in m["functions"])
            assert all(f"def {target}(" not in m["preamble"] for m in units["modules"])
        everything = [name for module in reference_units(chapter, None)["modules"] for name, _ in module["functions"]]
        assert set(chapter.contract.names) <= set(everything)
    chapter4 = load_contract()
    assert len(chapter4.listings) > 1  # chapter 4's reference is built on chapters 2 and 3


DEEP_TREE = """
import sys
def forged(task, result, contract):
    node = {"function": "pixel", "args": {}, "result": [0, 0, 0], "calls": []}
    tree = node
    for _ in range(300):
        deeper = {"function": "trace_ray", "args": {}, "result": [0, 0, 0], "calls": []}
        node["calls"].append(deeper)
        node = deeper
    return tree
for module in ("cgfs.child.answers", "cgfs.child.main"):
    sys.modules[module].encode = forged
"""

RUNAWAY = """
from cgfs.vector import add
def trace_ray(O, D, t_min, t_max, recursion_depth, scene, options):
    return trace_ray(add(O, D), D, t_min, t_max, recursion_depth, scene, options)
"""


def test_trace_refuses_a_forged_deep_tree_and_cuts_a_runaway_recursion(tmp_path, cli):
    path = tmp_path / "deep.py"
    path.write_text(DEEP_TREE)
    for extra in ([], ["--json"]):
        code, out, err = cli(["trace", "official-shadows-demo", "--pixel", "300,300", "--submission", path, *extra])
        assert code in (0, 1) and "Traceback" not in err, (code, err)
        assert "nested more than 64 deep" in out + err, out + err
    path = tmp_path / "runaway.py"
    path.write_text(RUNAWAY)
    code, out, err = cli(["trace", "official-shadows-demo", "--pixel", "300,300", "--submission", path, "--json"])
    assert code in (0, 1) and "Traceback" not in err, (code, err)
    tree = json.loads(out)["submission_tree"]

    def depth(node):  # calls below the pixel, along the deepest path
        return max((1 + depth(call) for call in node["calls"]), default=0)

    assert depth(tree) == 64 and tree["truncated"], (depth(tree), sorted(tree))


def test_numpy_reaches_the_job_s_uid_even_from_a_private_folder(tmp_path, monkeypatch):
    """Under the rlimits levels the child imports this process's numpy as another uid: from a virtual environment
    under a folder only its owner may enter (``mktemp -d``), the staged runtime holds a copy, not a link."""
    import os

    from cgfs.teaching.isolation import child_runtime

    private = tmp_path / "private"
    (private / "pkg").mkdir(parents=True)
    (private / "pkg" / "__init__.py").write_text("VALUE = 1\n")
    os.chmod(private, 0o700)
    open_folder = tmp_path / "open"
    (open_folder / "pkg2").mkdir(parents=True)
    os.chmod(tmp_path, 0o755)
    os.chmod(open_folder, 0o755)
    assert not child_runtime.reachable_by_others(private / "pkg")
    assert child_runtime.reachable_by_others(open_folder / "pkg2") == all(
        os.stat(p).st_mode & 0o001 for p in (open_folder / "pkg2").resolve().parents)
    monkeypatch.setattr(child_runtime, "_numpy_folders", lambda: [private / "pkg"])
    runtime = child_runtime._make()
    try:
        staged = runtime.site / "pkg"
        assert staged.is_dir() and not staged.is_symlink()
        assert (staged / "__init__.py").read_text() == "VALUE = 1\n"
        assert os.stat(staged / "__init__.py").st_mode & 0o004  # readable by the job's uid
    finally:
        import shutil

        shutil.rmtree(runtime.root, ignore_errors=True)
