"""What counts as one submission in a batch, and who handed it in.

:func:`discover` turns the paths of a ``cgfs grade`` command line into
submissions.  A ``.py`` file or a ``.zip`` is one; a folder is an export, in
which every entry is one hand-in and gets a row:

- a ``.py`` file (any case: ``.PY`` too), a student's folder, or a ``.zip``
  is graded; from a folder or zip, the file graded is its only ``.py`` file,
  or else the one named as the chapter's starter (``chapter4.py`` for chapter
  4), or else the one that defines the most contract functions;
- anything else (``chapter4.py.txt``, a notebook, a PDF, a link, a FIFO, a
  hand-in holding a link) is *rejected*, with the reason in its row;
- only what is not a hand-in is left out, and counted in
  :attr:`Discovery.ignored`: litter of operating systems and tools
  (``__MACOSX``, ``.DS_Store``), the ``--out`` folder, an earlier gradebook
  (a folder with :data:`GRADEBOOK_MARKER`), and a Gradescope export's
  ``submission_metadata.yml``.

Every file is read as :mod:`cgfs.teaching.grading.handin_files` reads it: no link followed,
limits checked before anything is read.  Each submission carries the
student's identity from the export's naming convention
(:mod:`cgfs.teaching.grading.lms_names`) and its key, derived from its own name.
"""

from __future__ import annotations

import contextvars
import hashlib
import os
import re
import stat
from collections import Counter
from dataclasses import dataclass, field, replace
from pathlib import Path, PurePosixPath

from ...errors import CgfsError
from ..material.contract import ChapterContract, load_contract
from ..material.student_file import imported_modules
from .handin_files import (
    MAX_BYTES,
    MAX_ENTRIES,
    MAX_FILE_BYTES,
    File,
    Rejected,
    folder_files,
    is_litter,
    open_plain,
    read_plain,
    zip_bytes,
    zip_files,
)
from .lms_names import (
    GRADESCOPE_METADATA,
    Identity,
    gradescope_metadata,
    identity,
    name_hash,
    shown_name,
    submission_key,
)

#: Beyond this many ``.py`` files (none of them the chapter's starter name), a hand-in is rejected unread.
MAX_CANDIDATES = 20
#: Entries an export folder may hold.
MAX_EXPORT_ENTRIES = 20_000
#: The file by which ``cgfs grade`` marks an ``--out`` folder as its own.
GRADEBOOK_MARKER = ".cgfs-grade"
#: The largest Gradescope metadata file read.
MAX_METADATA_BYTES = 20_000_000

#: What discovery leaves out, by kind (the keys of :attr:`Discovery.ignored`).
IGNORED_LITTER = "litter of operating systems and tools (__MACOSX, .DS_Store, ...)"
IGNORED_OUT = "the --out folder"
IGNORED_GRADEBOOK = "an earlier cgfs gradebook"
IGNORED_METADATA = "Gradescope's " + GRADESCOPE_METADATA

NOTEBOOK_HELP = (
    "the grader needs a .py file with your functions: in Jupyter, File > Save and Export Notebook As > "
    "Executable Script (or run: jupyter nbconvert --to script NOTEBOOK.ipynb), check that the .py file runs, "
    "and hand in that file (named {preferred})"
)
#: The chapter whose hand-ins are being read: its starter's name is the preferred file, its functions are counted.
_CHAPTER: contextvars.ContextVar[ChapterContract | None] = contextvars.ContextVar("chapter", default=None)


def _chapter() -> ChapterContract:
    return _CHAPTER.get() or load_contract()


def _preferred() -> str:
    """The preferred file name inside a hand-in with several Python files: the chapter's starter name."""
    return _chapter().starter.lower()


def _defined_functions(text: str) -> set[str]:
    names = "|".join(re.escape(n) for n in _chapter().names)
    return set(re.findall(r"^(?:async\s+)?def\s+(" + names + r")\s*\(", text, flags=re.MULTILINE))


@dataclass(frozen=True)
class Submission:
    """One hand-in: its key, its name on disk, the student, and the source graded (or why none)."""

    key: str  #: the row's key and its results folder's name: stable, unique, readable
    source: str  #: the hand-in's name, exactly as on disk (bytes that are not UTF-8 shown as \\xNN)
    origin: str  #: its path
    code: str | None  #: the Python text graded; None when rejected
    reason: str = ""  #: why it is rejected
    file: str = ""  #: the file graded, inside a folder or zip
    identity: Identity = field(default_factory=Identity)
    #: the hand-in's other .py files that the graded one imports: (module name, text), served to it in the child
    modules: tuple = ()

    @property
    def digest(self) -> str:
        """SHA-256 of what is graded (or of the rejection), and of the modules it imports, for resuming a batch."""
        text = self.code if self.code is not None else f"rejected: {self.reason}"
        for name, module in self.modules:
            text += f"\0{name}\0{module}"
        return hashlib.sha256(text.encode("utf-8", "surrogatepass")).hexdigest()


