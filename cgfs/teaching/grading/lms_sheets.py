"""Grades back into the LMS, in its own files: Canvas's gradebook, Moodle's grading worksheet and feedback zip.

An instructor downloads the LMS's sheet, cgfs fills it in from the gradebook,
and the instructor uploads it back, unchanged in shape:

- :class:`CanvasGradebook`: Canvas's gradebook export (``Student, ID, SIS User
  ID, SIS Login ID, Section``, one column per assignment named ``NAME (ID)``,
  and a "Points Possible" row) becomes ``canvas-import.csv``: the identity
  columns and the Points Possible row as exported, and one column, the
  assignment's, headed exactly as in the export.  Rows are matched on
  Canvas's user id (``ID``), which is in every Canvas hand-in's name.
- :class:`MoodleWorksheet`: Moodle's grading worksheet (``Identifier`` such as
  ``Participant 4410001``, ``Grade``, ``Maximum Grade``, ``Feedback
  comments``) comes back with its Grade and Feedback comments filled in and
  every other cell as it was.  Rows are matched on the participant id, which
  is in every Moodle hand-in's name.
- :func:`moodle_feedback_zip`: each student's ``feedback.html`` in a zip laid
  out as Moodle's "Upload multiple feedback files in a zip" reads it, one
  folder per participant.

Each student's *counted* hand-in is used: the latest, never a superseded
duplicate.  A score is scaled to the assignment's points (Canvas's Points
Possible, Moodle's Maximum Grade) and written with 2 decimals.  Where the
student handed nothing in, the hand-in was rejected (not a gradable file),
or the grader lost its checks (``grader-error``), the cell is left empty
(Moodle: as exported), so that the LMS changes nothing there; the summary's
"needs help" list names them.  A file read here is bounded, must be UTF-8
(with a byte-order mark or not), and keeps its mark and line endings when
written back.
"""

from __future__ import annotations

import csv
import errno
import html
import io
import os
import re
import stat
import zipfile
from dataclasses import dataclass, field
from pathlib import Path

from ...errors import CgfsError
from ...files import write_atomically
from ...safetext import visible

#: The largest sheet read (a gradebook of some thousand students is well under it).
MAX_SHEET_BYTES = 20_000_000
CANVAS_IMPORT = "canvas-import.csv"
MOODLE_WORKSHEET = "moodle-worksheet.csv"
MOODLE_FEEDBACK = "moodle-feedback.zip"
#: Canvas's identity columns, those of them a gradebook has kept in its order.
CANVAS_IDENTITY = ("Student", "ID", "SIS User ID", "SIS Login ID", "Integration ID", "Section")
_ASSIGNMENT = re.compile(r"(?P<name>.+) \((?P<id>\d+)\)")
#: Statuses whose score is not a grade to send: nothing gradable was handed in, or the grader lost the checks.
NOT_SENT = ("rejected", "grader-error")


class SheetError(CgfsError):
    """An LMS sheet cannot be read or is not what its LMS exports (one line naming the file and the problem)."""


@dataclass
class Sheet:
    """A CSV file as read: its rows, and how to write it back the same way."""

    path: Path
    rows: list[list[str]]
    bom: bool
    newline: str

    def write(self, path: Path, rows: list[list[str]]) -> Path:
        buffer = io.StringIO()
        writer = csv.writer(buffer, lineterminator=self.newline)
        writer.writerows(rows)
        return write_atomically(path, (("\ufeff" if self.bom else "") + buffer.getvalue()).encode("utf-8"))


