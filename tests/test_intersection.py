"""IntersectRaySphere (chapter 2) and ClosestIntersection (listing 4.1), by hand."""

import math

import pytest

from cgfs import Interval, RenderOptions, Scene, Sphere
from cgfs.listing import closest_intersection, intersect_ray_sphere

O = (0.0, 0.0, 0.0)
Z = (0.0, 0.0, 1.0)


def sphere(center, radius=1.0):
    return Sphere(center=center, radius=radius, color=(255.0, 255.0, 255.0))


def options(interval="closed"):
    return RenderOptions(width=10, height=10, interval=interval)


def test_roots_come_plus_root_first():
    # a = 1, b = -6, c = 8: roots 4 (with +sqrt) and 2 (with -sqrt)
    assert intersect_ray_sphere(O, Z, sphere((0.0, 0.0, 3.0))) == (4.0, 2.0)


def test_unnormalized_direction_scales_the_roots():
    # D = (0, 0, 2): a = 4, b = -12, c = 8, discriminant 16 -> t = 2 and 1
    assert intersect_ray_sphere(O, (0.0, 0.0, 2.0), sphere((0.0, 0.0, 3.0))) == (2.0, 1.0)


def test_tangent_ray_gives_one_double_root():
    # touches the sphere at (0, 0, 3): discriminant exactly 0
    assert intersect_ray_sphere(O, Z, sphere((1.0, 0.0, 3.0))) == (3.0, 3.0)


def test_miss_gives_infinities():
    assert intersect_ray_sphere(O, Z, sphere((3.0, 0.0, 3.0))) == (math.inf, math.inf)


def test_sphere_behind_the_origin_has_negative_roots_and_is_not_hit():
    assert intersect_ray_sphere(O, Z, sphere((0.0, 0.0, -3.0))) == (-2.0, -4.0)
    scene = Scene(spheres=(sphere((0.0, 0.0, -3.0)),), lights=())
    assert closest_intersection(O, Z, 1.0, math.inf, scene, options()) == (None, math.inf)


def test_origin_inside_sphere_hits_the_far_side():
    big = sphere((0.0, 0.0, 0.0), radius=5.0)
    assert intersect_ray_sphere(O, Z, big) == (5.0, -5.0)
    scene = Scene(spheres=(big,), lights=())
    assert closest_intersection(O, Z, 0.001, math.inf, scene, options()) == (big, 5.0)


def test_closest_of_several_spheres_wins_whatever_their_order():
    near, far = sphere((0.0, 0.0, 3.0)), sphere((0.0, 0.0, 10.0))
    for spheres in ((near, far), (far, near)):
        scene = Scene(spheres=spheres, lights=())
        assert closest_intersection(O, Z, 1.0, math.inf, scene, options()) == (near, 2.0)


@pytest.mark.parametrize(
    "interval, t_min, t_max, expected_t",
    [
        ("closed", 2.0, math.inf, 2.0),  # a root exactly on t_min counts in [t_min, t_max]
        ("open", 2.0, math.inf, 4.0),  # ... but not in (t_min, t_max): the far root remains
        ("closed", 2.5, 4.0, 4.0),  # a root exactly on t_max counts when closed
        ("open", 2.5, 4.0, math.inf),  # ... and not when open
        ("open", 1.9, 4.1, 2.0),
        ("closed", 4.5, math.inf, math.inf),
    ],
)
def test_interval_convention_at_the_bounds(interval, t_min, t_max, expected_t):
    s = sphere((0.0, 0.0, 3.0))  # roots 2 and 4
    scene = Scene(spheres=(s,), lights=())
    hit, t = closest_intersection(O, Z, t_min, t_max, scene, options(interval))
    assert t == expected_t
    assert (hit is s) == (expected_t != math.inf)


def test_interval_contains_is_the_one_place_the_convention_lives():
    assert Interval.CLOSED.contains(1.0, 1.0, 2.0) and Interval.CLOSED.contains(2.0, 1.0, 2.0)
    assert not Interval.OPEN.contains(1.0, 1.0, 2.0) and not Interval.OPEN.contains(2.0, 1.0, 2.0)
    assert Interval.OPEN.contains(1.5, 1.0, 2.0)


def test_a_ray_without_direction_meets_nothing():
    # a point light exactly at P gives L = 0; the shadow ray must not divide by zero
    assert intersect_ray_sphere(O, (0.0, 0.0, 0.0), sphere((0.0, 0.0, 0.5))) == (math.inf, math.inf)
    assert intersect_ray_sphere(O, (0.0, 0.0, 1e-170), sphere((0.0, 0.0, 3.0))) == (math.inf, math.inf)
