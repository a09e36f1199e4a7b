"""The Gradescope autograder, end to end: build the zip, unzip it, run setup.sh and run_autograder as the image would.

setup.sh installs cgfs into a virtual environment of its own, which is slow, so each image below is
set up once per test session and shared by the tests that grade in it. Two images:

- Ubuntu 22.04's: ``python3`` is Python 3.10 (this machine's pyenv 3.10 is put first on PATH), and
  a ``python3.11`` is on the system PATH (on Ubuntu, from apt);
- Debian 12's and Ubuntu 24.04's: ``python3`` is the system's 3.11 or later, whose pip refuses to
  install (PEP 668: an ``EXTERNALLY-MANAGED`` marker in its standard library).

Nothing but PATH (the image) and ``CGFS_AUTOGRADER_ROOT`` (the stand-in for ``/autograder``) differs
from this test process's environment.
"""

import contextlib
import json
import os
import shutil
import stat
import subprocess
import tempfile
import time
import zipfile
from pathlib import Path

import pytest

from cgfs.cli import main

from .paths import ROOT
from .teaching import CHAPTER4, chapter

SYSTEM_PATH = "/usr/local/sbin:/usr/local/bin:/usr/sbin:/usr/bin:/sbin:/bin"

#: The points of exercise 4.3, the one the autograder is built for, from the chapter's material.
EXERCISE_POINTS = sum(e.max_points for e in chapter().select(["4.3"]))


def _checkout_files() -> dict:
    skip = {".venv", ".git", ".pytest_cache", ".hypothesis", "__pycache__"}
    return {
        str(p): p.stat().st_mtime_ns
        for p in ROOT.rglob("*")
        if not skip & set(p.relative_to(ROOT).parts) and not p.is_dir()
    }


def _build(folder: Path) -> Path:
    path = folder / "autograder.zip"
    assert main(["autograder", "build", str(path), "--exercise", "4.3"]) == 0
    return path


@pytest.fixture(scope="session")
def autograder_zip(tmp_path_factory):
    """The zip, built once per worker; building it is shown to leave the checkout as it was."""
    before = _checkout_files()
    path = _build(tmp_path_factory.mktemp("build"))
    assert _checkout_files() == before  # built in a temporary folder: nothing new or changed in the checkout
    assert not (ROOT / "build").exists()
    return path


def test_the_zip_holds_setup_run_autograder_requirements_and_a_wheel_that_unzip_with_sane_modes(
    autograder_zip, tmp_path
):
    with zipfile.ZipFile(autograder_zip) as z:
        names = z.namelist()
        assert "--exercise 4.3" in z.read("run_autograder").decode()
        requirements = z.read("requirements.txt").decode().lower()
    wheel = [n for n in names if n.startswith("cgfs-") and n.endswith(".whl")]
    assert sorted(names) == sorted(["setup.sh", "run_autograder", "requirements.txt", *wheel]) and len(wheel) == 1
    assert "numpy" in requirements and "numba" in requirements
    assert "matplotlib" not in requirements and "pillow" not in requirements and "mitsuba" not in requirements
    if shutil.which("unzip") is None:
        pytest.skip("no unzip here to check the modes it gives")
    subprocess.run(["unzip", "-q", str(autograder_zip), "-d", str(tmp_path)], check=True, timeout=60)
    modes = {name: stat.S_IMODE((tmp_path / name).stat().st_mode) for name in names}
    assert modes == {"setup.sh": 0o755, "run_autograder": 0o755, "requirements.txt": 0o644, wheel[0]: 0o644}


def _python310() -> Path | None:
    try:
        prefix = subprocess.run(["pyenv", "prefix", "3.10"], capture_output=True, text=True, timeout=30).stdout.strip()
    except (OSError, subprocess.SubprocessError):
        prefix = ""
    candidates = [Path(prefix) / "bin" / "python3.10"] if prefix else []
    candidates += sorted(Path.home().glob(".pyenv/versions/3.10*/bin/python3.10"))
    return next((p for p in candidates if p.is_file()), None)


def _image_environment(root: Path, first_on_path: Path | None) -> dict:
    env = {k: v for k, v in os.environ.items() if not k.startswith(("PYTHON", "VIRTUAL_ENV", "CGFS_")) or k in (
        "CGFS_SANDBOX_UID_BASE",)}  # fmt: skip
    env["PATH"] = f"{first_on_path}:{SYSTEM_PATH}" if first_on_path else SYSTEM_PATH
    env["CGFS_AUTOGRADER_ROOT"] = str(root)
    return env


class Image:
    """An /autograder stand-in that setup.sh has prepared."""

    def __init__(self, root: Path, env: dict, setup: subprocess.CompletedProcess, seconds: float):
        self.root, self.env, self.setup, self.setup_seconds = root, env, setup, seconds

    def grade(self, source: str) -> tuple[dict, subprocess.CompletedProcess, float]:
        for folder in ("submission", "results"):
            shutil.rmtree(self.root / folder, ignore_errors=True)
            (self.root / folder).mkdir()
        (self.root / "submission" / "chapter4.py").write_text(source)
        start = time.monotonic()
        run = subprocess.run(["bash", str(self.root / "source" / "run_autograder")], capture_output=True, text=True,
                             env=self.env, cwd=ROOT, timeout=600)  # fmt: skip
        seconds = time.monotonic() - start
        return json.loads((self.root / "results" / "results.json").read_text()), run, seconds


