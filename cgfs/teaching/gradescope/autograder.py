"""Gradescope: the autograder zip, and what runs inside it for each submission.

``cgfs autograder build OUT.zip`` writes a zip with, at its root:

- ``setup.sh``: run once, as root, when Gradescope builds the image.  It finds
  a Python >= 3.11 (the image's ``python3``, else a ``python3.1x`` on PATH,
  else one installed with apt: Ubuntu 22.04's ``python3.11``; on Ubuntu images
  whose archive has none, the deadsnakes PPA), says which it used, and makes
  a virtual environment of its own in ``$ROOT/cgfs-venv`` (never the
  system's pip, which PEP 668 forbids on Ubuntu 24.04 and Debian 12).  Into
  it go the grading dependencies of ``requirements.txt`` and cgfs from the
  wheel; then it builds the compiled kernel once, into ``$ROOT/cgfs-cache``;
- ``run_autograder``: run for each submission; grades ``$ROOT/submission``
  into ``$ROOT/results/results.json`` with that environment's Python;
- ``requirements.txt``: cgfs's dependencies but those grading never uses
  (:data:`NOT_FOR_GRADING`: Pillow reads PNG files for ``cgfs compare``, PyYAML a Gradescope export's
  metadata for ``cgfs grade``), so the image stays small;
- ``cgfs-<version>-py3-none-any.whl``.

``$ROOT`` is ``/autograder``, or ``CGFS_AUTOGRADER_ROOT`` when set (to run the
same scripts against a stand-in folder).  The zip is built in a temporary
folder: nothing is written into the checkout.
"""

from __future__ import annotations

import argparse
import io
import json
import re
import shlex
import shutil
import subprocess
import sys
import tempfile
import zipfile
from pathlib import Path

from ...errors import CgfsError
from ...files import check_output, write_atomically

#: Dependencies of cgfs that grading never imports, left out of the autograder's environment.
NOT_FOR_GRADING = {"pillow": "reading PNG files (cgfs compare)",
                   "pyyaml": "reading a Gradescope export's metadata (cgfs grade, not the autograder)"}

SETUP_SH = r"""#!/usr/bin/env bash
# Gradescope runs this once, as root, while it builds the autograder's image.
# It makes a virtual environment of its own from a Python >= 3.11 (never the system's pip),
# installs cgfs into it and builds cgfs's compiled kernel once, into the image.
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
root="${CGFS_AUTOGRADER_ROOT:-/autograder}"
venv="$root/cgfs-venv"
cache="$root/cgfs-cache"
say() { echo "cgfs setup: $*"; }
fail() { echo "cgfs setup: error: $*" >&2; exit 1; }

recent() {  # a Python >= 3.11 at "$1"?
    "$1" -c 'import sys; sys.exit(sys.version_info < (3, 11))' >/dev/null 2>&1
}
find_python() {
    local name found
    for name in python3 python3.13 python3.12 python3.11; do
        found="$(command -v "$name" 2>/dev/null)" || continue
        if recent "$found"; then echo "$found"; return 0; fi
    done
    return 1
}
apt_install() {  # install packages with apt, as root, quietly; fails when apt cannot
    [ "$(id -u)" = 0 ] && command -v apt-get >/dev/null || return 1
    if [ -z "${apt_updated:-}" ]; then
        apt-get update -qq >/dev/null 2>&1 || true
        apt_updated=1
    fi
    DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends "$@" >/dev/null 2>&1
}

origin="found on PATH"
if ! python="$(find_python)"; then
    say "python3 is $(python3 --version 2>&1 || echo missing); cgfs needs Python >= 3.11: trying apt"
    for version in 3.13 3.12 3.11; do
        if apt_install "python$version" "python$version-venv"; then
            origin="the apt package python$version"
            break
        fi
    done
    if ! python="$(find_python)" && grep -qi '^ID=ubuntu' /etc/os-release 2>/dev/null; then
        say "this Ubuntu's archive has no Python >= 3.11: adding the deadsnakes PPA"
        if apt_install software-properties-common gpg-agent \
            && add-apt-repository -y ppa:deadsnakes/ppa >/dev/null 2>&1 && apt_updated="" \
            && apt_install python3.11 python3.11-venv; then
            origin="python3.11 from the deadsnakes PPA"
        fi
    fi
    python="$(find_python)" \
        || fail "no Python >= 3.11 here and none could be installed; put python3.11 (and python3.11-venv) in the image"
fi
say "using Python $("$python" -c 'import platform; print(platform.python_version())') at $python ($origin)"

if ! [ -x "$venv/bin/python" ]; then
    if ! "$python" -m venv "$venv" >/dev/null 2>&1; then
        rm -rf "$venv"
        minor="$("$python" -c 'import sys; print(f"{sys.version_info[0]}.{sys.version_info[1]}")')"
        apt_install "python$minor-venv" || fail "$python cannot make a virtual environment; install python$minor-venv"
        "$python" -m venv "$venv" || fail "$python cannot make a virtual environment"
    fi
fi
cd "$here"  # and every Python below runs isolated (-I): nothing of the working folder is imported
"$venv/bin/python" -I -m pip install --disable-pip-version-check --no-input -q -r "$here/requirements.txt"
"$venv/bin/python" -I -m pip install --disable-pip-version-check --no-input -q --no-deps --force-reinstall \
    "$here"/cgfs-*.whl
# Sandboxed children run as other uids: they may read numpy (the staged runtime links to it) and nothing else
# of the venv, not cgfs and its listings. The folders on the way to numpy may be passed through, not listed.
chmod -R go-rwx "$venv"
site="$("$venv/bin/python" -I -c 'import numpy, os; print(os.path.dirname(os.path.dirname(numpy.__file__)))')"
case "$site" in "$venv"/*) ;; *) fail "numpy is not inside $venv but in $site" ;; esac
folder="$site"
while [ "${#folder}" -gt 1 ]; do
    chmod go+x "$folder"
    [ "$folder" = "$venv" ] && break
    folder="$(dirname "$folder")"
done
for package in numpy numpy.libs; do [ -d "$site/$package" ] && chmod -R go+rX "$site/$package"; done
say "installed cgfs into $venv ($(du -sh "$venv" | cut -f1))"

# The compiled kernel is built once here and loaded by every run (a cache private to root).
mkdir -p -m 700 "$cache"
work="$(mktemp -d)"
scenes="$("$venv/bin/python" -I -c 'from cgfs.chapters import scenes_dir; print(scenes_dir())')"
scene="$scenes/official-shadows-demo.toml"
if CGFS_CACHE_DIR="$cache" "$venv/bin/cgfs" render "$scene" --backend compiled --size 8x8 -o "$work/kernel.png" -q; then
    say "built the compiled kernel into $cache"
else
    say "the compiled kernel could not be built here; grading renders with numpy instead"
fi
rm -rf "$work"
"""