@dataclass
class Outcome:
    """What filling in a sheet did, for the command's one line."""

    written: Path
    sent: int = 0  #: rows given a grade
    left: dict = field(default_factory=dict)  #: status -> rows left empty for it
    no_handin: int = 0  #: students of the sheet with no hand-in
    unmatched: list = field(default_factory=list)  #: hand-ins (their keys) that match no row of the sheet

    def line(self) -> str:
        parts = [f"{self.sent} {'grade' if self.sent == 1 else 'grades'}"]
        parts += [f"{n} left empty ({status})" for status, n in sorted(self.left.items())]
        if self.no_handin:
            parts.append(f"{self.no_handin} with no hand-in")
        if self.unmatched:
            shown = ", ".join(self.unmatched[:5]) + (f" and {len(self.unmatched) - 5} more" if len(self.unmatched) > 5
                                                     else "")  # fmt: skip
            parts.append(f"{len(self.unmatched)} {'hand-in matches' if len(self.unmatched) == 1 else 'hand-ins match'} "
                         f"no row: {shown}")  # fmt: skip
        return f"wrote {visible(self.written)}: " + "; ".join(parts)


def read_sheet(path: Path, noun: str) -> Sheet:
    """A CSV sheet (UTF-8, a byte-order mark or not); :class:`SheetError` naming ``path`` where it cannot be."""
    shown = visible(path, newlines=False)
    try:
        fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK | os.O_NOFOLLOW | os.O_CLOEXEC)
    except OSError as exc:
        why = "a link" if exc.errno == errno.ELOOP else exc.strerror or exc
        raise SheetError(f"{shown}: cannot be read ({why}); give the {noun} as exported") from None
    with os.fdopen(fd, "rb") as f:
        if not stat.S_ISREG(os.fstat(f.fileno()).st_mode):
            raise SheetError(f"{shown}: not a plain file; give the {noun} as exported")
        raw = f.read(MAX_SHEET_BYTES + 1)
    if len(raw) > MAX_SHEET_BYTES:
        raise SheetError(f"{shown}: larger than {MAX_SHEET_BYTES // 1_000_000} MB; not a {noun}")
    bom = raw.startswith(b"\xef\xbb\xbf")
    try:
        text = raw.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise SheetError(f"{shown}: not UTF-8 text (byte {exc.start}); export the {noun} again as CSV") from None
    newline = "\r\n" if "\r\n" in text[:65536] else "\n"
    try:
        rows = list(csv.reader(io.StringIO(text, newline="")))
    except csv.Error as exc:
        raise SheetError(f"{shown}: not a CSV file ({exc})") from None
    if not rows or not any(rows[0]):
        raise SheetError(f"{shown}: empty; export the {noun} again")
    return Sheet(Path(path), rows, bom, newline)


def counted_by_id(records: list, duplicates: dict, convention: str) -> dict[str, object]:
    """Each student's counted record (the latest hand-in), by the id the LMS ``convention`` gives them."""
    found = {}
    for r in records:
        if r.convention == convention and r.student_id and r.submission not in duplicates:
            found[r.student_id] = r
    return found


def scaled(record, points: float) -> str:
    """The record's score scaled to ``points``, 2 decimals; "" where it is not a grade to send."""
    if record.status in NOT_SENT or not record.max_score:
        return ""
    return f"{record.score / record.max_score * points:.2f}"


def _number(cell: str, shown: str, what: str) -> tuple[float, str]:
    """A number as an LMS writes it (``10``, ``10.00``, Moodle's ``10,00``), and its decimal separator."""
    text = cell.strip()
    separator = "," if "," in text and "." not in text else "."
    try:
        value = float(text.replace(",", "."))
    except ValueError:
        raise SheetError(f"{shown}: {what} {cell!r} is not a number") from None
    if not value > 0:
        raise SheetError(f"{shown}: {what} {cell!r} is not a positive number")
    return value, separator


# ---- Canvas ----


