"""The folder a grading child imports from, and the command line that starts it.

:func:`stage` copies, once per process, what the child may import into a
fresh folder: the student API (:data:`STUDENT_API`) and :mod:`cgfs.child`, under
a ``cgfs/__init__.py`` of its own that exports nothing.  Beside it, a
``site`` folder holds numpy (links to this process's numpy under the
``rlimits`` levels, or a copy where another user could not reach it, as in a
virtual environment under a private folder; under bubblewrap numpy's folders
are mounted there).  The
child's ``sys.path`` is exactly these two folders and the standard library:
the listings, the renderers, the rest of cgfs, this process's site-packages
and the checkout are not among them, and under bubblewrap they are not even
on the child's file system (:mod:`cgfs.teaching.isolation.sandbox`).
"""

from __future__ import annotations

import atexit
import compileall
import os
import shutil
import sys
import tempfile
import threading
from dataclasses import dataclass
from pathlib import Path

from ...errors import CgfsError

#: The modules of cgfs a submission may import while it is graded.
STUDENT_API = ("vector", "interval", "errors", "scene", "options", "pixels")
#: The package that runs inside the child (copied whole).
CHILD_PACKAGE = "child"

_INIT = '''"""cgfs inside a grading sandbox: the student API and nothing else.

Submissions may import cgfs.vector, cgfs.interval, cgfs.errors, cgfs.scene,
cgfs.options and cgfs.pixels.  The listings and renderers are not here.
"""
'''

#: The child's first lines: its sys.path is the folders named on its command line, then the stdlib.
BOOT = (
    "import sys; sys.path[:0] = sys.argv[1:]; del sys.argv[1:]; "
    "from cgfs.child.main import main; sys.exit(main())"
)


@dataclass(frozen=True)
class Runtime:
    """A staged runtime: the folders on the child's ``sys.path`` and what backs them."""

    root: Path  #: holds ``python/`` and ``site/``
    python: Path  #: ``cgfs/`` (student API and child), the first entry of ``sys.path``
    site: Path  #: numpy, the second
    mounts: tuple[tuple[str, str], ...]  #: (host path, path in the sandbox), read-only, for bubblewrap
    interpreter: str  #: this process's interpreter, its real file (a virtual environment's ``python`` links to it)

    def command(self, python: str | None = None) -> list[str]:
        """The child's command line: an isolated interpreter without site packages, booting the child.

        ``python`` defaults to :func:`child_interpreter`.
        """
        interpreter = os.path.realpath(python or child_interpreter())
        return [interpreter, "-I", "-S", "-c", BOOT, str(self.python), str(self.site)]


class ChildPythonError(CgfsError):
    """``$CGFS_CHILD_PYTHON`` names no interpreter that can run the child (bad input: exit 2)."""


def child_interpreter() -> str:
    """The interpreter grading children run: ``$CGFS_CHILD_PYTHON``, else this process's own (its real file).

    Where the grader's own interpreter lives where a job's uid cannot read it
    (pyenv under a root-only home, a private virtual environment), the
    ``rlimits+uid`` level needs another: the system's Python of the same
    minor version, so that the numpy staged beside the runtime loads.
    """
    forced = os.environ.get("CGFS_CHILD_PYTHON", "").strip()
    if not forced:
        return os.path.realpath(sys.executable)
    real = os.path.realpath(forced)
    if not (os.path.isfile(real) and os.access(real, os.X_OK)):
        raise ChildPythonError(f"CGFS_CHILD_PYTHON={forced}: not an executable file")
    return real


_lock = threading.Lock()
_staged: list[Runtime] = []


def stage() -> Runtime:
    """The runtime folder of this process (made on first use, removed at exit)."""
    with _lock:
        if not _staged:
            _staged.append(_make())
            atexit.register(shutil.rmtree, _staged[0].root, True)
        return _staged[0]


def _make() -> Runtime:
    package = Path(__file__).resolve().parents[2]  # the cgfs package in use here (cgfs/teaching/isolation/..)
    root = Path(tempfile.mkdtemp(prefix="cgfs-runtime-"))
    os.chmod(root, 0o755)  # readable by the job's uid; written by nobody but this process
    python, site = root / "python", root / "site"
    target = python / "cgfs"
    (target / CHILD_PACKAGE).mkdir(parents=True)
    (target / "__init__.py").write_text(_INIT, encoding="utf-8")
    for name in STUDENT_API:
        shutil.copyfile(package / f"{name}.py", target / f"{name}.py")
    for path in sorted((package / CHILD_PACKAGE).glob("*.py")):
        shutil.copyfile(path, target / CHILD_PACKAGE / path.name)
    # Compiled now, once: the child writes no bytecode, and compiling these on every start costs more
    # than the rest of its start-up.
    compileall.compile_dir(str(python), quiet=1, workers=1)
    site.mkdir()
    mounts = []
    for folder in _numpy_folders():
        if reachable_by_others(folder):
            os.symlink(folder, site / folder.name)
        else:  # this process's numpy lies under a folder only its owner may enter: the job's uid gets a copy
            shutil.copytree(folder, site / folder.name, symlinks=True)
        mounts.append((str(folder), str(site / folder.name)))
    for folder, _, files in os.walk(root):
        os.chmod(folder, 0o755)
        for name in files:
            os.chmod(os.path.join(folder, name), 0o644)
    return Runtime(root, python, site, ((str(python), str(python)), *mounts), os.path.realpath(sys.executable))


def reachable_by_others(folder: Path) -> bool:
    """Whether any user may read ``folder`` and enter every folder above it (the job's uid, at the rlimits levels)."""
    folder = Path(folder).resolve()
    try:
        if not os.stat(folder).st_mode & 0o005 == 0o005:
            return False
        return all(os.stat(parent).st_mode & 0o001 for parent in folder.parents)
    except OSError:
        return False


def _numpy_folders() -> list[Path]:
    """numpy's package folder and the folder of the libraries its wheel ships, if any."""
    try:
        import numpy
    except ImportError:  # grading works without numpy; a submission that imports it then fails to load
        return []
    folder = Path(numpy.__file__).resolve().parent
    libs = folder.parent / "numpy.libs"
    return [folder] + ([libs] if libs.is_dir() else [])
