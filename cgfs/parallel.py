"""The thread pool both fast renderers split a canvas on.

The numpy twin (:mod:`cgfs.fast`) hands it chunks of rays, the compiled
kernel (:mod:`cgfs.compiled`) bands of rows; both release the GIL while they
compute (numpy inside its loops, the kernel through ctypes), so threads run
on separate cores.  Each task writes its own part of one output array, so
the order in which tasks finish changes no bit.
"""

from __future__ import annotations

import os
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor


def run_in_threads(work: Callable[[int], None], starts: range, threads: int | None = None) -> None:
    """``work(start)`` for every start, on ``threads`` threads (default: one per core, at most one per start)."""
    workers = threads or min(len(starts), os.cpu_count() or 1)
    if workers <= 1:
        for start in starts:
            work(start)
    else:
        with ThreadPoolExecutor(max_workers=workers) as pool:
            list(pool.map(work, starts))