class CanvasGradebook:
    """Canvas's gradebook export, read and checked before any grading (see the module docstring)."""

    def __init__(self, path: Path, assignment: str | None = None):
        self.sheet = sheet = read_sheet(path, "Canvas gradebook")
        shown = visible(path, newlines=False)
        header = sheet.rows[0]
        if "ID" not in header or "Student" not in header:
            raise SheetError(f"{shown}: no Student and ID columns; give the gradebook as Canvas exports it "
                             "(Grades > Export > Export Entire Gradebook)")  # fmt: skip
        self.identity = [k for k, name in enumerate(header) if name in CANVAS_IDENTITY]
        self.column = _canvas_column(header, assignment, shown)
        self.assignment = header[self.column]
        possible = [row for row in sheet.rows[1:] if row and row[0].strip() == "Points Possible"]
        if not possible or self.column >= len(possible[0]):
            raise SheetError(f"{shown}: no Points Possible row; give the gradebook as Canvas exports it")
        self.points, _ = _number(possible[0][self.column], shown, f"the Points Possible of {self.assignment!r}")

    def fill(self, out: Path, records: list, duplicates: dict) -> Outcome:
        """Write ``OUT/canvas-import.csv`` from the counted records."""
        header = self.sheet.rows[0]
        id_at = header.index("ID")
        by_id = counted_by_id(records, duplicates, "canvas")
        outcome = Outcome(Path(out) / CANVAS_IMPORT)
        rows = [[header[k] for k in self.identity] + [self.assignment]]
        seen = set()
        for row in self.sheet.rows[1:]:
            if not any(row):
                continue
            row = row + [""] * (len(header) - len(row))
            cell = row[self.column]  # a row that is no student's (Points Possible) stays as exported
            student = row[id_at].strip()
            if student:
                record = by_id.get(student)
                seen.add(student)
                if record is None:
                    cell, outcome.no_handin = "", outcome.no_handin + 1
                else:
                    cell = scaled(record, self.points)
                    if cell:
                        outcome.sent += 1
                    else:
                        outcome.left[record.status] = outcome.left.get(record.status, 0) + 1
            rows.append([row[k] for k in self.identity] + [cell])
        outcome.unmatched = sorted(r.submission for i, r in by_id.items() if i not in seen)
        self.sheet.write(outcome.written, rows)
        return outcome


def _canvas_column(header: list[str], assignment: str | None, shown: str) -> int:
    """The assignment's column: the only one, or the one ``assignment`` names (its header, name or id)."""
    columns = [k for k, name in enumerate(header) if _ASSIGNMENT.fullmatch(name) and name not in CANVAS_IDENTITY]
    listed = "; ".join(repr(header[k]) for k in columns)
    if not columns:
        raise SheetError(f"{shown}: no assignment column (a header such as 'Chapter 4 (12345)')")
    if assignment is None:
        if len(columns) == 1:
            return columns[0]
        raise SheetError(f"{shown}: {len(columns)} assignments; choose one with --assignment NAME: {listed}")
    wanted = assignment.strip().casefold()
    found = [k for k in columns
             if wanted in (header[k].casefold(), _ASSIGNMENT.fullmatch(header[k])["name"].strip().casefold(),
                           _ASSIGNMENT.fullmatch(header[k])["id"])]  # fmt: skip
    if len(found) != 1:
        what = "no" if not found else "more than one"
        raise SheetError(f"{shown}: {what} assignment column is {assignment!r}; the assignments are {listed}")
    return found[0]


# ---- Moodle ----


