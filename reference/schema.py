"""``conformance.json``: the version of its layout, and reading a document back.

:func:`~cgfs.reference.conformance.run_conformance` writes the document and
:mod:`cgfs.reference.report` reads it; both take the layout's version from
here, so neither imports the other for it.  The layout itself is documented
in ``docs/conformance.md``.
"""

from __future__ import annotations

import json
from pathlib import Path

from cgfs.errors import CgfsError

#: Version tag of the JSON layout: renaming or removing a documented key changes it.
SCHEMA = "cgfs-conformance/1"


def load_document(path: Path) -> dict:
    """Read a ``conformance.json``; one-line errors for a missing, unreadable or foreign file."""
    try:
        document = json.loads(Path(path).read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise CgfsError(f"{path}: no such file (give the conformance.json that 'cgfs conform' wrote)") from None
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise CgfsError(f"{path}: not a readable conformance.json ({exc.__class__.__name__})") from None
    if not isinstance(document, dict) or document.get("schema") != SCHEMA:
        found = document.get("schema") if isinstance(document, dict) else type(document).__name__
        raise CgfsError(f"{path}: not a conformance report of schema {SCHEMA!r} (found {found!r})")
    if not isinstance(document.get("scenes"), dict):
        raise CgfsError(f"{path}: has no 'scenes' table")
    return document