@dataclass
class Discovery:
    """The submissions of a command line, and what was left out (kind -> how many)."""

    submissions: list[Submission]
    ignored: Counter = field(default_factory=Counter)


def discover(paths: list[Path], exclude: list[Path] = (), chapter: ChapterContract | None = None) -> Discovery:
    """The submissions named on a command line; a path that does not exist is bad input.

    ``exclude`` names folders that are not hand-ins wherever they appear
    (the ``--out`` folder); ``chapter`` (default: the default chapter) says
    which file of a hand-in with several is graded.
    """
    token = _CHAPTER.set(chapter)
    try:
        return _discover(paths, exclude)
    finally:
        _CHAPTER.reset(token)


def _discover(paths: list[Path], exclude: list[Path]) -> Discovery:
    excluded = {os.path.realpath(p) for p in exclude}
    found: list[Submission] = []
    ignored: Counter = Counter()
    for path in paths:
        path = Path(path)
        if not os.path.lexists(path):
            raise CgfsError(f"{shown_name(str(path))}: no such file or folder")
        if path.is_dir() and not _is_handin_name(path.name):
            found += _export(path, excluded, ignored)
        else:  # one hand-in named on the command line: a .py file, a zip (or a link, which is rejected)
            folder = str(path.parent) if str(path.parent) else "."
            fd = os.open(folder, os.O_RDONLY | os.O_DIRECTORY | os.O_CLOEXEC)
            try:
                exported = _zip_export(fd, path, ignored) if path.name.lower().endswith(".zip") else None
                found += exported if exported is not None else [_handin(fd, path.name, path, identity(path.name))]
            finally:
                os.close(fd)
    return Discovery(_unique(found), ignored)


def _zip_export(fd: int, path: Path, ignored: Counter) -> list[Submission] | None:
    """The hand-ins of an LMS's export zip given as the input (each top-level entry one), or None when the zip
    is one student's hand-in.

    It is an export when its entries, inside one wrapping folder or not, hold Gradescope's metadata or at
    least two names of an LMS's convention (Canvas's files, Moodle's folders).  It is read as any zip is
    (:func:`zip_files`: in memory, bounded, no links), and each entry as a hand-in of a folder would be.
    """
    try:
        members = zip_files(path.name, fd, shown_name(path.name), export=True)
    except Rejected:
        return None  # graded as one hand-in, which gives the reason
    parts = [m.path.split("/") for m in members]
    wrapper = parts[0][0] if parts and all(len(q) > 1 and q[0] == parts[0][0] for q in parts) else None
    if wrapper is not None:
        parts = [q[1:] for q in parts]
    tops = sorted({q[0] for q in parts})
    lms = sum(identity(name).convention in ("canvas", "moodle") for name in tops)
    if GRADESCOPE_METADATA not in tops and lms < 2:
        return None  # one student's zip: graded as a hand-in, with a hand-in's bounds
    people = None
    if GRADESCOPE_METADATA in tops:
        meta = next(m for m, q in zip(members, parts) if q == [GRADESCOPE_METADATA])
        people = gradescope_metadata(meta.read()[:MAX_METADATA_BYTES].decode("utf-8", "replace"))
        ignored[IGNORED_METADATA] += 1
    found = []
    for name in tops:
        if name == GRADESCOPE_METADATA:
            continue
        if is_litter(name) or name == GRADEBOOK_MARKER:
            ignored[IGNORED_LITTER] += 1
            continue
        inside = [(m, q) for m, q in zip(members, parts) if q[0] == name]
        who = people.get(name, Identity()) if people is not None else identity(name)
        what = f"{shown_name(path.name)}: {shown_name(name)}"
        origin = f"{shown_name(str(path))}/{shown_name(name)}"

        def made(code, reason="", file="", modules=(), name=name, who=who, origin=origin):
            return Submission(submission_key(name), shown_name(name), origin, code, reason, file, who, modules)

        try:
            if len(inside) > MAX_ENTRIES or sum(m.size for m, _ in inside) > MAX_BYTES:  # a hand-in's bounds
                raise Rejected(f"{what}: more than {MAX_ENTRIES} files or {MAX_BYTES // 1_000_000} MB; too large to "
                               "be a hand-in")  # fmt: skip
            if len(inside) == 1 and len(inside[0][1]) == 1:  # a file at the top
                member = inside[0][0]
                lower = name.lower()
                if lower.endswith(".py"):
                    found.append(made(_read_text(member, what), file=name))
                elif lower.endswith(".zip"):
                    if member.size > MAX_FILE_BYTES:
                        raise Rejected(f"{what}: a zip of more than {MAX_FILE_BYTES // 1000} KB inside the export")
                    file, code, modules = _choose(zip_bytes(member.read(), what), what, nested=False)
                    found.append(made(code, file=file, modules=modules))
                else:
                    raise Rejected(_not_python(what, [], alone=True))
            else:  # a folder: its files, their paths taken from inside it
                files = [File("/".join(q[1:]), m.size, m.read) for m, q in inside if len(q) > 1]
                file, code, modules = _choose(files, what)
                found.append(made(code, file=file, modules=modules))
        except Rejected as exc:
            found.append(made(None, str(exc)))
    return found