class MoodleWorksheet:
    """Moodle's grading worksheet, read and checked before any grading (see the module docstring)."""

    def __init__(self, path: Path):
        self.sheet = sheet = read_sheet(path, "Moodle grading worksheet")
        shown = visible(path, newlines=False)
        header = sheet.rows[0]
        columns = {name.strip().casefold(): k for k, name in enumerate(header)}
        missing = [name for name in ("Identifier", "Grade", "Maximum Grade") if name.casefold() not in columns]
        if missing:
            raise SheetError(f"{shown}: no {', '.join(missing)} column; give the worksheet as Moodle exports it "
                             "(the assignment's View all submissions > Download grading worksheet)")  # fmt: skip
        self.ident, self.grade, self.maximum = (columns[n.casefold()] for n in ("Identifier", "Grade", "Maximum Grade"))
        self.comments = columns.get("feedback comments")
        self.participants: dict[int, tuple[str, float, str]] = {}  #: row -> (participant id, maximum, separator)
        for n, row in enumerate(sheet.rows[1:], start=1):
            if not any(row):
                continue
            row = row + [""] * (len(header) - len(row))
            participant = re.fullmatch(r"\s*Participant\s+(\d+)\s*", row[self.ident])
            if participant is None:
                raise SheetError(f"{shown}: line {n + 1}: Identifier {row[self.ident]!r} is not 'Participant NUMBER'")
            most, separator = _number(row[self.maximum], shown, f"line {n + 1}: Maximum Grade")
            self.participants[n] = (participant[1], most, separator)

    def fill(self, out: Path, records: list, duplicates: dict, chapter) -> Outcome:
        """Write ``OUT/moodle-worksheet.csv``: Grade and Feedback comments filled in, every other cell as it was."""
        header = self.sheet.rows[0]
        by_id = counted_by_id(records, duplicates, "moodle")
        outcome = Outcome(Path(out) / MOODLE_WORKSHEET)
        rows = [header]
        for n, row in enumerate(self.sheet.rows[1:], start=1):
            if n not in self.participants:
                rows.append(row)
                continue
            row = row + [""] * (len(header) - len(row))
            participant, most, separator = self.participants[n]
            record = by_id.get(participant)
            if record is None:
                outcome.no_handin += 1
            else:
                cell = scaled(record, most)
                if cell:
                    row[self.grade] = cell.replace(".", separator)
                    if self.comments is not None:
                        row[self.comments] = feedback_comment(record, chapter)
                    outcome.sent += 1
                else:
                    outcome.left[record.status] = outcome.left.get(record.status, 0) + 1
            rows.append(row)
        seen = {p for p, _, _ in self.participants.values()}
        outcome.unmatched = sorted(r.submission for i, r in by_id.items() if i not in seen)
        self.sheet.write(outcome.written, rows)
        return outcome


def feedback_comment(record, chapter) -> str:
    """A short summary for an LMS's comment box: the score, the mistakes named, where the details are.

    Escaped as HTML, since Moodle shows its comments as HTML.
    """
    words = f"cgfs, chapter {chapter.number}: score {record.score:g} of {record.max_score:g}."
    if record.mistakes:
        words += " Mistakes your answers match: " + ", ".join(record.mistakes) + "."
    if record.status != "graded":
        words += f" Status: {record.status}" + (f" ({visible(record.reason, 300)})" if record.reason else "") + "."
    return html.escape(words + " The feedback file has every check, its message and the images.", quote=False)


def moodle_feedback_zip(out: Path, records: list, duplicates: dict, feedback_of) -> tuple[Path, int]:
    """``OUT/moodle-feedback.zip``: each Moodle student's feedback page, one folder per participant.

    Moodle reads the participant id from a folder named ``NAME_ID_assignfeedback_file_``; ``NAME`` is the
    student's name with what would break that reading (``_``, ``/``) made a space.  ``feedback_of(record)``
    is the path of a record's ``feedback.html``.
    """
    path = Path(out) / MOODLE_FEEDBACK
    buffer = io.BytesIO()
    count = 0
    with zipfile.ZipFile(buffer, "w", zipfile.ZIP_DEFLATED) as archive:
        for record in counted_by_id(records, duplicates, "moodle").values():
            page = feedback_of(record)
            if record.status == "grader-error" or not page.is_file():
                continue
            name = re.sub(r"[_/\\\x00-\x1f]+", " ", record.student).strip() or "student"
            info = zipfile.ZipInfo(f"{name}_{record.student_id}_assignfeedback_file_/feedback.html",
                                   (2026, 1, 1, 0, 0, 0))  # fmt: skip
            info.compress_type = zipfile.ZIP_DEFLATED
            info.external_attr = 0o644 << 16
            archive.writestr(info, page.read_bytes())
            count += 1
    write_atomically(path, buffer.getvalue())
    return path, count


__all__ = ["CanvasGradebook", "MoodleWorksheet", "SheetError", "feedback_comment", "moodle_feedback_zip", "read_sheet"]
