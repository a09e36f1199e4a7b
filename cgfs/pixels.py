"""Screen pixels and canvas coordinates: the one mapping between them, and a blank canvas.

Screen pixels are ``(column, row)`` from the top left; canvas coordinates are
``(x, y)`` from the middle, ``y`` up (chapter 1).  PutPixel and everything that
names a pixel (the step-through, the probes, the fast backend) use these
functions, so the mapping is written once.

This module is part of what a grading sandbox holds (``docs/sandbox.md``): it
imports nothing at load time, and numpy only when a canvas is made.
"""

from __future__ import annotations


def row_to_canvas_y(row, height: int):
    """Screen row (0 at the top) to canvas ``y`` (0 in the middle, up), and back.

    PutPixel's ``row = Ch/2 - y - 1`` solved for ``y`` is the same
    expression, ``y = Ch/2 - row - 1``: the mapping is its own inverse, so
    this one function serves both directions.  Works on numbers and arrays.
    """
    return height / 2 - row - 1


def canvas_point(column, row, width: int, height: int):
    """Canvas ``(x, y)`` of screen pixel ``(column, row)``: the inverse of PutPixel."""
    return column - width / 2, row_to_canvas_y(row, height)


def new_canvas(width: int, height: int):
    """A black float canvas of ``height`` rows and ``width`` columns (a numpy array)."""
    import numpy as np  # here, not at the top: the sandbox's child starts without numpy

    return np.zeros((height, width, 3), dtype=np.float64)