def single(folder: Path, chapter: ChapterContract | None = None) -> Submission:
    """A folder that is one hand-in (Gradescope's ``/autograder/submission``)."""
    folder = Path(folder)
    token = _CHAPTER.set(chapter)
    try:
        return _unique([_handin(None, str(folder), folder, Identity(), key=folder.name)])[0]
    finally:
        _CHAPTER.reset(token)


def _is_handin_name(name: str) -> bool:
    return name.lower().endswith((".py", ".zip"))


def _export(folder: Path, excluded: set[str], ignored: Counter) -> list[Submission]:
    fd = os.open(folder, os.O_RDONLY | os.O_DIRECTORY | os.O_CLOEXEC)
    try:
        with os.scandir(fd) as entries:
            names = sorted(e.name for e in entries)
        if len(names) > MAX_EXPORT_ENTRIES:
            raise CgfsError(f"{shown_name(str(folder))}: more than {MAX_EXPORT_ENTRIES} entries; not an export")
        people = _gradescope_people(fd, names, folder)
        found = []
        for name in names:
            if is_litter(name):
                ignored[IGNORED_LITTER] += 1
            elif people is not None and name == GRADESCOPE_METADATA:
                ignored[IGNORED_METADATA] += 1
            elif os.path.realpath(folder / name) in excluded:
                ignored[IGNORED_OUT] += 1
            elif _is_gradebook(fd, name):
                ignored[IGNORED_GRADEBOOK] += 1
            else:
                who = people.get(name, Identity()) if people is not None else identity(name)
                found.append(_handin(fd, name, folder / name, who))
        return found
    finally:
        os.close(fd)


def _gradescope_people(fd: int, names: list[str], folder: Path) -> dict[str, Identity] | None:
    """The students of a Gradescope export's folders, or None when ``folder`` is not one."""
    if GRADESCOPE_METADATA not in names:
        return None
    try:
        fd_meta, info = open_plain(GRADESCOPE_METADATA, fd)
    except Rejected as exc:
        raise CgfsError(f"{shown_name(str(folder))}: {exc}") from None
    try:
        if info.st_size > MAX_METADATA_BYTES:
            raise CgfsError(f"{shown_name(str(folder / GRADESCOPE_METADATA))}: larger than 20 MB")
        with os.fdopen(os.dup(fd_meta), "rb") as f:
            text = f.read(MAX_METADATA_BYTES).decode("utf-8", "replace")
    finally:
        os.close(fd_meta)
    return gradescope_metadata(text)


def _is_gradebook(fd: int, name: str) -> bool:
    """Whether the entry ``name`` is a folder that ``cgfs grade`` wrote (it holds the marker)."""
    try:
        if not stat.S_ISDIR(os.stat(name, dir_fd=fd, follow_symlinks=False).st_mode):
            return False
        sub = os.open(name, os.O_RDONLY | os.O_DIRECTORY | os.O_NOFOLLOW | os.O_CLOEXEC, dir_fd=fd)
    except OSError:
        return False
    try:
        return stat.S_ISREG(os.stat(GRADEBOOK_MARKER, dir_fd=sub, follow_symlinks=False).st_mode)
    except OSError:
        return False
    finally:
        os.close(sub)


