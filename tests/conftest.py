"""Fixtures shared by the cgfs test suite, and the ``mitsuba`` marker.

Paths to the project's files are in :mod:`tests.paths`.  Every test in a
``test_reference_*.py`` module is marked ``mitsuba`` (it runs Mitsuba 3), so
``pytest -m "not mitsuba"`` runs the core tests alone.

The suite's sandboxed children take their uids from the machine-wide pool
like any grader's (:mod:`cgfs.teaching.isolation.uid_leases`), so its xdist workers, and
graders running beside the suite, never share one.
"""

import sys
from pathlib import Path

import pytest


def pytest_sessionstart(session):
    """Under xdist, build the compiled kernel once, here, before the workers start.

    The kernel is kept in the user's cache folder (:func:`cgfs.compiled.cache_dir`), where every
    worker then finds it; without this, each worker would build its own on its first render.
    Where it is kept already this only loads it; where numba is missing it renders with numpy.
    """
    if getattr(session.config.option, "numprocesses", None) and not hasattr(session.config, "workerinput"):
        import cgfs

        scene = cgfs.Scene(spheres=(cgfs.Sphere((0.0, 0.0, 3.0), 1.0, (255.0, 0.0, 0.0)),), lights=())
        cgfs.render(scene, width=1, height=1)


def _visible_entries(folder: Path) -> set[str]:
    """The entries of ``folder`` that a command could have written (hidden ones are the tools' caches)."""
    return {p.name for p in folder.iterdir() if not p.name.startswith(".") and p.name != "__pycache__"}


@pytest.fixture(scope="session", autouse=True)
def nothing_written_in_the_current_folder():
    """The suite leaves the folder it runs in as it found it: no command writes there by default."""
    here = Path.cwd()
    before = _visible_entries(here)
    yield
    added = sorted(_visible_entries(here) - before)
    assert not added, f"the tests left {added} in {here}"


#: Test modules whose tests run on one xdist worker, one after another, and why.
ONE_WORKER = {
    # its tests count the processes and files of the jobs they start, and kill a grader midway
    "test_sandbox.py": "sandbox",
    # a session fixture builds the autograder zip once per worker and holds that building it changes
    # nothing in the checkout (so it shares its worker with the test below that writes there)
    "test_autograder.py": "checkout",
    # a module fixture grades the red-team batch once
    "test_integrity.py": "red-team-batch",
}
#: Single tests that take another group than their module's, and why.
ONE_WORKER_TESTS = {
    # grades a class laid out inside the checkout, as the README has it
    "test_a_spy_in_the_readme_workflow_finds_no_one_elses_files": "checkout",
    # sets up a second autograder image beside the first (each takes about half a minute), from a zip
    # of its own that it does not hold to the checkout
    "test_debian_12_under_pep_668_gives_a_right_answer_full_marks": "autograder-debian",
}


#: Test modules left out of the quick tier (``scripts/test.sh --quick``, marker ``slow``): sandboxed batches
#: and whole-chapter checks, stock autograder images, kernel builds, notebooks (each module over 30 s of the
#: suite's time). What they prove the full run, which CI runs, still proves.
SLOW = {"test_hostile.py", "test_autograder.py", "test_shared_machine.py", "test_integrity.py", "test_grade.py",
        "test_handins.py", "test_grading_order.py", "test_relay_channels.py", "test_kernels.py", "test_notebook.py",
        "test_teaching_diagnosis.py", "test_teaching_checks.py", "test_sandbox.py", "test_chapter2_teaching.py",
        "test_chapter3_teaching.py", "test_chapter5_teaching.py", "test_regrade.py", "test_studio.py",
        "test_stepthrough_page.py"}  # fmt: skip


def pytest_collection_modifyitems(config, items):
    for item in items:
        if item.path.name in SLOW:
            item.add_marker(pytest.mark.slow)
        if item.path.name.startswith("test_reference_"):
            item.add_marker(pytest.mark.mitsuba)
            # one process starts Mitsuba and probes its variants, not one per worker
            item.add_marker(pytest.mark.xdist_group("mitsuba"))
        elif item.originalname in ONE_WORKER_TESTS:
            item.add_marker(pytest.mark.xdist_group(ONE_WORKER_TESTS[item.originalname]))
        elif item.path.name in ONE_WORKER:
            item.add_marker(pytest.mark.xdist_group(ONE_WORKER[item.path.name]))


@pytest.fixture(scope="session")
def wheel(tmp_path_factory) -> Path:
    """cgfs's wheel, built once per worker from a copy of the checkout, so the build leaves nothing here.

    Tests that use it are marked ``xdist_group("wheel")``, so one worker builds it.
    """
    import shutil
    import subprocess

    root = Path(__file__).resolve().parent.parent
    source = tmp_path_factory.mktemp("source")
    for name in ("pyproject.toml", "README.md"):
        shutil.copy2(root / name, source / name)
    for folder in ("cgfs", "reference", "chapters"):
        shutil.copytree(root / folder, source / folder, ignore=shutil.ignore_patterns("__pycache__", "*.egg-info"))
    wheels = tmp_path_factory.mktemp("wheels")
    pip = [sys.executable, "-m", "pip", "wheel", "--no-deps", "--no-build-isolation", "-q", "-w", str(wheels), "."]
    done = subprocess.run(pip, cwd=source, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    (built,) = wheels.glob("cgfs-*.whl")
    return built


@pytest.fixture
def scene_file(tmp_path):
    """Write TOML text to a scene file in a temporary folder; returns its path."""

    def write(text: str, name: str = "scene.toml") -> Path:
        path = tmp_path / name
        path.write_text(text)
        return path

    return write


@pytest.fixture
def cli(capsys):
    """Run ``cgfs ARGV`` in this process: returns ``(exit status, stdout, stderr)``."""
    from cgfs.cli import main

    def run(argv):
        try:
            code = main([str(a) for a in argv])
        except SystemExit as exit_:  # argparse's errors and --help exit
            code = exit_.code
        out, err = capsys.readouterr()
        return code, out, err

    return run
