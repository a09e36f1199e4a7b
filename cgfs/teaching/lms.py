"""Who handed a submission in: the naming conventions of LMS exports, and each submission's key.

An export names each hand-in after its student.  :func:`identity` reads the
conventions of

- **Canvas**: ``lastfirst_userid_submissionid_file`` (``lastfirst_late_...``
  for a late one), e.g. ``mullerzoe_12345_678901_chapter4.py``;
- **Moodle**: ``Full Name_participantid_assignsubmission_file_`` (a folder)
  or ``Full Name_participantid_assignsubmission_file_chapter4.py``;

and :func:`gradescope_metadata` reads the ``submission_metadata.yml`` of a
Gradescope "export submissions" folder, which names the students of each
``submission_NNN`` folder.  Where no convention matches, the identity is
empty.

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
_MOODLE = re.compile(r"(?P<student>.+?)_(?P<id>\d+)_assignsubmission_(?:file|onlinetext)_(?P<file>.*)")
#: The file of a Gradescope export that names the students of each submission folder.
GRADESCOPE_METADATA = "submission_metadata.yml"


@dataclass(frozen=True)
class Identity:
    """A hand-in's student as its export names them; empty strings where it does not."""

    student: str = ""  #: the name as the export writes it (Canvas: ``lastfirst``)
    student_id: str = ""  #: Canvas user id, Moodle participant id, Gradescope SID
    email: str = ""  #: Gradescope only
    convention: str = ""  #: canvas, moodle, gradescope, or "" when none matched
    attempt: int = -1  #: orders one student's hand-ins, later is larger (Canvas: the submission id)
    late: bool = False  #: Canvas marks late hand-ins


def identity(name: str) -> Identity:
    """The student named by a Canvas or Moodle hand-in name (a file or a folder), or an empty identity."""
    name = unicodedata.normalize("NFC", name)
    match = _MOODLE.fullmatch(name)
    if match:
        return Identity(match["student"].strip(), match["id"], convention="moodle")
    match = _CANVAS.fullmatch(name)
    if match:
        return Identity(
            match["student"], match["id"], convention="canvas", attempt=int(match["attempt"]), late=bool(match["late"])
        )
    return Identity()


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

_TOP_KEY = re.compile(r"(?P<key>[^\s#:'\"][^:]*|'[^']*'|\"[^\"]*\"):\s*(?:#.*)?")
_FIELD = re.compile(r"(?P<indent> *)(?P<dash>- +)?:?(?P<key>[A-Za-z_]+):(?:\s+(?P<value>.*))?")


def gradescope_metadata(text: str) -> dict[str, Identity]:
    """Each submission folder's students from a Gradescope ``submission_metadata.yml``.

    Reads the one subset of YAML that file uses for this (no YAML library
    needed): top-level keys naming the folders, and under each, the
    ``:submitters:`` list of ``:name:``, ``:sid:`` and ``:email:``.  Every
    other key is skipped, block scalars included.  Several submitters (a
    group) are joined with ``"; "``.
    """
    people: dict[str, list[dict[str, str]]] = {}
    attempts: dict[str, int] = {}
    folder = None
    submitters_indent = None  # the indent of ":submitters:" while inside its list
    for raw in text.replace("\r\n", "\n").split("\n"):
        line = raw.rstrip()
        if not line.strip() or line.lstrip().startswith("#") or line in ("---", "..."):
            continue
        if not line.startswith((" ", "-")):
            top = _TOP_KEY.fullmatch(line)
            folder = _scalar(top["key"]) if top else None
            submitters_indent = None
            if folder is not None:
                people.setdefault(folder, [])
                digits = re.search(r"(\d+)$", folder)
                attempts[folder] = int(digits.group(1)) if digits else -1
            continue
        if folder is None:
            continue
        field = _FIELD.fullmatch(line)
        if field is None:
            continue
        indent = len(field["indent"])
        if field["key"] == "submitters" and not field["dash"]:
            submitters_indent = indent
            continue
        if submitters_indent is None:
            continue
        if indent < submitters_indent or (indent == submitters_indent and not field["dash"]):
            submitters_indent = None  # the next key of the submission: the list has ended
            continue
        if field["dash"]:
            people[folder].append({})
        if people[folder] and field["key"] in ("name", "sid", "email"):
            people[folder][-1][field["key"]] = _scalar(field["value"] or "")
    return {
        folder: Identity(
            "; ".join(p.get("name", "") for p in found),
            "; ".join(p.get("sid", "") for p in found if p.get("sid")),
            "; ".join(p.get("email", "") for p in found if p.get("email")),
            convention="gradescope",
            attempt=attempts[folder],
        )
        for folder, found in people.items()
    }


_ESCAPES = {"n": "\n", "t": "\t", "\\": "\\", '"': '"', "/": "/", "0": "\0", "r": "\r", " ": " "}


def _scalar(value: str) -> str:
    """A YAML scalar as text: plain, 'single-quoted' or "double-quoted" (with its escapes)."""
    value = value.strip()
    if len(value) >= 2 and value[0] == value[-1] == "'":
        return value[1:-1].replace("''", "'")
    if len(value) >= 2 and value[0] == value[-1] == '"':
        return re.sub(r"\\(x[0-9a-fA-F]{2}|u[0-9a-fA-F]{4}|U[0-9a-fA-F]{8}|.)", _unescape, value[1:-1])
    return re.sub(r"\s+#.*$", "", value)


def _unescape(match: re.Match) -> str:
    code = match.group(1)
    if code[0] in "xuU" and len(code) > 1:
        return chr(int(code[1:], 16)) if int(code[1:], 16) < 0x110000 else "\ufffd"
    return _ESCAPES.get(code, code)
