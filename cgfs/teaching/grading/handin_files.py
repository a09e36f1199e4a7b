"""One hand-in's files, listed and read without trusting any of them.

A hand-in (a student's folder, a zip, one file) comes from an LMS export or
an upload: its names, links and sizes are the student's choice, and the
grader often runs as root.  So nothing here follows a link or opens a file
that is not a plain file:

- folders are walked by file descriptor (``O_DIRECTORY | O_NOFOLLOW`` at every
  step, ``lstat`` of every entry), so a symbolic link is seen as a link and
  never entered, even one swapped in while the walk runs;
- a hand-in that contains a symbolic link, a FIFO, a device or a socket, or a
  file with more hard links than the hand-in holds (a link to a file
  outside it), is :class:`Rejected` with the reason; so is a zip member
  stored as a link or a device, or named outside the zip's folder;
- the limits (entries, depth, bytes, time) are checked while listing, before
  any file is read, and a file is read only when it is the one to grade, at
  most :data:`MAX_FILE_BYTES` of it;
- zips are read in memory, never extracted.

Litter that operating systems and tools leave in folders (``__MACOSX``,
``.DS_Store``, ``__pycache__``, ...) is skipped without being opened.
"""

from __future__ import annotations

import io
import os
import stat
import time
import zipfile
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import PurePosixPath

#: Files and folders one hand-in may hold (a zip: its members).
MAX_ENTRIES = 2000
#: How deep folders may nest inside a hand-in.
MAX_DEPTH = 12
#: Total size of one hand-in's files (a zip: uncompressed), and the largest zip file read.
MAX_BYTES = 50_000_000
#: The most read of any one file: far beyond any real solution.
MAX_FILE_BYTES = 1_000_000
#: Seconds the listing of one hand-in may take.
MAX_SECONDS = 10.0

#: What operating systems, editors and tools leave behind; skipped, never opened.
LITTER = frozenset(
    {
        "__MACOSX",
        ".DS_Store",
        ".AppleDouble",
        ".Spotlight-V100",
        ".Trashes",
        ".fseventsd",
        ".localized",
        "Thumbs.db",
        "desktop.ini",
        "__pycache__",
        ".ipynb_checkpoints",
        ".git",
        ".idea",
        ".vscode",
    }
)

_OPEN_FILE = os.O_RDONLY | os.O_NOFOLLOW | os.O_NONBLOCK | os.O_CLOEXEC | getattr(os, "O_NOCTTY", 0)
_OPEN_FOLDER = os.O_RDONLY | os.O_DIRECTORY | os.O_NOFOLLOW | os.O_CLOEXEC


class Rejected(Exception):
    """This hand-in cannot be graded; ``str()`` is the reason, for its row."""


def is_litter(name: str) -> bool:
    """Whether ``name`` is something an OS or a tool leaves in folders (``._x`` AppleDouble files too)."""
    return name in LITTER or name.startswith("._")


def kind_of(mode: int) -> str:
    """What a file of ``mode`` is, in words, for a reason: ``a symbolic link``, ``a FIFO``, ..."""
    if stat.S_ISLNK(mode):
        return "a symbolic link"
    if stat.S_ISFIFO(mode):
        return "a FIFO"
    if stat.S_ISCHR(mode) or stat.S_ISBLK(mode):
        return "a device"
    if stat.S_ISSOCK(mode):
        return "a socket"
    if stat.S_ISDIR(mode):
        return "a folder"
    return "a file"


@dataclass(frozen=True)
class File:
    """One plain file of a hand-in: its path inside it, its size, and how to read it (bounded)."""

    path: str  #: relative, ``/``-separated
    size: int
    read: Callable[[], bytes]  #: at most MAX_FILE_BYTES + 1 bytes

    @property
    def name(self) -> str:
        return PurePosixPath(self.path).name


class _Budget:
    """The limits of one listing: entries, bytes and a deadline."""

    def __init__(self, what: str, entries: int = MAX_ENTRIES, size: int = MAX_BYTES, noun: str = "a hand-in"):
        self.what = what
        self.entries = 0
        self.bytes = 0
        self.most_entries, self.most_bytes, self.noun = entries, size, noun
        self.deadline = time.monotonic() + MAX_SECONDS

    def entry(self, size: int = 0) -> None:
        self.entries += 1
        self.bytes += size
        if self.entries > self.most_entries:
            raise Rejected(f"{self.what}: more than {self.most_entries} files and folders; too many to be {self.noun}")
        if self.bytes > self.most_bytes:
            raise Rejected(f"{self.what}: more than {self.most_bytes // 1_000_000} MB of files; too large to be "
                           f"{self.noun}")  # fmt: skip
        if time.monotonic() > self.deadline:
            raise Rejected(f"{self.what}: took more than {MAX_SECONDS:g} s to list; too slow to be a hand-in")