def _handin(dir_fd: int | None, name: str, path: Path, who: Identity, key: str | None = None) -> Submission:
    """One hand-in, the entry ``name`` of the folder open as ``dir_fd``: graded or rejected."""
    what = shown_name(name if dir_fd is not None else path.name)

    def made(code: str | None, reason: str = "", file: str = "", modules: tuple = ()) -> Submission:
        return Submission(
            key or submission_key(path.name), shown_name(path.name), shown_name(str(path)), code, reason, file, who,
            modules,
        )  # fmt: skip

    try:
        try:
            mode = os.stat(name, dir_fd=dir_fd, follow_symlinks=False).st_mode
        except OSError as exc:
            raise Rejected(f"{what}: cannot be read ({exc.strerror or exc})") from None
        if stat.S_ISDIR(mode):
            with folder_files(name, what, dir_fd) as files:
                file, code, modules = _choose(files, what)
            return made(code, file=file, modules=modules)
        if not stat.S_ISREG(mode):
            read_plain(name, dir_fd, what)  # raises: names what it is (a link, a FIFO, a device)
        lower = name.lower()
        if lower.endswith(".py"):
            return made(_text(read_plain(name, dir_fd, what), what), file=path.name)
        if lower.endswith(".zip"):
            file, code, modules = _choose(zip_files(name, dir_fd, what), what)
            return made(code, file=file, modules=modules)
        raise Rejected(_not_python(what, [], alone=True))
    except Rejected as exc:
        return made(None, str(exc))


def _choose(files: list[File], what: str, nested: bool = True) -> tuple[str, str, tuple]:
    """The file to grade among a folder's or zip's files, its text, and the modules beside it that it imports.

    A hand-in with no ``.py`` file but a zip (Moodle and Gradescope keep a student's zip inside their folder)
    is read inside that zip, one level deep, with the same bounds; :class:`Rejected` where nothing can be graded.
    """
    python = [f for f in files if f.name.lower().endswith(".py")]
    zips = [f for f in files if f.name.lower().endswith(".zip")]
    if not python and len(zips) == 1 and nested:
        inner = zips[0]
        if inner.size > MAX_FILE_BYTES:
            raise Rejected(f"{what}: {inner.path} is a zip of more than {MAX_FILE_BYTES // 1000} KB inside the hand-in")
        members = zip_bytes(inner.read(), f"{what}: {inner.path}")
        path, code, modules = _choose(members, f"{what}: {inner.path}", nested=False)
        return f"{inner.path}/{path}", code, modules
    if not python:
        raise Rejected(_not_python(what, [f.path for f in files]))
    name = _preferred()
    preferred = [f for f in python if f.name.lower() == name]
    if len(python) == 1 or len(preferred) == 1:
        chosen = python[0] if len(python) == 1 else preferred[0]
        code = _read_text(chosen, what)
        return chosen.path, code, _beside(chosen, python, code, what)
    shown = ", ".join(f.path for f in python[:8]) + (f" and {len(python) - 8} more" if len(python) > 8 else "")
    several = f"{what}: {len(python)} .py files ({shown}) and {'several' if preferred else 'none'} named {name}"
    if len(python) > MAX_CANDIDATES:
        raise Rejected(f"{several}; name the one to grade {name}")
    counts = {}
    for f in python:
        try:
            text = _read_text(f, what)
        except Rejected:
            continue
        counts[f.path] = (len(_defined_functions(text)), text, f)
    best = max((n for n, _, _ in counts.values()), default=0)
    leaders = [path for path, (n, _, _) in counts.items() if n == best]
    if best == 0 or len(leaders) > 1:
        raise Rejected(f"{several}, and no one of them defines the most chapter functions; name the one to grade "
                       f"{name}")  # fmt: skip
    _, code, chosen = counts[leaders[0]]
    return leaders[0], code, _beside(chosen, python, code, what)


def _beside(chosen: File, python: list[File], code: str, what: str) -> tuple:
    """The ``.py`` files in the graded file's folder that it imports (through each other too): (name, text)."""
    folder = PurePosixPath(chosen.path).parent
    available = {}
    for f in python:
        if f is chosen or PurePosixPath(f.path).parent != folder:
            continue

        def read(f=f):
            try:
                return _read_text(f, what)
            except Rejected:
                return None

        available[PurePosixPath(f.path).stem] = read
    return tuple(sorted(imported_modules(code, available).items()))


def _read_text(f: File, what: str) -> str:
    if f.size > MAX_FILE_BYTES:
        raise Rejected(f"{what}: {f.path} is larger than {MAX_FILE_BYTES // 1000} KB; a submission is one .py file")
    return _text(f.read(), f"{what}: {f.path}" if f.path != what else what)


