"""Output files: checked before any work starts, written atomically.

Every file cgfs writes (PNG images, conformance reports, Mitsuba XML) goes
through :func:`write_atomically`, so a failure never leaves half a file
behind; commands call :func:`check_output` (a file) or
:func:`check_output_folder` (a folder of results) first, so a wrong path is
reported before a render spends any time.
"""

from __future__ import annotations

import os
import shutil
import stat
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

from .errors import CgfsError
from .safetext import visible


def check_output(path: str | Path, suffix: str, inputs=()) -> Path:
    """``path`` if cgfs may write a ``suffix`` file there; else a one-line error.

    Checked before any work starts: the suffix, that the path is not a
    folder and not one of the command's ``inputs``, and that its folder
    exists and a file can be created in it (a real probe, so a read-only
    file system or a full disk shows here and not after a long render).
    """
    path = Path(path)
    if path.suffix.lower() != suffix:
        raise CgfsError(f"{path}: output must be a {suffix} file")
    if path.is_dir():
        raise CgfsError(f"{path}: is a folder; name the {suffix} file to write")
    for source in inputs:
        if _same_file(path, Path(source)):
            raise CgfsError(f"{path}: is also an input of this command; writing it would overwrite the input")
    folder = _check_folder(path)
    try:
        fd, probe = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".probe", dir=folder)
    except OSError as exc:
        raise CgfsError(f"{path}: cannot write in folder '{folder}': {exc.strerror or exc}") from None
    os.close(fd)
    os.unlink(probe)
    return path


def check_output_folder(path: str | Path) -> Path:
    """``path`` if it can be a folder of results: one that exists, or can be made in an existing parent.

    Checked before any work starts, like :func:`check_output`; the folder
    itself is made by the command that fills it.
    """
    path = Path(path)
    shown = visible(path, newlines=False)  # a path from an instructor's export may hold anything
    if path.exists() and not path.is_dir():
        raise CgfsError(f"{shown}: exists and is not a folder")
    if not path.exists() and str(path.parent) and not path.parent.is_dir():
        raise CgfsError(f"{shown}: its parent folder does not exist")
    return path


def write_atomically(path: str | Path, data: bytes) -> Path:
    """Write ``data`` to ``path``: complete or not at all.

    The bytes go to a temporary file beside the target, which is then given
    the mode of the file it replaces (or, for a new file, ``0o666`` less the
    umask) and renamed into place.  A failure is reported with ``path``, not
    the temporary file's name, and leaves any older file as it was.
    """
    path = Path(path)
    folder = _check_folder(path)
    try:
        mode = stat.S_IMODE(path.stat().st_mode)
    except OSError:
        mode = 0o666 & ~_umask()
    try:
        fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=folder)
    except OSError as exc:
        raise CgfsError(f"{path}: cannot write: {exc.strerror or exc}") from None
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(data)
        os.chmod(tmp, mode)  # mkstemp makes it private
        os.replace(tmp, path)
    except OSError as exc:
        Path(tmp).unlink(missing_ok=True)
        raise CgfsError(f"{path}: cannot write: {exc.strerror or exc}") from None
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return path


@contextmanager
def staged_folder(out: str | Path, last: str) -> Iterator[Path]:
    """Fill a folder of results so that an interruption never leaves old and new mixed.

    Yields a temporary folder beside ``out`` to write into.  If the block
    fails or is interrupted, the temporary folder is removed and ``out`` is
    as it was.  If it succeeds, each entry moves into ``out``, replacing the
    entry of the same name; ``last`` (the file that describes the others,
    e.g. ``conformance.json``) is removed from ``out`` first and moved in last.
    """
    out = Path(out)
    parent = out.parent if str(out.parent) else Path(".")
    try:
        staging = Path(tempfile.mkdtemp(prefix=f".{out.name}.", suffix=".partial", dir=parent))
    except OSError as exc:
        raise CgfsError(f"{out}: cannot write in folder '{parent}': {exc.strerror or exc}") from None
    try:
        yield staging
        out.mkdir(exist_ok=True)
        (out / last).unlink(missing_ok=True)
        for entry in sorted(staging.iterdir(), key=lambda p: p.name == last):
            target = out / entry.name
            if target.is_dir() and not target.is_symlink():
                target.rename(staging / f".replaced-{entry.name}")
            os.replace(entry, target)
    except OSError as exc:
        raise CgfsError(f"{out}: cannot write: {exc.strerror or exc}") from None
    finally:
        shutil.rmtree(staging, ignore_errors=True)


def _same_file(a: Path, b: Path) -> bool:
    try:
        return a.exists() and b.exists() and os.path.samefile(a, b)
    except OSError:
        return False


def _check_folder(path: Path) -> Path:
    folder = path.parent if str(path.parent) else Path(".")
    if not folder.is_dir():
        blocker = next((p for p in (folder, *folder.parents) if p.exists()), None)
        if blocker is not None and not blocker.is_dir():
            raise CgfsError(f"{path}: '{blocker}' is a file, not a folder")
        raise CgfsError(f"{path}: output folder '{folder}' does not exist")
    return folder


def _umask() -> int:
    """The process's umask, read without changing it where Linux shows it (setting it, even for a moment,
    would give files that another thread makes meanwhile the wrong mode)."""
    try:
        with open("/proc/self/status", "rb") as f:
            for line in f:
                if line.startswith(b"Umask:"):
                    return int(line.split()[1], 8)
    except (OSError, ValueError, IndexError):
        pass
    mask = os.umask(0)
    os.umask(mask)
    return mask
