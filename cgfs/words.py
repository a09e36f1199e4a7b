"""Counted words in messages: ``1 submission``, ``2 submissions``, never ``1 submissions``."""

from __future__ import annotations


def plural(n: int, word: str, words: str | None = None) -> str:
    """``n`` and ``word``, or ``words`` (default ``word + "s"``) where ``n`` is not 1."""
    return f"{n} {word if n == 1 else words or word + 's'}"


__all__ = ["plural"]
