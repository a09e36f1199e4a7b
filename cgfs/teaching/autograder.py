"""Gradescope: the autograder zip, and what runs inside it for each submission.

``cgfs autograder build OUT.zip`` writes a zip with, at its root:

- ``setup.sh``: run once when Gradescope builds the image; installs bubblewrap
  (for the sandbox, where the image allows it) and cgfs from the wheel in the zip;
- ``run_autograder``: run for each submission; grades ``/autograder/submission``
  into ``/autograder/results/results.json`` with ``python -m cgfs.teaching.autograder``;
- ``cgfs-<version>-py3-none-any.whl``.

Grading needs neither Mitsuba nor Dr.Jit. ``CGFS_AUTOGRADER_ROOT`` (instead of
``/autograder``), ``CGFS_PYTHON``, ``CGFS_PIP`` and ``CGFS_NO_APT`` let the
same scripts run against a stand-in folder.
"""

from __future__ import annotations

import argparse
import io
import json
import os
import shlex
import subprocess
import sys
import tempfile
import zipfile
from pathlib import Path

from ..errors import CgfsError
from ..files import check_output, write_atomically

SETUP_SH = """#!/usr/bin/env bash
# Gradescope runs this once, as root, while it builds the autograder's image.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")"
if [ -z "${CGFS_NO_APT:-}" ] && command -v apt-get >/dev/null; then
    # bubblewrap gives each submission its own namespaces; without it cgfs falls back to rlimits
    # and an unprivileged user, and says so in every result.
    apt-get update -qq >/dev/null 2>&1 && apt-get install -y -qq bubblewrap >/dev/null 2>&1 || true
fi
"${CGFS_PIP:-pip3}" install --disable-pip-version-check -q ./cgfs-*.whl
"""

RUN_AUTOGRADER = """#!/usr/bin/env bash
# Gradescope runs this for each submission: grade /autograder/submission into
# /autograder/results/results.json. The student's code runs in a sandboxed child process.
set -uo pipefail
exec "${{CGFS_PYTHON:-python3}}" -m cgfs.teaching.autograder --root "${{CGFS_AUTOGRADER_ROOT:-/autograder}}" {exercises}
"""


def build_autograder(output: Path, exercise_ids: list[str]) -> Path:
    """Write the autograder zip at ``output`` (grading ``exercise_ids``, or every exercise)."""
    output = check_output(output, ".zip")
    wheel_name, wheel = _wheel()
    exercises = " ".join(f"--exercise {shlex.quote(e)}" for e in exercise_ids)
    buffer = io.BytesIO()
    with zipfile.ZipFile(buffer, "w", zipfile.ZIP_DEFLATED) as archive:
        for name, text in (("setup.sh", SETUP_SH), ("run_autograder", RUN_AUTOGRADER.format(exercises=exercises))):
            info = zipfile.ZipInfo(name)
            info.external_attr = 0o755 << 16
            archive.writestr(info, text)
        archive.writestr(wheel_name, wheel)
    return write_atomically(output, buffer.getvalue())


def _wheel() -> tuple[str, bytes]:
    """cgfs as a wheel: built from the source tree of a checkout, or rebuilt from an installed wheel."""
    import cgfs

    root = Path(cgfs.__file__).resolve().parent.parent
    if (root / "pyproject.toml").is_file() and (root / "chapters").is_dir():
        with tempfile.TemporaryDirectory() as folder:
            result = subprocess.run(
                [
                    sys.executable,
                    "-m",
                    "pip",
                    "wheel",
                    "--no-deps",
                    "--no-build-isolation",
                    "-q",
                    "-w",
                    folder,
                    str(root),
                ],
                capture_output=True,
                text=True,
            )
            wheels = list(Path(folder).glob("cgfs-*.whl"))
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
            archive.writestr(str(f), Path(f.locate()).read_bytes())
    return f"cgfs-{dist.version}-py3-none-any.whl", buffer.getvalue()


def main(argv: list[str] | None = None) -> int:
    """Grade the Gradescope submission under ``--root`` and write its ``results/results.json``."""
    parser = argparse.ArgumentParser(prog="python -m cgfs.teaching.autograder")
    parser.add_argument("--root", type=Path, default=Path("/autograder"))
    parser.add_argument("--exercise", action="append", default=[])
    args = parser.parse_args(argv)
    results = args.root / "results" / "results.json"
    try:
        from .checks import Checker
        from .grade import grade_one
        from .material import load_chapter
        from .submissions import single

        chapter = load_chapter()
        exercises = chapter.select(args.exercise)
        submission = single(args.root / "submission")
        with tempfile.TemporaryDirectory(prefix="cgfs-grade-") as work:
            grade_one(submission, "gradescope", Path(work) / submission.name, exercises, Checker(chapter))
            data = (Path(work) / submission.name / "results.json").read_bytes()
        results.parent.mkdir(parents=True, exist_ok=True)
        write_atomically(results, data)
        return 0
    except Exception as exc:  # tell the student something rather than leave Gradescope without results
        results.parent.mkdir(parents=True, exist_ok=True)
        failure = {
            "score": 0,
            "output": f"The autograder could not grade this submission ({exc.__class__.__name__}: "
            f"{exc}). Please tell your instructor.",
            "tests": [],
        }
        write_atomically(results, (json.dumps(failure) + "\n").encode())
        print(f"cgfs autograder: {exc.__class__.__name__}: {exc}", file=sys.stderr)
        return 1


if __name__ == "__main__":
    os.umask(0o022)
    sys.exit(main())
