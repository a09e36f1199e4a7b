"""Who handed a submission in: the naming conventions of LMS exports, and each submission's key.

An export names each hand-in after its student.  :func:`identity` reads the
conventions of

- **Canvas**: ``lastfirst_userid_submissionid_file`` (``lastfirst_late_...``
  for a late one), e.g. ``mullerzoe_12345_678901_chapter4.py``;
- **Moodle**: ``Full Name_participantid_assignsubmission_file_`` (a folder)
  or ``Full Name_participantid_assignsubmission_file_chapter4.py``;

and :func:`gradescope_metadata` reads the ``submission_metadata.yml`` of a
Gradescope "export submissions" folder, which names the students of each
``submission_NNN`` folder, with a real YAML parser in safe mode.  Where no
convention matches, the identity is empty.

Names are written by students (a Moodle full name, a Canvas file's name), so
an id is taken only from the field where the LMS writes it: Canvas's user id
is the field after the name it lowercases (which holds no ``_``), Moodle's
participant id the one before its ``_assignsubmission_`` marker.  A name that
fits both conventions, or holds Moodle's marker twice, is ambiguous: its
identity is empty (convention ``ambiguous``), so no student is guessed and it
is never taken for another student's hand-in.

:func:`submission_key` turns a hand-in's own name into the key of its row
and of its folder of results.  The key is the name itself, in NFC, whenever
a file system and a spreadsheet can hold it; otherwise the characters they
cannot hold are replaced by ``_`` and a short hash of the exact name is
appended, so two names never share a key.  A key depends on nothing but its
own name, so it stays the same when other students are added.
"""

from __future__ import annotations

import hashlib
import os
import re
import unicodedata
from dataclasses import dataclass

#: Names Windows reserves for devices, whatever the suffix (``con.py`` cannot be a file there).
_DEVICE_NAMES = frozenset(
    ["CON", "PRN", "AUX", "NUL", *(f"COM{k}" for k in range(1, 10)), *(f"LPT{k}" for k in range(1, 10))]
)
# What some file system cannot hold (``/``, NUL, Windows' ``\\ : * ? " < > |``), control characters,
# lone surrogates (a name that is not UTF-8), and the characters that reorder or break lines.
_UNSAFE = re.compile('[\x00-\x1f\x7f-\x9f/\\\\:*?"<>|\ud800-\udfff\u2028\u2029\u202a-\u202e\u2066-\u2069]')
#: The longest key, in characters (a folder name holds 255 bytes; UTF-8 takes up to 4 a character).
MAX_KEY = 60

_CANVAS = re.compile(r"(?P<student>[^_]+)_(?:(?P<late>late)_)?(?P<id>\d+)_(?P<attempt>\d+)_(?P<file>.+)", re.IGNORECASE)
_MOODLE_MARK = re.compile(r"_(?P<id>\d+)_assignsubmission_(?:file|onlinetext)_")
#: The file of a Gradescope export that names the students of each submission folder.
GRADESCOPE_METADATA = "submission_metadata.yml"


@dataclass(frozen=True)
class Identity:
    """A hand-in's student as its export names them; empty strings where it does not."""

    student: str = ""  #: the name as the export writes it (Canvas: ``lastfirst``)
    student_id: str = ""  #: Canvas user id, Moodle participant id, Gradescope SID
    email: str = ""  #: Gradescope only
    convention: str = ""  #: canvas, moodle, gradescope; ambiguous (no id taken); or "" when none matched
    attempt: int = -1  #: orders one student's hand-ins, later is larger (Canvas: the submission id)
    late: bool = False  #: Canvas marks late hand-ins
    file: str = ""  #: the file's name as the student gave it, where the LMS prefixed it (Canvas, Moodle)