def _read_fd(fd: int, limit: int = MAX_FILE_BYTES) -> bytes:
    """At most ``limit + 1`` bytes from ``fd`` (one more than allowed shows that there were more)."""
    chunks, left = [], limit + 1
    while left > 0:
        chunk = os.read(fd, min(left, 1 << 20))
        if not chunk:
            break
        chunks.append(chunk)
        left -= len(chunk)
    return b"".join(chunks)


def open_plain(
    name: str, dir_fd: int | None = None, what: str | None = None, links: int = 1
) -> tuple[int, os.stat_result]:
    """Open ``name`` (in ``dir_fd``) for reading if it is a plain file, without following a link.

    Returns the descriptor and its ``fstat``; raises :class:`Rejected` for a
    link, FIFO, device, socket or folder (whose kind is named), and for a
    file with more than ``links`` hard links, which could be a link to a
    file elsewhere.
    """
    what = what or name
    try:
        listed = os.stat(name, dir_fd=dir_fd, follow_symlinks=False)
    except OSError as exc:
        raise Rejected(f"{what}: cannot be read ({exc.strerror or exc})") from None
    if not stat.S_ISREG(listed.st_mode):  # never opened: opening a device or a FIFO can act on it
        raise Rejected(f"{what}: is {kind_of(listed.st_mode)}, not a plain file; cgfs reads only plain files")
    try:
        fd = os.open(name, _OPEN_FILE, dir_fd=dir_fd)
    except OSError as exc:
        raise Rejected(f"{what}: cannot be read ({exc.strerror or exc})") from None
    info = os.fstat(fd)
    if not stat.S_ISREG(info.st_mode) or (info.st_dev, info.st_ino) != (listed.st_dev, listed.st_ino):
        os.close(fd)
        raise Rejected(f"{what}: was replaced while it was being read")
    if info.st_nlink > links:
        os.close(fd)
        raise Rejected(f"{what}: is a hard link ({info.st_nlink} names for one file); hand in a copy of the file")
    return fd, info


def read_plain(name: str, dir_fd: int | None = None, what: str | None = None) -> bytes:
    """The first MAX_FILE_BYTES + 1 bytes of the plain file ``name``; see :func:`open_plain`."""
    fd, _ = open_plain(name, dir_fd, what)
    try:
        return _read_fd(fd)
    finally:
        os.close(fd)


@contextmanager
def folder_files(path: str, what: str, dir_fd: int | None = None) -> Iterator[list[File]]:
    """The plain files of the folder hand-in ``path`` (litter skipped), readable while the block runs.

    Raises :class:`Rejected` when the folder is a link, or holds a link, a
    FIFO, a device, a socket or a hard link to a file outside it, or passes
    a limit.
    """
    try:
        root = os.open(path, _OPEN_FOLDER, dir_fd=dir_fd)
    except OSError as exc:
        try:
            mode = os.stat(path, dir_fd=dir_fd, follow_symlinks=False).st_mode
        except OSError:
            mode = stat.S_IFDIR
        if not stat.S_ISDIR(mode):
            raise Rejected(f"{what}: is {kind_of(mode)}; cgfs reads no links") from None
        raise Rejected(f"{what}: cannot be read ({exc.strerror or exc})") from None
    try:
        budget = _Budget(what)
        found: list[tuple[tuple[str, ...], os.stat_result]] = []
        _walk(root, (), budget, found, what)
        links: dict[tuple[int, int], int] = {}
        for _, info in found:
            links[(info.st_dev, info.st_ino)] = links.get((info.st_dev, info.st_ino), 0) + 1
        for parts, info in found:
            if info.st_nlink > links[(info.st_dev, info.st_ino)]:
                raise Rejected(f"{what}: {'/'.join(parts)} is a hard link to a file outside the hand-in")
        yield [File("/".join(parts), info.st_size, _reader(root, parts, info, what)) for parts, info in found]
    finally:
        os.close(root)


def _walk(fd: int, parts: tuple[str, ...], budget: _Budget, found: list, what: str) -> None:
    if len(parts) > MAX_DEPTH:
        raise Rejected(f"{what}: folders nested more than {MAX_DEPTH} deep")
    with os.scandir(fd) as entries:
        listed = sorted(entries, key=lambda e: e.name)
    for entry in listed:
        if is_litter(entry.name):
            continue
        here = (*parts, entry.name)
        info = entry.stat(follow_symlinks=False)
        budget.entry(info.st_size if stat.S_ISREG(info.st_mode) else 0)
        if stat.S_ISDIR(info.st_mode):
            try:
                sub = os.open(entry.name, _OPEN_FOLDER, dir_fd=fd)
            except OSError as exc:  # replaced by a link since it was listed, or unreadable
                raise Rejected(f"{what}: {'/'.join(here)} cannot be read ({exc.strerror or exc})") from None
            try:
                _walk(sub, here, budget, found, what)
            finally:
                os.close(sub)
        elif stat.S_ISREG(info.st_mode):
            found.append((here, info))
        else:
            raise Rejected(f"{what}: contains {kind_of(info.st_mode)}, {'/'.join(here)}; cgfs reads only plain files")


