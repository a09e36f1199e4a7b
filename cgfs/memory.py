"""The memory budget: estimated before anything is allocated, and what sizes the fast backend's chunks.

A render needs memory in two parts:

* per pixel, the float canvas and the arrays that quantize it and write the
  PNG (:data:`PIXEL_BYTES`), whatever the backend;
* in the fast backend, per ray of a chunk being traced, arrays that grow
  with the number of spheres: for every sphere, ``O - C`` and ``<CO, CO> - r^2``
  at the hit points and at the reflected rays' origins
  (:data:`SPHERE_RAY_BYTES` per ray and sphere, plus :data:`RAY_BYTES`).

The second part is kept within the budget by making chunks smaller when a
scene has many spheres: rays are independent, so the chunk size changes no
bit of the result.  The first part cannot be chunked; a canvas that does not
fit is refused up front with one line.

The budget is :data:`DEFAULT_BUDGET` unless ``CGFS_MEMORY_BUDGET`` says
otherwise (``8G``, ``512M``, or bytes).
"""

from __future__ import annotations

import os
import re

from .errors import OptionsError

#: The environment variable that sets the budget.
BUDGET_VARIABLE = "CGFS_MEMORY_BUDGET"
#: The budget when the variable is unset: 4 GiB.
DEFAULT_BUDGET = 4 << 30
#: Bytes per pixel outside the tracing: the canvas, the traced colours, the
#: ray directions, then the quantization's temporaries and the PNG's pixels.
PIXEL_BYTES = 112
#: Bytes per ray and sphere while a chunk is traced (measured with
#: tracemalloc at 62.7 on a scene where every ray hits and reflects).
SPHERE_RAY_BYTES = 72
#: Bytes per ray of a chunk that do not depend on the sphere count.
RAY_BYTES = 1024
#: Fewest rays per chunk worth tracing; a scene that needs fewer is refused.
MIN_CHUNK_RAYS = 64

_UNITS = {"": 1, "K": 1 << 10, "M": 1 << 20, "G": 1 << 30, "T": 1 << 40}


def memory_budget() -> int:
    """The budget in bytes: ``CGFS_MEMORY_BUDGET`` if set, else :data:`DEFAULT_BUDGET`."""
    text = os.environ.get(BUDGET_VARIABLE, "").strip()
    if not text:
        return DEFAULT_BUDGET
    match = re.fullmatch(r"(\d+(?:\.\d+)?)\s*([KMGT]?)i?B?", text, flags=re.IGNORECASE)
    if not match or float(match.group(1)) <= 0:
        raise OptionsError(f"{BUDGET_VARIABLE}: must be a size such as 8G, 512M or a number of bytes, got {text!r}")
    return int(float(match.group(1)) * _UNITS[match.group(2).upper()])


def workers() -> int:
    """Threads the fast backend traces with at most."""
    return os.cpu_count() or 1


def chunk_ray_bytes(n_spheres: int) -> int:
    """Bytes one ray of a chunk needs while it is traced among ``n_spheres`` spheres."""
    return SPHERE_RAY_BYTES * n_spheres + RAY_BYTES


def rays_per_chunk(n_spheres: int, n_pixels: int, preferred: int, budget: int | None = None) -> int:
    """How many rays the fast backend traces at once: ``preferred``, or fewer for many spheres.

    Each of :func:`workers` threads may hold one chunk; together they stay
    within what the budget leaves beside the canvas.
    """
    budget = memory_budget() if budget is None else budget
    room = max(budget - PIXEL_BYTES * n_pixels, 0)
    per_chunk = room // workers()
    return max(1, min(preferred, per_chunk // chunk_ray_bytes(n_spheres)))


def render_bytes(n_pixels: int, n_spheres: int, backend: str) -> int:
    """The least memory a render needs: the canvas, and in the numpy backend one smallest chunk.

    ``fast`` counts as numpy, the backend it falls back to where the compiled kernel cannot run.
    """
    fixed = PIXEL_BYTES * n_pixels
    if backend not in ("fast", "numpy"):
        return fixed
    return fixed + min(MIN_CHUNK_RAYS, n_pixels) * chunk_ray_bytes(n_spheres)


def check_render_memory(width: int, height: int, n_spheres: int, backend: str) -> None:
    """Refuse, in one line, a render that cannot stay within the budget."""
    budget = memory_budget()
    needed = render_bytes(width * height, n_spheres, backend)
    if needed > budget:
        spheres = "sphere" if n_spheres == 1 else "spheres"
        raise OptionsError(
            f"rendering {width}x{height} with {n_spheres:,} {spheres} needs about {format_bytes(needed)} of memory, "
            f"more than the budget of {format_bytes(budget)}; render smaller or set {BUDGET_VARIABLE} higher"
        )


def format_bytes(n: int) -> str:
    """``n`` bytes as a short figure in binary units: ``5.8 GiB``."""
    for unit, size in (("TiB", 1 << 40), ("GiB", 1 << 30), ("MiB", 1 << 20), ("KiB", 1 << 10)):
        if n >= size:
            return f"{n / size:.1f} {unit}"
    return f"{n} bytes"
