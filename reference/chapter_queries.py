"""The cgfs side of the per-feature checks: what the chapter's code decides per pixel.

For every pixel of the canvas: which sphere the primary ray meets first and
at which ``t`` (listing 4.1 with ``t_min = 1``), and, per point or
directional light, whether listing 4.3's shadow ray from that hit reaches
the light, for any shadow epsilon and interval convention.

The decisions are the listing's, computed for all pixels at once: the
roots of IntersectRaySphere as the fast backend computes them (the same
operations in the same order, :func:`cgfs.fast.sphere_roots`), then
ClosestIntersection's choices.  ``tests/test_reference_queries.py`` holds
them to :func:`cgfs.listing.closest_intersection`, pixel by pixel.

A shadow ray is blocked exactly when some finite root lies in the interval
(ClosestIntersection keeps a root that lies in the interval and below the
best so far, which starts at infinity).  So the roots of every shadow ray
are computed once per light, and each ``(epsilon, interval)`` is a
comparison of those roots: the epsilon sweep costs next to nothing.
"""

from __future__ import annotations

import math

import numpy as np

from cgfs import fast
from cgfs.interval import Interval
from cgfs.listing import shadow_ray
from cgfs.options import RenderOptions
from cgfs.scene import AmbientLight, Scene
from cgfs.vector import add, scale

INF = math.inf


class ChapterQueries:
    """Per-pixel ClosestIntersection answers of cgfs for one scene and canvas size.

    Parameters
    ----------
    scene : Scene
    options : RenderOptions
        Size and interval convention; epsilons are given per query.
    listings : Listings, optional
        A submission's functions (:func:`cgfs.load_submission`):
        the answers are then its CanvasToViewport and ClosestIntersection's,
        called pixel by pixel (slow, and exactly what the student wrote).
    """

    def __init__(self, scene: Scene, options: RenderOptions, listings=None):
        self.scene = scene
        self.options = options
        self.listings = listings
        self._hits = None
        self._shadow_roots = None
        self._visibility = {}

    @property
    def shape(self) -> tuple[int, int]:
        return self.options.height, self.options.width

    def primary_hits(self) -> tuple[np.ndarray, np.ndarray]:
        """``(index, t)``, ``(H, W)`` each: the sphere hit first (-1 none) and its ``t`` (inf none)."""
        if self._hits is None and self.listings is not None:
            self._hits = self._listing_hits()
        if self._hits is None:
            D = fast.primary_directions(self.scene, self.options)
            index = np.full(D.shape[1], -1, dtype=int)
            closest_t = np.full(D.shape[1], INF)
            contains = self.options.interval.contains
            for k, roots in enumerate(fast.sphere_roots(self.scene.camera_position, D, self.scene)):
                # ClosestIntersection's two tests, t1 then t2, in its order
                for t in roots:
                    better = contains(t, 1.0, INF) & (t < closest_t)
                    closest_t = np.where(better, t, closest_t)
                    index = np.where(better, k, index)
            self._hits = (index.reshape(self.shape), closest_t.reshape(self.shape))
        return self._hits

    def _roots_towards_lights(self) -> dict:
        """Per point/directional light: the hit pixels, each sphere's two shadow-ray roots and ``t_max``."""
        if self._shadow_roots is None:
            index, t = self.primary_hits()
            hit = np.flatnonzero(index.ravel() >= 0)
            D = fast.primary_directions(self.scene, self.options)[:, hit]
            P = np.array(add(self.scene.camera_position, scale(t.ravel()[hit], D)))
            self._shadow_roots = {}
            for j, light in enumerate(self.scene.lights):
                if isinstance(light, AmbientLight):
                    continue
                L, t_max = shadow_ray(light, P)
                L = np.array(np.broadcast_arrays(*L))
                roots = [root for pair in fast.sphere_roots(P, L, self.scene) for root in pair]
                self._shadow_roots[j] = (hit, roots, t_max)
        return self._shadow_roots

    def light_visibility(self, shadow_epsilon: float, interval: Interval | None = None) -> dict:
        """Per point/directional light ``j``: ``(H, W)`` bool, the hit's shadow ray is not blocked.

        False where the primary ray hits nothing.  ``interval`` defaults to
        the options' convention.
        """
        interval = Interval(interval or self.options.interval)
        key = (float(shadow_epsilon), interval)
        if key not in self._visibility and self.listings is not None:
            self._visibility[key] = self._listing_visibility(float(shadow_epsilon), interval)
        if key not in self._visibility:
            visible = {}
            for j, (hit, roots, t_max) in self._roots_towards_lights().items():
                blocked = np.zeros(hit.size, dtype=bool)
                for root in roots:
                    blocked |= interval.contains(root, shadow_epsilon, t_max) & (root < INF)
                mask = np.zeros(self.shape[0] * self.shape[1], dtype=bool)
                mask[hit] = ~blocked
                visible[j] = mask.reshape(self.shape)
            self._visibility[key] = visible
        return self._visibility[key]

    # ---- A submission's answers, pixel by pixel ----

    def _pixel_rays(self):
        from cgfs.pixels import row_to_canvas_y

        width, height = self.options.width, self.options.height
        for row in range(height):
            for column in range(width):
                x, y = column - width / 2, row_to_canvas_y(row, height)
                yield row, column, self.listings.canvas_to_viewport(x, y, self.scene, self.options)

    def _listing_hits(self):
        index = np.full(self.shape, -1, dtype=int)
        t = np.full(self.shape, INF)
        number = {id(s): k for k, s in enumerate(self.scene.spheres)}
        O = self.scene.camera_position
        for row, column, D in self._pixel_rays():
            sphere, closest_t = self.listings.closest_intersection(O, D, 1.0, INF, self.scene, self.options)
            if sphere is not None:
                index[row, column], t[row, column] = number[id(sphere)], closest_t
        return index, t

    def _listing_visibility(self, shadow_epsilon: float, interval: Interval) -> dict:
        from dataclasses import replace

        options = replace(self.options, shadow_epsilon=shadow_epsilon, interval=interval)
        index, t = self.primary_hits()
        lights = [(j, light) for j, light in enumerate(self.scene.lights) if not isinstance(light, AmbientLight)]
        visible = {j: np.zeros(self.shape, dtype=bool) for j, _ in lights}
        for row, column, D in self._pixel_rays():
            if index[row, column] < 0:
                continue
            P = add(self.scene.camera_position, scale(float(t[row, column]), D))
            for j, light in lights:
                L, t_max = shadow_ray(light, P)
                blocker, _ = self.listings.closest_intersection(P, L, shadow_epsilon, t_max, self.scene, options)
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
