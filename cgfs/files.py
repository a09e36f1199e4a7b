"""Output files: checked before any work starts, written atomically.

Every file cgfs writes (PNG images, conformance reports, Mitsuba XML) goes
through :func:`write_atomically`, so a failure never leaves half a file
behind; commands call :func:`check_output` first, so a wrong path is
reported before a render spends any time.
"""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

from .errors import CgfsError


def check_output(path: str | Path, suffix: str) -> Path:
    """``path`` if it names a ``suffix`` file in a folder that exists; else a one-line error."""
    path = Path(path)
    if path.suffix.lower() != suffix:
        raise CgfsError(f"{path}: output must be a {suffix} file")
    _check_folder(path)
    return path


def write_atomically(path: str | Path, data: bytes) -> Path:
    """Write ``data`` to ``path``: complete or not at all.

    The bytes go to a temporary file beside the target, which is then given
    an ordinary file mode (``0o666`` less the umask) and renamed into place.
    """
    path = Path(path)
    folder = _check_folder(path)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=folder)
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(data)
        os.chmod(tmp, 0o666 & ~_umask())  # mkstemp makes it private
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return path


def _check_folder(path: Path) -> Path:
    folder = path.parent if str(path.parent) else Path(".")
    if not folder.is_dir():
        raise CgfsError(f"{path}: output folder '{folder}' does not exist")
    return folder


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask
