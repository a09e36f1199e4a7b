"""One table of a TOML file, with errors that name the file, the table and the key.

Every TOML file cgfs reads (scene files, chapter manifests and catalogues)
reports a problem the same way, as one line: ``FILE: [[sphere]] 2, key
'radius': must be > 0, got -1``, and an unknown key with the nearest known one
(``unknown key 'radis' (did you mean 'radius'?)``).  :class:`TomlTable` is
that rule; each reader adds the getters its values need and raises its own
kind of :class:`~cgfs.errors.CgfsError`.
"""

from __future__ import annotations

import difflib
from typing import Any

from .errors import CgfsError


class TomlTable:
    """One TOML table plus where it sits (``where``: ``"[canvas]"``, ``"[[check]] 2"``; None at the top)."""

    #: the error raised; a reader sets its own
    error: type[CgfsError] = CgfsError

    def __init__(self, data: Any, source: str, where: str | None):
        self.data = data
        self.source = str(source)
        self.where = where

    def _prefix(self, key: str | None = None) -> str:
        place = ", ".join(p for p in (self.where, f"key {key!r}" if key else None) if p)
        return f"{self.source}: {place}" if place else self.source

    def fail(self, key: str | None, message: str):
        """Raise :attr:`error`: ``SOURCE: WHERE, key KEY: MESSAGE``."""
        raise self.error(f"{self._prefix(key)}: {message}")

    def check_keys(self, allowed) -> None:
        """Fail on the first key not in ``allowed``, naming the nearest allowed one."""
        for key in self.data:
            if key not in allowed:
                hint = difflib.get_close_matches(key, list(allowed), n=1) if isinstance(key, str) else []
                suggestion = f" (did you mean {hint[0]!r}?)" if hint else f"; allowed: {', '.join(allowed)}"
                raise self.error(f"{self._prefix()}: unknown key {key!r}{suggestion}")
