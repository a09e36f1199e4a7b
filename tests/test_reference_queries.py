"""cgfs's per-pixel decisions for the checks equal the listing's, pixel by pixel (no Mitsuba needed)."""

import math

import numpy as np
import pytest

import cgfs
from cgfs import listing
from cgfs.camera import camera_ray
from cgfs.interval import Interval
from cgfs.listing import shadow_ray
from cgfs.reference import chapter_queries
from cgfs.scene import AmbientLight
from cgfs.vector import add, scale

from .paths import EVERY_SHIPPED_SCENE, SHIPPED_SCENES

SIZE = 24


def _listing_answers(scene, options, epsilon, interval):
    """Primary hits and light visibility from listing.closest_intersection, one pixel at a time."""
    from dataclasses import replace

    options = replace(options, interval=interval)
    height, width = options.height, options.width
    index = np.full((height, width), -1)
    t = np.full((height, width), math.inf)
    lights = [(j, light) for j, light in enumerate(scene.lights) if not isinstance(light, AmbientLight)]
    visible = {j: np.zeros((height, width), dtype=bool) for j, _ in lights}
    for row in range(height):
        for column in range(width):
            _, D = camera_ray(column - width / 2, height / 2 - row - 1, scene, options)  # turned or not
            sphere, closest_t = listing.closest_intersection(scene.camera_position, D, 1.0, math.inf, scene, options)
            if sphere is None:
                continue
            index[row, column] = scene.spheres.index(sphere)
            t[row, column] = closest_t
            P = add(scene.camera_position, scale(closest_t, D))
            for j, light in lights:
                L, t_max = shadow_ray(light, P)
                blocker, _ = listing.closest_intersection(P, L, epsilon, t_max, scene, options)
                visible[j][row, column] = blocker is None
    return index, t, visible


@pytest.mark.parametrize("path", EVERY_SHIPPED_SCENE, ids=lambda p: p.stem)
def test_vectorized_queries_equal_the_listing(path):
    scene = cgfs.load_scene(path)
    options = cgfs.resolve_options(scene, width=SIZE, height=SIZE)
    queries = chapter_queries.ChapterQueries(scene, options)
    for epsilon in (0.0, 1e-9, 0.001, 0.5):
        for interval in Interval:
            index, t, visible = _listing_answers(scene, options, epsilon, interval)
            if interval == options.interval:
                ids, ts = queries.primary_hits()
                assert np.array_equal(ids, index)
                assert np.array_equal(ts, t)  # the same bits, inf where nothing is hit
            ours = queries.light_visibility(epsilon, interval)
            assert set(ours) == set(visible)
            for j in visible:
                assert np.array_equal(ours[j], visible[j]), (path.stem, epsilon, interval, j)


def test_acne_shows_at_t_min_zero():
    scene = cgfs.load_scene(next(p for p in SHIPPED_SCENES if p.stem == "official-shadows-demo"))
    options = cgfs.resolve_options(scene, width=64, height=64)
    queries = chapter_queries.ChapterQueries(scene, options)
    ids, _ = queries.primary_hits()
    acne = queries.light_visibility(0.0, Interval.CLOSED)
    clean = queries.light_visibility(0.001, Interval.CLOSED)
    ground = ids == 3
    assert np.mean(clean[2][ground] & ~acne[2][ground]) > 0.05
