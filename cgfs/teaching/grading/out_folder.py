"""The ``--out`` folder of ``cgfs grade``: who may write there, what it was made from, what a rerun regrades.

``DIR/.cgfs-grade`` (:data:`GRADEBOOK_MARKER`) says that ``cgfs grade`` wrote
the folder, and keeps the :class:`Setup` it was made with: the inputs of its
command line and the limits a submission ran under.  With it a rerun:

- is refused (one line, exit 2) when it names other inputs, such as one
  student's file from the export, since grading those into the folder would
  drop every other row: ``--only`` regrades named hand-ins and keeps the rest;
- uses the stored limits when none are given, so a rerun without flags
  changes nothing;
- regrades, when a limit changes, only the rows the change can alter
  (:func:`limit_change`): a longer ``--timeout`` regrades the rows that timed
  out, a larger ``--memory`` those that ran out of memory, and a smaller
  limit of either every row.
"""

from __future__ import annotations

import json
import os
import shutil
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

from ... import __version__
from ...errors import CgfsError
from ...files import check_output_folder, write_atomically
from ...safetext import visible
from .discovery import GRADEBOOK_MARKER

#: The folder of ``DIR`` that holds one folder of results per submission.
SUBMISSIONS = "submissions"
#: The limits of a gradebook made before they were kept in its marker, and of a new one given none.
DEFAULT_TIMEOUT = 60.0
DEFAULT_MEMORY = 768
#: Every row (a :func:`limit_change` answer): a tighter limit may change any of them.
EVERY_ROW = frozenset({"*"})


@dataclass(frozen=True)
class Setup:
    """What a gradebook was made with: its inputs (real paths, as given on the command line) and limits."""

    inputs: tuple[str, ...] = ()
    timeout: float = DEFAULT_TIMEOUT  #: CPU seconds a submission may use in all
    memory: int = DEFAULT_MEMORY  #: MB

    def as_dict(self) -> dict:
        return {"inputs": list(self.inputs), "timeout": self.timeout, "memory": self.memory}

    @classmethod
    def of(cls, inputs, timeout: float, memory: int) -> Setup:
        return cls(tuple(sorted(os.path.realpath(p) for p in inputs)), float(timeout), int(memory))


def read_setup(out: Path) -> Setup | None:
    """The setup kept in ``out``'s marker; None for a new folder, or a marker that keeps none (an older cgfs)."""
    try:
        data = json.loads((Path(out) / GRADEBOOK_MARKER).read_text(encoding="utf-8"))
        setup = data["setup"]
        return Setup(tuple(str(p) for p in setup["inputs"]), float(setup["timeout"]), int(setup["memory"]))
    except (OSError, ValueError, KeyError, TypeError):
        return None


def check_same_inputs(out: Path, stored: Setup | None, given: Setup) -> None:
    """Refuse to grade other inputs into a gradebook: its other rows would go (one line, exit 2)."""
    if stored is None or not stored.inputs or stored.inputs == given.inputs:
        return
    shown = visible(out, newlines=False)
    theirs = " ".join(visible(p, newlines=False) for p in stored.inputs)
    raise CgfsError(
        f"{shown}: holds the gradebook of {theirs}, and grading other inputs into it would drop its other rows; "
        f"to regrade some of its hand-ins run: cgfs grade {theirs} --out {shown} --only NAME (a hand-in's name, "
        "key or student id); or name another --out folder"
    )


def limit_change(stored: Setup | None, given: Setup) -> tuple[frozenset[str], str]:
    """The statuses of the rows that a change of limits regrades (:data:`EVERY_ROW` for all), and it in words."""
    if stored is None or (stored.timeout, stored.memory) == (given.timeout, given.memory):
        return frozenset(), ""
    statuses: set[str] = set()
    words = []
    for name, unit, status, old, new in (
        ("--timeout", " s", "timeout", stored.timeout, given.timeout),
        ("--memory", " MB", "memory", stored.memory, given.memory),
    ):
        if new > old:
            statuses.add(status)
            words.append(f"{name} {old:g}{unit} -> {new:g}{unit}: the rows that ran out of {_what(status)} are "
                         "graded again")  # fmt: skip
        elif new < old:
            statuses |= EVERY_ROW
            words.append(f"{name} {old:g}{unit} -> {new:g}{unit}: a tighter limit can change any row, so every "
                         "row is graded again")  # fmt: skip
    return frozenset(statuses), "; ".join(words)


def _what(status: str) -> str:
    return "time" if status == "timeout" else "memory"


def check_out_folder(out: Path, inputs: list[Path] = ()) -> Path:
    """``--out``: refused (a one-line :class:`CgfsError`, nothing changed) unless cgfs grade may write there.

    It must be a folder that exists or can be made, must not be one of the
    ``inputs`` or hold one (the next run would grade the results), and, if
    it exists and is not empty, must be one that ``cgfs grade`` wrote (it
    holds :data:`GRADEBOOK_MARKER`): an instructor's own folder is never
    written into.  An ``--out`` inside an input folder is fine: discovery
    leaves it out.
    """
    out = check_output_folder(out)
    shown = visible(out, newlines=False)
    real = Path(os.path.realpath(out))
    for given in inputs:
        source = Path(os.path.realpath(given))
        if source == real:
            raise CgfsError(f"{shown}: is also the input {visible(given, newlines=False)}; name another --out folder")
        if source.is_relative_to(real):
            raise CgfsError(
                f"{shown}: holds the input {visible(given, newlines=False)}; name an --out folder outside it"
            )
    if out.is_dir() and any(out.iterdir()) and not (out / GRADEBOOK_MARKER).is_file():
        raise CgfsError(
            f"{shown}: exists, is not empty and was not written by cgfs grade (it has no {GRADEBOOK_MARKER}); "
            "name a new or empty folder"
        )
    return out


def prepare_out_folder(out: Path, setup: Setup | None = None) -> None:
    """Make ``out`` (0700) with its marker, and make everything already in it private (0700, 0600).

    The marker keeps ``setup``; without one, the setup it kept already (if any).
    """
    out.mkdir(mode=0o700, exist_ok=True)
    for folder, folders, files in os.walk(out):  # links are neither followed nor changed
        os.chmod(folder, 0o700)
        for name in files:
            path = os.path.join(folder, name)
            if not os.path.islink(path):
                os.chmod(path, 0o600)
        folders[:] = [f for f in folders if not os.path.islink(os.path.join(folder, f))]
    setup = setup or read_setup(out)
    marker = {"written_by": "cgfs grade", "version": __version__}
    if setup is not None:
        marker["setup"] = setup.as_dict()
    write_atomically(out / GRADEBOOK_MARKER, (json.dumps(marker) + "\n").encode())
    (out / SUBMISSIONS).mkdir(mode=0o700, exist_ok=True)


@contextmanager
def private_files() -> Iterator[None]:
    """Files and folders made in the block are the user's only (umask 077), whichever thread makes them."""
    previous = os.umask(0o077)
    try:
        yield
    finally:
        os.umask(previous)


def remove_stale(out: Path, keys: set[str]) -> None:
    """Remove the results folders of hand-ins that are no longer given."""
    folder = out / SUBMISSIONS
    for entry in os.scandir(folder):
        if entry.name in keys:
            continue
        if entry.is_dir(follow_symlinks=False):
            shutil.rmtree(entry.path)
        else:
            os.unlink(entry.path)


__all__ = [
    "EVERY_ROW",
    "SUBMISSIONS",
    "Setup",
    "check_out_folder",
    "check_same_inputs",
    "limit_change",
    "prepare_out_folder",
    "private_files",
    "read_setup",
    "remove_stale",
]
