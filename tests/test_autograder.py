"""The Gradescope autograder, end to end: build the zip, run setup.sh and run_autograder against a stand-in."""

import json
import os
import subprocess
import sys
import zipfile

import pytest

from cgfs.cli import main

from .teaching import chapter


@pytest.fixture(scope="module")
def autograder_zip(tmp_path_factory):
    path = tmp_path_factory.mktemp("build") / "autograder.zip"
    assert main(["autograder", "build", str(path), "--exercise", "4.3"]) == 0
    return path


def test_the_zip_holds_setup_run_autograder_and_a_wheel(autograder_zip):
    with zipfile.ZipFile(autograder_zip) as z:
        names = z.namelist()
        assert "setup.sh" in names and "run_autograder" in names
        wheel = [n for n in names if n.startswith("cgfs-") and n.endswith(".whl")]
        assert len(wheel) == 1
        assert z.getinfo("run_autograder").external_attr >> 16 & 0o111
        assert "--exercise 4.3" in z.read("run_autograder").decode()
        assert "mitsuba" not in z.read("setup.sh").decode().lower()


def test_setup_and_run_autograder_grade_a_submission_into_results_json(autograder_zip, tmp_path):
    root = tmp_path / "autograder"
    source = root / "source"
    source.mkdir(parents=True)
    zipfile.ZipFile(autograder_zip).extractall(source)
    for name in ("setup.sh", "run_autograder"):
        os.chmod(source / name, 0o755)
    # A fresh environment, as Gradescope's image has: setup.sh installs cgfs from the wheel into it.
    env_dir = tmp_path / "env"
    subprocess.run([sys.executable, "-m", "venv", str(env_dir)], check=True, timeout=300)
    env = {**os.environ, "CGFS_PIP": str(env_dir / "bin" / "pip"), "CGFS_NO_APT": "1"}
    setup = subprocess.run(["bash", str(source / "setup.sh")], capture_output=True, text=True, env=env, timeout=900)
    assert setup.returncode == 0, setup.stderr[-2000:]
    check = subprocess.run([str(env_dir / "bin" / "python"), "-c", "import importlib.util as u, cgfs; "
                            "print(cgfs.__file__, u.find_spec('mitsuba') is None)"],
                           capture_output=True, text=True, cwd=tmp_path, timeout=120)
    assert str(env_dir) in check.stdout and check.stdout.strip().endswith("True"), check.stdout + check.stderr

    (root / "submission").mkdir()
    (root / "submission" / "chapter4.py").write_text(chapter().mistake("cl-shadow-t-min-zero").submission_text())
    (root / "results").mkdir()
    run_env = {**os.environ, "CGFS_AUTOGRADER_ROOT": str(root), "CGFS_PYTHON": str(env_dir / "bin" / "python")}
    run = subprocess.run(["bash", str(source / "run_autograder")], capture_output=True, text=True, env=run_env,
                         cwd=tmp_path, timeout=300)
    assert run.returncode == 0, run.stderr
    results = json.loads((root / "results" / "results.json").read_text())
    assert 0 < results["score"] < 16
    assert {"score", "execution_time", "output", "tests"} <= set(results)
    acne = next(t for t in results["tests"] if t["name"] == "4.3 compute_lighting: no shadow acne")
    assert acne["status"] == "failed" and "shadow acne" in acne["output"]
    assert all(t["tags"][0] == "compute_lighting" for t in results["tests"])
    assert "sandbox" in results["output"]


def test_a_submission_folder_without_python_still_gets_results(tmp_path):
    root = tmp_path / "autograder"
    (root / "submission").mkdir(parents=True)
    (root / "submission" / "readme.txt").write_text("oops")
    from cgfs.teaching.autograder import main as autograder

    assert autograder(["--root", str(root), "--exercise", "4.3"]) == 0
    results = json.loads((root / "results" / "results.json").read_text())
    assert results["score"] == 0 and "no .py file in it (it holds readme.txt)" in results["output"]