def _reader(root: int, parts: tuple[str, ...], listed: os.stat_result, what: str) -> Callable[[], bytes]:
    def read() -> bytes:
        fd = os.dup(root)
        try:
            for part in parts[:-1]:
                sub = os.open(part, _OPEN_FOLDER, dir_fd=fd)
                os.close(fd)
                fd = sub
            data_fd, info = open_plain(parts[-1], fd, f"{what}: {'/'.join(parts)}", links=listed.st_nlink)
        except OSError as exc:
            raise Rejected(f"{what}: {'/'.join(parts)} cannot be read ({exc.strerror or exc})") from None
        finally:
            os.close(fd)
        try:
            if (info.st_dev, info.st_ino) != (listed.st_dev, listed.st_ino):
                raise Rejected(f"{what}: {'/'.join(parts)} was replaced while it was being read")
            return _read_fd(data_fd)
        finally:
            os.close(data_fd)

    return read


#: The bounds of an LMS's export zip given as the input (a class of hand-ins): entries, and bytes uncompressed.
MAX_EXPORT_ZIP_ENTRIES = 20_000
MAX_EXPORT_ZIP_BYTES = 200_000_000


def zip_files(name: str, dir_fd: int | None = None, what: str | None = None, export: bool = False) -> list[File]:
    """The plain-file members of the zip file ``name`` (litter skipped), read in memory when asked.

    The zip is read whole into memory (at most :data:`MAX_BYTES`), through
    :func:`open_plain`, and never extracted.  Raises :class:`Rejected` for a
    zip that is not a plain file or not readable, passes a limit, or holds a
    member stored as a link, FIFO or device, or named outside the zip's
    folder (``../x``, ``/x``).
    """
    what = what or name
    most = MAX_EXPORT_ZIP_BYTES if export else MAX_BYTES
    fd, info = open_plain(name, dir_fd, what)
    try:
        if info.st_size > most:
            raise Rejected(f"{what}: a zip of more than {most // 1_000_000} MB; too large to be "
                           f"{'an export' if export else 'a hand-in'}")  # fmt: skip
        data = _read_fd(fd, most)
    finally:
        os.close(fd)
    return zip_bytes(data, what, export)


def zip_bytes(data: bytes, what: str, export: bool = False) -> list[File]:
    """The plain-file members of a zip held in memory, as :func:`zip_files` lists them (the same bounds; an
    ``export``'s are a class's: :data:`MAX_EXPORT_ZIP_ENTRIES`, :data:`MAX_EXPORT_ZIP_BYTES`)."""
    try:
        archive = zipfile.ZipFile(io.BytesIO(data))
        members = archive.infolist()
    except (zipfile.BadZipFile, OSError, RuntimeError, NotImplementedError, EOFError, ValueError) as exc:
        raise Rejected(f"{what}: not a readable zip ({exc.__class__.__name__})") from None
    budget = _Budget(what, MAX_EXPORT_ZIP_ENTRIES, MAX_EXPORT_ZIP_BYTES, "an export") if export else _Budget(what)
    files = []
    for m in members:
        name = _member_name(m).replace("\\", "/")
        parts = [p for p in name.split("/") if p not in ("", ".")]
        if any(is_litter(p) for p in parts):
            continue
        budget.entry(max(m.file_size, 0))
        if name.startswith("/") or ".." in parts or (parts and ":" in parts[0]):
            raise Rejected(f"{what}: its member {name} lies outside the zip's folder")
        mode = m.external_attr >> 16
        if m.create_system == 3 and stat.S_IFMT(mode) and not (stat.S_ISREG(mode) or stat.S_ISDIR(mode)):
            raise Rejected(f"{what}: contains {kind_of(mode)}, {name}; cgfs reads only plain files")
        if m.is_dir() or not parts:
            continue
        files.append(File("/".join(parts), m.file_size, _zip_reader(archive, m, what)))
    return files


def _member_name(member: zipfile.ZipInfo) -> str:
    """A member's name as its maker meant it: a zip without the UTF-8 flag (Info-ZIP's, macOS's) still holds
    UTF-8 bytes, which Python decodes as cp437 (``ZoÃ«`` for ``Zoë``); those are decoded as UTF-8 again."""
    if member.flag_bits & 0x800:
        return member.filename
    try:
        return member.filename.encode("cp437").decode("utf-8")
    except (UnicodeEncodeError, UnicodeDecodeError):
        return member.filename


def _zip_reader(archive: zipfile.ZipFile, member: zipfile.ZipInfo, what: str) -> Callable[[], bytes]:
    def read() -> bytes:
        try:
            with archive.open(member) as f:
                return f.read(MAX_FILE_BYTES + 1)
        except (zipfile.BadZipFile, OSError, RuntimeError, NotImplementedError, EOFError, ValueError) as exc:
            raise Rejected(f"{what}: {member.filename} cannot be read from the zip ({exc})") from None

    return read
