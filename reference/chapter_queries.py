"""The cgfs side of the per-feature checks: what the chapter's code decides per pixel.

For every pixel of the canvas: which sphere the primary ray meets first and
at which ``t`` (listing 4.1 with ``t_min = 1``), and, per point or
directional light, whether listing 4.3's shadow ray from that hit reaches
the light.  The decisions are cgfs's own: the listing backend's
:func:`~cgfs.listing.canvas_to_viewport` and
:func:`~cgfs.listing.closest_intersection`, called per pixel, so the checks
test the very functions students read.  A :class:`ChapterQueries` computes
the primary hits once and each ``(epsilon, interval)`` visibility once.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from cgfs import fast, listing
from cgfs.canvas import row_to_canvas_y
from cgfs.interval import Interval
from cgfs.options import RenderOptions
from cgfs.scene import AmbientLight, PointLight, Scene
from cgfs.vector import add, scale, subtract


class ChapterQueries:
    """Per-pixel ClosestIntersection answers of cgfs for one scene and canvas size.

    Parameters
    ----------
    scene : Scene
    options : RenderOptions
        Size and interval convention; epsilons are given per query.
    """

    def __init__(self, scene: Scene, options: RenderOptions):
        self.scene = scene
        self.options = options
        self._hits = None
        self._visibility = {}

    def primary_hits(self) -> tuple[np.ndarray, np.ndarray]:
        """``(index, t)``, ``(H, W)`` each: the sphere hit first (-1 none) and its ``t`` (inf none)."""
        if self._hits is None:
            scene, options = self.scene, self.options
            width, height = options.width, options.height
            index = np.full((height, width), -1, dtype=int)
            t = np.full((height, width), math.inf)
            O = scene.camera_position
            spheres = {id(s): k for k, s in enumerate(scene.spheres)}
            for row in range(height):
                y = row_to_canvas_y(row, height)
                for column in range(width):
                    D = listing.canvas_to_viewport(column - width / 2, y, scene, options)
                    sphere, closest_t = listing.closest_intersection(O, D, 1.0, math.inf, scene, options)
                    if sphere is not None:
                        index[row, column] = spheres[id(sphere)]
                        t[row, column] = closest_t
            self._hits = (index, t)
        return self._hits

    def light_visibility(self, shadow_epsilon: float, interval: Interval | None = None) -> dict:
        """Per point/directional light ``j``: ``(H, W)`` bool, the hit's shadow ray is not blocked.

        False where the primary ray hits nothing.  ``interval`` defaults to
        the options' convention.
        """
        interval = Interval(interval or self.options.interval)
        key = (float(shadow_epsilon), interval)
        if key not in self._visibility:
            self._visibility[key] = self._compute_visibility(shadow_epsilon, interval)
        return self._visibility[key]

    def _compute_visibility(self, shadow_epsilon: float, interval: Interval) -> dict:
        scene = self.scene
        options = replace(self.options, shadow_epsilon=shadow_epsilon, interval=interval)
        index, t = self.primary_hits()
        width, height = options.width, options.height
        O = scene.camera_position
        lights = [(j, light) for j, light in enumerate(scene.lights) if not isinstance(light, AmbientLight)]
        visible = {j: np.zeros((height, width), dtype=bool) for j, _ in lights}
        for row, column in zip(*np.nonzero(index >= 0)):
            D = listing.canvas_to_viewport(column - width / 2, row_to_canvas_y(row, height), scene, options)
            P = add(O, scale(float(t[row, column]), D))
            for j, light in lights:
                if isinstance(light, PointLight):
                    L, t_max = subtract(light.position, P), 1.0
                else:
                    L, t_max = light.direction, math.inf
                blocker, _ = listing.closest_intersection(P, L, options.shadow_epsilon, t_max, scene, options)
                visible[j][row, column] = blocker is None
        return visible


def canvas_directions(scene: Scene, options: RenderOptions) -> np.ndarray:
    """CanvasToViewport for every pixel at once, ``(H, W, 3)`` float64, row 0 at the top.

    The fast backend's primary rays, laid out as an image: the same bits as
    :func:`cgfs.listing.canvas_to_viewport`.
    """
    D = fast.primary_directions(scene, options)
    return D.reshape(3, options.height, options.width).transpose(1, 2, 0)


def silhouette_pixels(index: np.ndarray) -> np.ndarray:
    """Pixels whose 8-neighbourhood holds more than one sphere index (counting "none")."""
    padded = np.pad(index, 1, mode="edge")
    edge = np.zeros(index.shape, dtype=bool)
    height, width = index.shape
    for dy in (-1, 0, 1):
        for dx in (-1, 0, 1):
            edge |= padded[1 + dy : 1 + dy + height, 1 + dx : 1 + dx + width] != index
    return edge
