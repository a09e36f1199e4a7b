"""Text from outside (a student's messages and output, a hand-in's name) made safe to show.

Every string that a submission controls, or that comes from a file an
instructor was handed, passes through one of these before it reaches a
terminal, a CSV cell, a JSON document or a page:

- :func:`visible` never fails and never lets a control character through: lone
  surrogates (from ``surrogateescape`` file names, or written on purpose)
  become U+FFFD, and escape sequences, carriage returns, backspaces and the
  other C0/C1 controls are shown as ``\\x1b``-style text, so a message cannot
  clear a screen, retitle a terminal or overprint a score;
- :func:`csv_cell` also neutralises a leading ``= + - @``, which a spreadsheet would run as
  a formula (tabs and carriage returns are already written out).

HTML escaping is :mod:`cgfs.report`'s; it is applied on top of these.
"""

from __future__ import annotations

import re

#: C0 controls but tab and newline, DEL, and the C1 controls; also the Unicode line and
#: paragraph separators and the bidirectional overrides, which reorder what a reader sees.
_CONTROL = re.compile("[\x00-\x08\x0b-\x1f\x7f-\x9f\u2028\u2029\u202a-\u202e\u2066-\u2069]")
_SURROGATE = re.compile("[\ud800-\udfff]")
_FORMULA_START = ("=", "+", "-", "@")


def _escaped(match: re.Match) -> str:
    code = ord(match.group())
    return f"\\x{code:02x}" if code < 0x100 else f"\\u{code:04x}"


def visible(text: object, limit: int | None = None, *, newlines: bool = True) -> str:
    """``text`` with surrogates replaced and control characters written out, at most ``limit`` characters.

    ``newlines=False`` also writes out newlines and tabs (for one-line fields).
    A cut is marked with ``[... N more characters]``.
    """
    text = text if isinstance(text, str) else str(text)
    text = _SURROGATE.sub("\ufffd", text)
    text = _CONTROL.sub(_escaped, text)
    if not newlines:
        text = text.replace("\t", "\\t").replace("\n", "\\n")
    if limit is not None and len(text) > limit:
        rest = len(text) - limit
        text = text[:limit] + f"[... {rest} more characters]"
    return text


def csv_cell(text: object) -> str:
    """``text`` for one CSV cell: :func:`visible` on one line, a leading formula character quoted."""
    text = visible(text, newlines=False)
    if text.startswith(_FORMULA_START):
        text = "'" + text
    return text