RUN_AUTOGRADER = """#!/usr/bin/env bash
# Gradescope runs this for each submission: grade $ROOT/submission into $ROOT/results/results.json
# with the environment setup.sh made. The student's code runs in a sandboxed child process.
set -uo pipefail
root="${{CGFS_AUTOGRADER_ROOT:-/autograder}}"
export CGFS_CACHE_DIR="$root/cgfs-cache"
exec "$root/cgfs-venv/bin/python" -I -m cgfs.teaching.gradescope.autograder \\
    --root "$root" --chapter {chapter} {exercises}
"""


def build_autograder(output: Path, exercise_ids: list[str], chapter: str = "") -> Path:
    """Write the autograder zip at ``output`` (grading ``exercise_ids`` of ``chapter``, or every exercise).

    ``chapter`` is a shipped chapter's folder name (default: the default
    chapter); the zip installs cgfs itself, so only shipped chapters travel.
    """
    from ...chapters import CHAPTER, teaching_folders

    chapter = chapter or CHAPTER
    if chapter not in teaching_folders():
        raise CgfsError(f"--chapter {chapter}: an autograder carries only the chapters shipped with cgfs")
    output = check_output(output, ".zip")
    wheel_name, wheel = _wheel()
    exercises = " ".join(f"--exercise {shlex.quote(e)}" for e in exercise_ids)
    run = RUN_AUTOGRADER.format(exercises=exercises, chapter=shlex.quote(chapter))
    requirements = "".join(f"{r}\n" for r in grading_requirements(wheel))
    buffer = io.BytesIO()
    with zipfile.ZipFile(buffer, "w", zipfile.ZIP_DEFLATED) as archive:
        for name, data, mode in (
            ("setup.sh", SETUP_SH.encode(), 0o755),
            ("run_autograder", run.encode(), 0o755),
            ("requirements.txt", requirements.encode(), 0o644),
            (wheel_name, wheel, 0o644),
        ):
            archive.writestr(_member(name, mode), data)
    return write_atomically(output, buffer.getvalue())


def _member(name: str, mode: int) -> zipfile.ZipInfo:
    """A zip member that unzips as a plain file of ``mode`` (not zipfile's default 0600)."""
    info = zipfile.ZipInfo(name, date_time=(2020, 1, 1, 0, 0, 0))
    info.create_system = 3  # Unix: the mode below is read
    info.external_attr = (0o100000 | mode) << 16
    info.compress_type = zipfile.ZIP_DEFLATED
    return info