def _text(raw: bytes, what: str) -> str:
    if len(raw) > MAX_FILE_BYTES:
        raise Rejected(f"{what}: larger than {MAX_FILE_BYTES // 1000} KB; a submission is one .py file")
    try:
        return raw.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise Rejected(f"{what}: not UTF-8 text (byte {exc.start}); save it as UTF-8") from None


def _not_python(what: str, names: list[str], alone: bool = False) -> str:
    """Why a hand-in without a ``.py`` file cannot be graded, and what would fix it.

    ``names`` are the files of a folder or zip; ``alone``: the hand-in is the one file ``what``.
    """
    names = [what] if alone else names
    lower = [n.lower() for n in names]
    renamed = [n for n, low in zip(names, lower) if re.search(r"\.py\.[a-z0-9]+$", low) or low.endswith(".py ")]
    where = "" if alone else f"{what}: "
    if renamed:
        ending = Path(renamed[0]).suffix
        return f"{where}{renamed[0]}: not a .py file (its name ends in {ending}); rename it to end in .py"
    notebooks = [n for n, low in zip(names, lower) if low.endswith(".ipynb")]
    if notebooks:
        return f"{where}{notebooks[0]}: a Jupyter notebook, and no .py file is in the hand-in; " + NOTEBOOK_HELP.format(
            preferred=_preferred()
        )
    if alone:
        return f"{what}: not a .py file, a folder or a .zip; hand in the .py file with your functions"
    if not names:
        return f"{what}: holds no files"
    shown = ", ".join(names[:5]) + (f" and {len(names) - 5} more" if len(names) > 5 else "")
    return f"{what}: no .py file in it (it holds {shown}); hand in the .py file with your functions"


def _unique(found: list[Submission]) -> list[Submission]:
    """Keys made unique across several command-line paths: a repeated key gets a hash of its path."""
    counts = Counter(s.key for s in found)
    unique = []
    for s in found:
        if counts[s.key] > 1:
            s = replace(s, key=f"{s.key}-{name_hash(s.origin)}")
        unique.append(s)
    if len({s.key for s in unique}) != len(unique):  # only by a collision of hashes
        raise CgfsError("two hand-ins have the same name and path hash; rename one of them")
    return unique


def duplicates(submissions: list[Submission], preferred: str | None = None) -> dict[str, str]:
    """Hand-ins that are not their student's counted one: key -> the key of the one that counts.

    A student (the same convention and ``student_id``) with several hand-ins
    is counted once, by the latest: the largest ``attempt`` (Canvas's
    submission id, Gradescope's submission number), but only where their
    names agree too: hand-ins with one id and two names are all counted (an
    id is the LMS's word, a name the student's, and a disagreement is not
    resolved by guessing which one lost).  Among the files of one
    attempt (a Canvas or Moodle submission of several files), a gradable one
    is preferred to a rejected one, then the one named ``preferred`` (the
    chapter's starter name, by default the default chapter's), then the
    first key in order.
    """
    preferred = (preferred or load_contract().starter).lower()
    result = {}
    for group in _by_student(submissions).values():
        if len(group) < 2 or len({s.identity.student for s in group}) > 1:
            continue
        counted = min(
            group,
            key=lambda s: (
                -s.identity.attempt,
                s.code is None,
                not s.source.lower().endswith(preferred),
                s.key,
            ),
        )
        result.update({s.key: counted.key for s in group if s is not counted})
    return result


def identity_conflicts(submissions: list[Submission]) -> dict[str, str]:
    """Hand-ins whose identity the grader would not guess, each with why: key -> one line for the summary.

    A name that fits two LMS conventions (convention ``ambiguous``: no id was
    taken from it), and hand-ins that give one student id with two names
    (all of them counted, see :func:`duplicates`).
    """
    result = {s.key: "its name fits two LMS conventions; no student id was taken from it"
              for s in submissions if s.identity.convention == "ambiguous"}  # fmt: skip
    for (_, student_id), group in _by_student(submissions).items():
        names = sorted({s.identity.student for s in group})
        if len(names) > 1:
            for s in group:
                others = ", ".join(repr(n) for n in names if n != s.identity.student)
                result[s.key] = f"student id {student_id} is also handed in under {others}: both counted; check"
    return result


def _by_student(submissions: list[Submission]) -> dict[tuple[str, str], list[Submission]]:
    """The hand-ins that carry a student id, by (convention, student id)."""
    groups: dict[tuple[str, str], list[Submission]] = {}
    for s in submissions:
        if s.identity.student_id:
            groups.setdefault((s.identity.convention, s.identity.student_id), []).append(s)
    return groups