def identity(name: str) -> Identity:
    """The student named by a Canvas or Moodle hand-in name (a file or a folder), or an empty identity."""
    name = unicodedata.normalize("NFC", name)
    marks = list(_MOODLE_MARK.finditer(name))
    match = _CANVAS.fullmatch(name)
    if len(marks) > 1 or (marks and match):
        return Identity(convention="ambiguous")
    if marks and marks[0].start() > 0:
        return Identity(name[: marks[0].start()].strip(), marks[0]["id"], convention="moodle",
                        file=name[marks[0].end():])  # fmt: skip
    if match:
        return Identity(match["student"], match["id"], convention="canvas", attempt=int(match["attempt"]),
                        late=bool(match["late"]), file=match["file"])  # fmt: skip
    return Identity()


def handed_in_name(source: str, file: str) -> str:
    """The name of the file graded as its student knows it: ``chapter2.py``, not Canvas's
    ``ivanovaolga_101012_9001012_chapter2.py`` (``source``: the hand-in's name in the export; ``file``: the
    file graded, inside it or itself)."""
    graded = file.replace("\\", "/").rsplit("/", 1)[-1] or source
    if graded == source:
        return identity(source).file or graded
    return graded


def shown_name(name: str) -> str:
    """A file name as text: exactly as on disk when it is UTF-8; bytes that are not shown as ``\\xNN``."""
    return os.fsencode(name).decode("utf-8", "backslashreplace")


def submission_key(name: str) -> str:
    """The stable, unique, readable key of the hand-in named ``name``; see the module docstring."""
    key = _UNSAFE.sub("_", unicodedata.normalize("NFC", name))
    if key.startswith((".", "=", "+", "-", "@")):  # hidden (and "." / ".."), or read as a formula
        key = "_" + key[1:]
    if key.split(".")[0].upper() in _DEVICE_NAMES:
        key = "_" + key
    key = key[:MAX_KEY]
    if key.endswith((".", " ")):  # Windows drops them
        key = key[:-1] + "_"
    if key != name:
        key = f"{key or '_'}-{name_hash(name)}"
    return key


def name_hash(name: str, digits: int = 8) -> str:
    """The first ``digits`` hex digits of the SHA-256 of a name's bytes on disk."""
    return hashlib.sha256(os.fsencode(name)).hexdigest()[:digits]


# ---- Gradescope's submission_metadata.yml ----


def gradescope_metadata(text: str) -> dict[str, Identity]:
    """Each submission folder's students from a Gradescope ``submission_metadata.yml``.

    Parsed with PyYAML's ``safe_load_all`` (no tag builds an object): the
    top-level keys name the folders, and under each, the ``:submitters:``
    list of ``:name:``, ``:sid:`` and ``:email:`` (Ruby symbols, so the keys
    are ``":name"`` and so on).  Scalars are taken as text; anything else
    where a name, id or email belongs is left out.  Several submitters (a
    group) are joined with ``"; "``.  A file that is not YAML names no one.
    """
    import yaml

    try:
        documents = [d for d in yaml.safe_load_all(text) if isinstance(d, dict)]
    except (yaml.YAMLError, ValueError, RecursionError):
        return {}
    found: dict[str, Identity] = {}
    for document in documents:
        for folder, entry in document.items():
            if not isinstance(folder, str):
                continue
            submitters = entry.get(":submitters") if isinstance(entry, dict) else None
            people = [p for p in submitters if isinstance(p, dict)] if isinstance(submitters, list) else []
            fields = {key: [_text(p.get(f":{key}")) for p in people] for key in ("name", "sid", "email")}
            digits = re.search(r"(\d+)$", folder)
            found[folder] = Identity(
                "; ".join(fields["name"]),
                "; ".join(v for v in fields["sid"] if v),
                "; ".join(v for v in fields["email"] if v),
                convention="gradescope",
                attempt=int(digits.group(1)) if digits else -1,
            )
    return found


def _text(value) -> str:
    """A scalar as text (``59`` is ``"59"``); anything else, such as a list or a table, is no text."""
    if isinstance(value, bool) or value is None or isinstance(value, (list, dict)):
        return ""
    return str(value)