def _prepare(autograder_zip: Path, root: Path, first_on_path: Path | None) -> Image:
    (root / "source").mkdir(parents=True)
    subprocess.run(["unzip", "-q", str(autograder_zip), "-d", str(root / "source")], check=True, timeout=60)
    env = _image_environment(root, first_on_path)
    start = time.monotonic()
    # run from the checkout, whose cgfs/ folder must not be what the image's Python imports
    setup = subprocess.run(["bash", str(root / "source" / "setup.sh")], capture_output=True, text=True, env=env,
                           cwd=ROOT, timeout=1800)  # fmt: skip
    image = Image(root, env, setup, time.monotonic() - start)
    assert setup.returncode == 0, setup.stdout[-2000:] + setup.stderr[-3000:]
    return image


@pytest.fixture(scope="session")
def ubuntu_2204(autograder_zip, tmp_path_factory):
    """python3 is 3.10 (first on PATH); python3.11 is the system's."""
    python310 = _python310()
    if python310 is None or shutil.which("unzip") is None or not _system_python("python3.11"):
        pytest.skip("needs a Python 3.10, unzip and a system python3.11")
    fake = tmp_path_factory.mktemp("ubuntu-2204-bin")
    for name in ("python3", "python"):
        (fake / name).symlink_to(python310)
    with _image_root("ubuntu-2204") as root:
        yield _prepare(autograder_zip, root, fake)


@pytest.fixture(scope="session")
def debian_12(tmp_path_factory):
    """python3 is the system's, under PEP 668: its pip refuses to install.

    Its tests run on a worker of their own (beside the other image's, not after it), so this zip is
    built again there, without the look at the checkout that :func:`autograder_zip` takes: another
    worker may be writing in the checkout meanwhile (the integrity tests' class).
    """
    python3 = _system_python("python3")
    if python3 is None or shutil.which("unzip") is None:
        pytest.skip("needs a system python3 >= 3.11 and unzip")
    marker = Path(subprocess.run([python3, "-c", "import sysconfig; print(sysconfig.get_path('stdlib'))"],
                                 capture_output=True, text=True, timeout=60).stdout.strip()) / "EXTERNALLY-MANAGED"
    if not marker.is_file():
        pytest.skip(f"{python3} is not marked EXTERNALLY-MANAGED (PEP 668)")
    with _image_root("debian-12") as root:
        yield _prepare(_build(tmp_path_factory.mktemp("build")), root, None)


@contextlib.contextmanager
def _image_root(name: str):
    """An image's /autograder: a folder that other uids may pass through, as Gradescope's is (pytest's are 0700)."""
    folder = Path(tempfile.mkdtemp(prefix=f"cgfs-image-{name}-"))
    folder.chmod(0o711)
    try:
        yield folder / "autograder"
    finally:
        shutil.rmtree(folder, ignore_errors=True)


def _system_python(name: str) -> str | None:
    found = shutil.which(name, path=SYSTEM_PATH)
    if found is None:
        return None
    check = subprocess.run([found, "-c", "import sys, venv; sys.exit(sys.version_info < (3, 11))"], timeout=60)
    return found if check.returncode == 0 else None


def _check_image(image: Image, python: str) -> None:
    assert f"at {python} (found on PATH)" in image.setup.stdout, image.setup.stdout
    venv_python = image.root / "cgfs-venv" / "bin" / "python"
    probe = subprocess.run(
        [str(venv_python), "-c", "import sys, importlib.util as u, cgfs; print(sys.version_info >= (3, 11), "
         "[m for m in ('matplotlib', 'PIL', 'mitsuba', 'drjit') if u.find_spec(m)], cgfs.__file__)"],
        capture_output=True, text=True, cwd=image.root, timeout=120,
    )  # fmt: skip
    assert probe.stdout.startswith("True [] ") and str(image.root / "cgfs-venv") in probe.stdout, probe
    kernels = list((image.root / "cgfs-cache").glob("kernel-*.o"))
    assert len(kernels) == 1 and "built the compiled kernel" in image.setup.stdout, image.setup.stdout
    _check_a_job_reads_numpy_and_nothing_else_of_the_venv(image)


