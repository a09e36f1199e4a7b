"""The one TOML reader: a file parsed, and its tables read, with errors that name the file, the table and the key.

Every TOML file cgfs reads (scene files, ``chapter.toml``, the exercises'
manifests, the mistake catalogues) is parsed by :func:`parse_toml` or
:func:`read_toml` and reports a problem the same way, as one line: ``FILE:
[[sphere]] 2, key 'radius': must be > 0, got -1``, and an unknown key with the
nearest known one (``unknown key 'radis' (did you mean 'radius'?)``).
:class:`TomlTable` is that rule; each reader adds the getters its values need
and raises its own kind of :class:`~cgfs.errors.CgfsError`.
"""

from __future__ import annotations

import difflib
import tomllib
from pathlib import Path
from typing import Any

from .errors import CgfsError

_UTF8_BOM = b"\xef\xbb\xbf"


def parse_toml(raw: bytes, source: str, error: type[CgfsError] = CgfsError, noun: str = "TOML file") -> dict:
    """TOML bytes (UTF-8, with or without a byte order mark) as a dict, or one line raised as ``error``.

    ``noun`` says what the file should have been (``"scene file"``, ``"manifest"``).
    """
    if raw.startswith(_UTF8_BOM):
        raw = raw[len(_UTF8_BOM) :]
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError:
        raise error(f"{source}: not a TOML {noun} (not UTF-8 text)") from None
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise error(f"{source}: not valid TOML: {exc}") from None
    except RecursionError:
        raise error(f"{source}: not a {noun}: arrays or tables nested too deeply") from None


def read_toml(
    path: Path, error: type[CgfsError] = CgfsError, noun: str = "TOML file", missing: str = "missing"
) -> dict:
    """The TOML file at ``path`` as a dict (:func:`parse_toml`); ``missing`` is said of a file that is not there."""
    try:
        raw = Path(path).read_bytes()
    except FileNotFoundError:
        raise error(f"{path}: {missing}") from None
    except OSError as exc:
        raise error(f"{path}: cannot be read: {exc.strerror or exc}") from None
    return parse_toml(raw, str(path), error, noun)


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

    def value(self, key, kind: type, default: Any = ...):
        """The value of ``key``, which must be of type ``kind`` (an int is a float too); ``default`` if absent,
        and a failure if absent without one."""
        if key not in self.data:
            if default is ...:
                self.fail(key, "missing")
            return default
        found = self.data[key]
        if kind is float and type(found) is int:
            found = float(found)
        if type(found) is not kind:
            self.fail(key, f"must be a {kind.__name__}, got {found!r}")
        return found