def grading_requirements(wheel: bytes) -> list[str]:
    """The wheel's own requirements, without extras and without :data:`NOT_FOR_GRADING`."""
    with zipfile.ZipFile(io.BytesIO(wheel)) as archive:
        metadata = next(n for n in archive.namelist() if n.endswith(".dist-info/METADATA"))
        text = archive.read(metadata).decode()
    requirements = []
    for line in text.splitlines():
        if not line.startswith("Requires-Dist:"):
            continue
        requirement = line.split(":", 1)[1].strip()
        name = re.match(r"[A-Za-z0-9._-]+", requirement).group().lower()
        if "extra ==" in requirement or name in NOT_FOR_GRADING:
            continue
        requirements.append(requirement)
    return requirements


def _wheel() -> tuple[str, bytes]:
    """cgfs as a wheel: built from a copy of a checkout's sources, or rebuilt from an installed wheel."""
    import cgfs

    root = Path(cgfs.__file__).resolve().parent.parent
    if (root / "pyproject.toml").is_file() and (root / "chapters").is_dir():
        with tempfile.TemporaryDirectory(prefix="cgfs-autograder-") as folder:
            source = Path(folder) / "source"
            source.mkdir()
            for name in ("pyproject.toml", "README.md", "LICENSE"):
                if (root / name).is_file():
                    shutil.copy2(root / name, source / name)
            for package in ("cgfs", "reference", "chapters"):  # the folders pyproject.toml maps
                shutil.copytree(root / package, source / package, ignore=shutil.ignore_patterns("__pycache__", "*.pyc"))
            result = subprocess.run(
                [sys.executable, "-m", "pip", "wheel", "--no-deps", "--no-build-isolation", "-q", "-w",
                 str(Path(folder) / "dist"), str(source)],
                capture_output=True, text=True, cwd=folder,
            )  # fmt: skip
            wheels = list((Path(folder) / "dist").glob("cgfs-*.whl"))
            if result.returncode != 0 or len(wheels) != 1:
                last = (result.stderr.strip().splitlines() or ["no wheel"])[-1]
                raise CgfsError(f"could not build cgfs's wheel from {root}: {last}")
            return wheels[0].name, wheels[0].read_bytes()
    return _wheel_from_installed()


def _wheel_from_installed() -> tuple[str, bytes]:
    from importlib import metadata

    dist = metadata.distribution("cgfs")
    files = [f for f in dist.files or [] if str(f).startswith(("cgfs/", f"cgfs-{dist.version}.dist-info/"))]
    if not any(str(f).startswith("cgfs/chapters/") for f in files):
        raise CgfsError("this cgfs install is not from a wheel; build the autograder from a checkout of cgfs")
    buffer = io.BytesIO()
    with zipfile.ZipFile(buffer, "w", zipfile.ZIP_DEFLATED) as archive:
        for f in files:
            if not str(f).endswith(".pyc"):
                archive.writestr(_member(str(f), 0o644), Path(f.locate()).read_bytes())
    return f"cgfs-{dist.version}-py3-none-any.whl", buffer.getvalue()


def main(argv: list[str] | None = None) -> int:
    """Grade the Gradescope submission under ``--root`` and write its ``results/results.json``."""
    parser = argparse.ArgumentParser(prog="python -m cgfs.teaching.gradescope.autograder")
    parser.add_argument("--root", type=Path, default=Path("/autograder"))
    parser.add_argument("--exercise", action="append", default=[])
    parser.add_argument("--chapter", default=None)
    args = parser.parse_args(argv)
    results = args.root / "results" / "results.json"
    try:
        from ..checking.checker import Checker
        from ..grading.batch import GRADER_ERROR, grade_one
        from ..grading.discovery import single
        from ..material.chapter import load_chapter

        chapter = load_chapter(args.chapter)
        exercises = chapter.select(args.exercise)
        submission = single(args.root / "submission", chapter.contract)
        with tempfile.TemporaryDirectory(prefix="cgfs-grade-") as work:
            folder = Path(work) / "submission"
            record = grade_one(submission, "gradescope", folder, exercises, Checker(chapter))
            data = (folder / "results.json").read_bytes()
        results.parent.mkdir(parents=True, exist_ok=True)
        write_atomically(results, data)
        if record.status == GRADER_ERROR:  # Gradescope shows the run as failed: regrade it
            print(f"cgfs autograder: {record.reason}", file=sys.stderr)
            return 1
        return 0
    except Exception as exc:  # tell the student something rather than leave Gradescope without results
        from ...safetext import visible

        results.parent.mkdir(parents=True, exist_ok=True)
        failure = {
            "score": 0,
            "output": f"The autograder could not grade this submission ({exc.__class__.__name__}: "
            f"{visible(exc, 500)}). Please tell your instructor.",
            "tests": [],
        }
        write_atomically(results, (json.dumps(failure) + "\n").encode())
        print(f"cgfs autograder: {exc.__class__.__name__}: {visible(exc, 500)}", file=sys.stderr)
        return 1


if __name__ == "__main__":
    sys.exit(main())