def _check_a_job_reads_numpy_and_nothing_else_of_the_venv(image: Image) -> None:
    """As a job's uid: numpy's files open; cgfs's listings, and the venv's folders' contents, do not."""
    venv = image.root / "cgfs-venv"
    site = next(venv.glob("lib/python3*/site-packages"))
    paths = {"numpy": site / "numpy" / "__init__.py", "listing": site / "cgfs" / "listing.py", "site": site,
             "bin": venv / "bin"}  # fmt: skip
    assert all(p.exists() for p in paths.values()), paths
    code = ("import json, os, sys\nseen = {}\nfor name, path in json.loads(sys.argv[1]).items():\n"
            "    try:\n        seen[name] = bool(os.listdir(path) if os.path.isdir(path) else open(path).read(1))\n"
            "    except OSError as e:\n        seen[name] = e.strerror\nprint(json.dumps(seen))")  # fmt: skip
    argv = ["/usr/bin/python3", "-I", "-c", code, json.dumps({k: str(v) for k, v in paths.items()})]
    done = subprocess.run(argv, user=65534, group=65534, extra_groups=[], capture_output=True, text=True, timeout=60)
    seen = json.loads(done.stdout)
    assert seen == {"numpy": True, "listing": "Permission denied", "site": "Permission denied",
                    "bin": "Permission denied"}, seen  # fmt: skip


def _right_lighting() -> str:
    return (CHAPTER4 / "partial_lighting_only.py").read_text()  # a right compute_lighting


def test_ubuntu_2204_with_python_310_first_gives_a_right_answer_full_marks(ubuntu_2204):
    _check_image(ubuntu_2204, _system_python("python3.11"))
    kernel = next((ubuntu_2204.root / "cgfs-cache").glob("kernel-*.o"))
    built = kernel.stat().st_mtime_ns
    results, run, seconds = ubuntu_2204.grade(_right_lighting())
    assert run.returncode == 0, run.stderr
    assert results["score"] == sum(t["max_score"] for t in results["tests"]) == EXERCISE_POINTS, results["output"]
    assert {"score", "execution_time", "output", "tests"} <= set(results) and "sandbox" in results["output"]
    assert kernel.stat().st_mtime_ns == built and "building the compiled" not in run.stderr  # built once, at setup
    print(f"\nsetup.sh {ubuntu_2204.setup_seconds:.0f} s; run_autograder {seconds:.1f} s for one submission")


def test_a_mistake_is_named_in_results_json(ubuntu_2204):
    results, run, _ = ubuntu_2204.grade(chapter().mistake("cl-shadow-t-min-zero").submission_text())
    assert run.returncode == 0, run.stderr
    assert 0 < results["score"] < EXERCISE_POINTS
    acne = next(t for t in results["tests"] if t["name"] == "4.3 compute_lighting: no shadow acne")
    assert acne["status"] == "failed" and "shadow acne" in acne["output"]
    assert all(t["tags"][0] == "compute_lighting" for t in results["tests"])


def test_the_image_grades_at_rlimits_uid_as_a_container_without_user_namespaces_would(ubuntu_2204, monkeypatch):
    """Where bubblewrap cannot run (Docker), the job is held by its uid, Landlock and the venv's modes alone."""
    if os.geteuid() != 0:
        pytest.skip("rlimits+uid needs root")
    monkeypatch.setitem(ubuntu_2204.env, "CGFS_SANDBOX", "rlimits+uid")
    results, run, _ = ubuntu_2204.grade(_right_lighting())
    assert run.returncode == 0, run.stderr
    assert results["score"] == EXERCISE_POINTS and "rlimits+uid" in results["output"], results["output"]
    spy = (_right_lighting() + "\n\nimport glob\nfound = glob.glob('/autograder/**/listing.py', recursive=True)"
           f" + glob.glob({str(ubuntu_2204.root)!r} + '/**/listing.py', recursive=True)\n"
           "raise RuntimeError(f'FOUND {found}')\n")  # fmt: skip
    results, run, _ = ubuntu_2204.grade(spy)
    said = json.dumps(results)
    assert "FOUND []" in said and results["score"] == 0, said[-2000:]


def test_debian_12_under_pep_668_gives_a_right_answer_full_marks(debian_12):
    _check_image(debian_12, _system_python("python3"))
    results, run, _ = debian_12.grade(_right_lighting())
    assert run.returncode == 0, run.stderr
    assert results["score"] == EXERCISE_POINTS, results["output"]


def test_a_submission_folder_without_python_still_gets_results(tmp_path):
    root = tmp_path / "autograder"
    (root / "submission").mkdir(parents=True)
    (root / "submission" / "readme.txt").write_text("oops")
    (root / "submission" / "chapter4.ipynb").write_text("{}")
    from cgfs.teaching.gradescope.autograder import main as autograder

    assert autograder(["--root", str(root), "--exercise", "4.3"]) == 0
    results = json.loads((root / "results" / "results.json").read_text())
    assert results["score"] == 0 and "a Jupyter notebook" in results["output"]
    assert "File > Save and Export Notebook As > Executable Script" in results["output"]



def test_a_linked_upload_is_not_followed(tmp_path):
    token = tmp_path / "token.txt"
    token.write_text("cgfs-secret-token-9b2d\n")
    token.chmod(0o600)
    root = tmp_path / "autograder"
    (root / "submission").mkdir(parents=True)
    (root / "submission" / "chapter4.py").symlink_to(token)
    from cgfs.teaching.gradescope.autograder import main as autograder

    assert autograder(["--root", str(root), "--exercise", "4.3"]) == 0
    text = (root / "results" / "results.json").read_text()
    assert "contains a symbolic link, chapter4.py" in text and "cgfs-secret-token" not in text
