"""What counts as one submission in a batch: a ``.py`` file, a student's folder, or a ``.zip``.

A folder or zip is one student's hand-in (an LMS export, a Gradescope
upload).  The Python file graded from it is the only ``.py`` file in it, or
else the one named ``chapter4.py``, or else the one that defines the most
contract functions; a hand-in with no usable file is *rejected* with the
reason.  Zips are read in memory with caps on member count and sizes, never
extracted, so a zip bomb or a ``../`` member cannot harm anything.
"""

from __future__ import annotations

import ast
import hashlib
import re
import zipfile
from dataclasses import dataclass
from pathlib import Path

from ..errors import CgfsError
from .submission import CONTRACT, MAX_SOURCE_BYTES, SubmissionError, read_source

#: The preferred file name inside a hand-in with several Python files.
PREFERRED = "chapter4.py"
#: Caps on a zip hand-in.
MAX_ZIP_MEMBERS = 2000
MAX_ZIP_BYTES = 50_000_000


@dataclass(frozen=True)
class Submission:
    """One hand-in: its name in the gradebook, where it came from, and the source graded (or why none)."""

    name: str
    origin: str
    source: str | None
    reason: str = ""  #: why it is rejected (``source`` is None)
    file: str = ""  #: the file inside a folder or zip that is graded

    @property
    def digest(self) -> str:
        """SHA-256 of what is graded (or of the rejection), for resuming a batch."""
        text = self.source if self.source is not None else f"rejected: {self.reason}"
        return hashlib.sha256(text.encode("utf-8", "surrogatepass")).hexdigest()


def discover(paths: list[Path]) -> list[Submission]:
    """The submissions named on a command line; a path that does not exist is bad input."""
    found = []
    for path in paths:
        path = Path(path)
        if not path.exists():
            raise CgfsError(f"{path}: no such file or folder")
        if path.is_file() and path.suffix == ".py":
            found.append(_from_file(path))
        elif path.is_dir():
            entries = sorted(p for p in path.iterdir() if not p.name.startswith((".", "__")))
            for entry in entries:
                if entry.is_file() and entry.suffix == ".py":
                    found.append(_from_file(entry))
                elif entry.is_dir():
                    found.append(_from_folder(entry))
                elif entry.is_file() and entry.suffix.lower() == ".zip":
                    found.append(_from_zip(entry))
        elif path.is_file() and path.suffix.lower() == ".zip":
            found.append(_from_zip(path))
        else:
            raise CgfsError(f"{path}: not a .py file, a .zip or a folder of submissions")
    return _unique_names(found)


def single(folder: Path) -> Submission:
    """A folder that is one hand-in (Gradescope's ``/autograder/submission``)."""
    return _unique_names([_from_folder(Path(folder))])[0]


def _from_file(path: Path) -> Submission:
    try:
        return Submission(path.stem, str(path), read_source(path), file=path.name)
    except SubmissionError as exc:
        return Submission(path.stem, str(path), None, reason=str(exc))


def _from_folder(folder: Path) -> Submission:
    files = sorted(
        p for p in folder.rglob("*.py") if not any(part.startswith((".", "__")) for part in p.relative_to(folder).parts)
    )
    texts = {}
    for p in files[:200]:
        try:
            texts[str(p.relative_to(folder))] = read_source(p)
        except SubmissionError:
            continue
    return _choose(folder.name, str(folder), texts, f"{len(files)} .py files")


def _from_zip(path: Path) -> Submission:
    name = path.stem
    try:
        with zipfile.ZipFile(path) as archive:
            members = archive.infolist()
            if len(members) > MAX_ZIP_MEMBERS or sum(m.file_size for m in members) > MAX_ZIP_BYTES:
                return Submission(name, str(path), None, reason=f"{path.name}: the zip is too large to be a hand-in")
            texts = {}
            for m in members:
                parts = Path(m.filename).parts
                if m.is_dir() or not m.filename.endswith(".py") or any(p.startswith((".", "__")) for p in parts):
                    continue
                if m.file_size > MAX_SOURCE_BYTES:
                    continue
                with archive.open(m) as f:
                    raw = f.read(MAX_SOURCE_BYTES + 1)
                try:
                    texts[m.filename] = raw.decode("utf-8-sig")
                except UnicodeDecodeError:
                    continue
    except (zipfile.BadZipFile, OSError, RuntimeError, NotImplementedError, EOFError) as exc:
        return Submission(name, str(path), None, reason=f"{path.name}: not a readable zip ({exc.__class__.__name__})")
    return _choose(name, str(path), texts, "its .py files")


def _choose(name: str, origin: str, texts: dict[str, str], what: str) -> Submission:
    if not texts:
        return Submission(name, origin, None, reason=f"{Path(origin).name}: no readable .py file in it")
    if len(texts) == 1:
        ((file, source),) = texts.items()
        return Submission(name, origin, source, file=file)
    preferred = [f for f in texts if Path(f).name == PREFERRED]
    if len(preferred) == 1:
        return Submission(name, origin, texts[preferred[0]], file=preferred[0])
    counts = {f: _contract_count(t) for f, t in texts.items()}
    best = max(counts.values())
    leaders = [f for f, c in counts.items() if c == best]
    if best == 0 or len(leaders) > 1:
        return Submission(
            name,
            origin,
            None,
            reason=f"{Path(origin).name}: several .py files and none is {PREFERRED}; name the one to grade {PREFERRED}",
        )
    return Submission(name, origin, texts[leaders[0]], file=leaders[0])


def _contract_count(source: str) -> int:
    try:
        tree = ast.parse(source)
    except (SyntaxError, ValueError, RecursionError, MemoryError):
        return 0
    return sum(isinstance(n, ast.FunctionDef) and n.name in CONTRACT for n in tree.body)


def _unique_names(found: list[Submission]) -> list[Submission]:
    """Names safe as folder names and unique (a repeated stem gets ``-2``, ``-3``, ...)."""
    seen: dict[str, int] = {}
    unique = []
    for s in found:
        base = re.sub(r"[^A-Za-z0-9._-]+", "_", s.name).strip("._") or "submission"
        name, k = base, 1
        while name in seen:
            k += 1
            name = f"{base}-{k}"
        seen[name] = 1
        unique.append(Submission(name, s.origin, s.source, s.reason, s.file))
    return unique
