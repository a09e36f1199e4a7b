"""A small progress bar for renders that take more than a moment.

Drawn on standard error, only when it is a terminal, and only once the work
has run for :data:`DELAY` seconds, so quick renders and logs stay clean.
"""

from __future__ import annotations

import sys
import time
from typing import TextIO

#: Seconds before the bar first appears.
DELAY = 0.5


class ProgressBar:
    """``bar(done, total)`` redraws; :meth:`close` ends the line."""

    def __init__(self, label: str, stream: TextIO | None = None, width: int = 30):
        self.label = label
        self.stream = stream if stream is not None else sys.stderr
        self.width = width
        self.start = time.monotonic()
        self.shown = False
        self.enabled = bool(getattr(self.stream, "isatty", lambda: False)())

    def __call__(self, done: int, total: int) -> None:
        if not self.enabled:
            return
        elapsed = time.monotonic() - self.start
        if elapsed < DELAY and done < total:
            return
        if not self.shown and done >= total:
            return  # finished before the bar was ever needed
        fraction = done / total if total else 1.0
        filled = int(round(self.width * fraction))
        eta = elapsed / fraction - elapsed if fraction > 0 else 0.0
        bar = "#" * filled + "-" * (self.width - filled)
        self.stream.write(f"\r{self.label} [{bar}] {fraction:6.1%}  {elapsed:5.1f}s elapsed, {eta:5.1f}s left")
        self.stream.flush()
        self.shown = True

    def close(self) -> None:
        if self.shown:
            self.stream.write("\n")
            self.stream.flush()
