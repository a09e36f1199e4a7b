"""The numpy twin: the listings vectorized over all rays with numpy.

The ``fast`` backend runs this where the compiled kernel
(:mod:`cgfs.compiled`) cannot run.  Same scene, same options, same float
canvas as :mod:`cgfs.listing`, bit for bit.  That holds because every floating-point operation below is the one the
listing performs, in the same order, on float64: IEEE 754 makes ``+ - * /``
and ``sqrt`` exact-rounded, so numpy elementwise gives the listing's bits.
Two traps are avoided on purpose:

* no ``@``, ``einsum`` or ``sum``: dot products are written out
  ``a0*b0 + a1*b1 + a2*b2`` in the listing's order;
* ``np.float_power`` instead of ``np.power``: on AVX-512 machines numpy's
  ``power`` uses a SIMD approximation that differs from C's ``pow`` (the
  listing's ``math.pow``) in the last bit for about 4% of inputs.

Reflections are traced without recursion: a forward pass follows the
reflective rays level by level, keeping each level's local colour and ``r``;
a backward pass then mixes ``local * (1 - r) + reflected * r`` from the
deepest level up, which is exactly the order in which listing 4.4's
recursion returns.  Rays are processed in chunks, in parallel threads
(numpy releases the GIL inside its loops).
"""

from __future__ import annotations

import math

import numpy as np

from .memory import rays_per_chunk
from .model import modelled_scene, rotated
from .options import Lighting, RenderOptions
from .parallel import run_in_threads
from .pixels import row_to_canvas_y
from .scene import NO_SPECULAR, AmbientLight, PointLight, Scene

INF = math.inf

#: Rays per chunk. Measured on two cores with two threads: smaller chunks
#: lose more to the GIL between numpy calls, larger ones fall out of cache.
CHUNK_RAYS = 65536


# ---- vectors are (3, n) arrays: one contiguous row per component ----


def _dot(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    # (a0 b0 + a1 b1) + a2 b2, accumulated in place to spare temporaries
    result = a[0] * b[0]
    result += a[1] * b[1]
    result += a[2] * b[2]
    return result


def _length(v: np.ndarray) -> np.ndarray:
    return np.sqrt(_dot(v, v))


def _column(v) -> np.ndarray:
    """A scene vector as a (3, 1) array, to broadcast against (3, n) ones."""
    return np.asarray(v, dtype=np.float64).reshape(3, 1)


class _SceneArrays:
    """The scene's spheres and lights as arrays, indexed by sphere id."""

    def __init__(self, scene: Scene):
        self.spheres = scene.spheres
        self.centers = np.array([s.center for s in scene.spheres], dtype=np.float64).reshape(-1, 3).T.copy()
        self.colors = np.array([s.color for s in scene.spheres], dtype=np.float64).reshape(-1, 3).T.copy()
        self.specular = np.array([s.specular for s in scene.spheres], dtype=np.float64)
        self.reflective = np.array([s.reflective for s in scene.spheres], dtype=np.float64)
        self.lights = scene.lights
        self.background = _column(scene.background)


# ---- IntersectRaySphere and ClosestIntersection (listing 4.1) ----


def _origin_terms(O: np.ndarray, sa: _SceneArrays) -> list[tuple[np.ndarray, np.ndarray]]:
    """Per sphere, the parts of IntersectRaySphere that depend on the origin only.

    ``CO = O - center`` and ``c = <CO, CO> - r^2`` are the same for every ray
    leaving ``O``, so the shadow rays of all lights share them.
    """
    terms = []
    for k, sphere in enumerate(sa.spheres):
        CO = O - sa.centers[:, k : k + 1]
        c = _dot(CO, CO)
        c -= sphere.radius * sphere.radius
        terms.append((CO, c))
    return terms


class _Directions:
    """Ray directions ``D`` with the parts of IntersectRaySphere that depend on ``D`` only.

    ``a = <D, D>``, ``4 a`` and ``2 a`` are the same for every sphere;
    computing them once gives the same bits as computing them per sphere.
    """

    def __init__(self, D: np.ndarray):
        self.D = D
        self.a = _dot(D, D)
        self.four_a = 4 * self.a
        self.two_a = 2 * self.a
        self.has_zero = not np.all(self.a != 0)  # D = 0 somewhere: such a ray meets nothing


def _roots(CO: np.ndarray, c: np.ndarray, rays: _Directions):
    """The roots of the rays that meet one sphere.

    Returns ``(idx, t1, t2)``: the indices of the rays whose discriminant is
    not negative (and whose direction is not zero), and their two roots.  Every other ray's roots are
    ``(inf, inf)``, which no interval test accepts as better than infinity.
    """
    b = _dot(CO, rays.D)
    b *= 2
    discriminant = b * b
    discriminant -= rays.four_a * c
    meets = discriminant >= 0
    if rays.has_zero:
        meets &= rays.a != 0
    idx = np.flatnonzero(meets)
    two_a = rays.two_a
    if idx.size < discriminant.size:
        b, discriminant = b[idx], discriminant[idx]
        if two_a.size > 1:
            two_a = two_a[idx]
    root = np.sqrt(discriminant)
    t1 = (-b + root) / two_a
    t2 = (-b - root) / two_a
    return idx, t1, t2


def sphere_roots(O, D: np.ndarray, scene: Scene) -> list[tuple[np.ndarray, np.ndarray]]:
    """IntersectRaySphere for many rays and every sphere: per sphere ``(t1, t2)``, ``inf`` where a ray misses.

    ``O`` is a 3-tuple or a ``(3, n)`` array, ``D`` a ``(3, n)`` array; the
    roots are the listing's bits (those :func:`_roots` gives the renderer).
    """
    rays = _Directions(np.asarray(D, dtype=np.float64).reshape(3, -1))
    origin = np.asarray(O, dtype=np.float64).reshape(3, -1)
    (n,) = np.broadcast_shapes(rays.D.shape[1:], origin.shape[1:])
    roots = []
    for CO, c in _origin_terms(origin, _SceneArrays(scene)):
        idx, t1, t2 = _roots(CO, c, rays)
        full1, full2 = np.full(n, INF), np.full(n, INF)
        full1[idx], full2[idx] = t1, t2
        roots.append((full1, full2))
    return roots


def _closest_intersection(terms, rays: _Directions, t_min, t_max, options: RenderOptions):
    """Per ray: the id of the nearest sphere hit (-1 for none) and its ``t``.

    The listing tests ``t1`` and then ``t2`` against the best so far.  As
    ``t2 <= t1`` always (``a > 0``), that keeps ``t2`` when it lies in the
    interval, else ``t1`` when it does; the same choice is made here in one
    step per sphere.
    """
    n = rays.D.shape[1]  # primary and reflected rays: one direction per ray
    closest_t = np.full(n, INF)
    closest_id = np.full(n, -1, dtype=np.intp)
    contains = options.interval.contains
    for k, (CO, c) in enumerate(terms):
        idx, t1, t2 = _roots(CO, c, rays)
        t = np.where(contains(t2, t_min, t_max), t2, np.where(contains(t1, t_min, t_max), t1, INF))
        better = t < closest_t[idx]
        where = idx[better]
        closest_t[where] = t[better]
        closest_id[where] = k
    return closest_id, closest_t


def _blocked(n: int, terms, rays: _Directions, t_min, t_max, options: RenderOptions) -> np.ndarray:
    """Per shadow ray: whether ClosestIntersection would find any sphere.

    The listing keeps a root when it lies in the interval and is below the
    best so far, which starts at infinity; so a ray is blocked exactly when
    some finite root lies in the interval.  ``n`` is the number of rays (a
    directional light's single direction is broadcast over all of them).
    """
    blocked = np.zeros(n, dtype=bool)
    contains = options.interval.contains
    for CO, c in terms:
        idx, t1, t2 = _roots(CO, c, rays)
        hit = (contains(t1, t_min, t_max) & (t1 < INF)) | (contains(t2, t_min, t_max) & (t2 < INF))
        blocked[idx[hit]] = True
    return blocked


# ---- ComputeLighting with the shadow check (listing 4.3) ----


def _compute_lighting(P, terms, N, V, s, sa: _SceneArrays, options: RenderOptions) -> np.ndarray:
    """Listing 4.3 for every point ``P``; ``terms`` are ``_origin_terms(P)``."""
    i = np.zeros(P.shape[1])
    length_N = _length(N)
    length_V = _length(V)
    has_specular = s != NO_SPECULAR
    for light in sa.lights:
        if isinstance(light, AmbientLight):
            i += light.intensity
            continue

        if isinstance(light, PointLight):
            L = _column(light.position) - P
            t_max = 1.0
        else:
            L = _column(light.direction)  # the same for every ray: broadcast
            t_max = INF

        # Shadow check (listing 4.3; listing 3-2 has none)
        if options.shadows:
            lit = ~_blocked(P.shape[1], terms, _Directions(L), options.shadow_epsilon, t_max, options)
        else:
            lit = np.ones(P.shape[1], dtype=bool)

        # Diffuse
        L = np.broadcast_to(L, P.shape)
        n_dot_l = _dot(N, L)
        m = np.flatnonzero(lit & (n_dot_l > 0))
        i[m] = i[m] + light.intensity * n_dot_l[m] / (length_N[m] * _length(L[:, m]))

        # Specular
        m = np.flatnonzero(lit & has_specular)
        Lm, Nm = L[:, m], N[:, m]
        R = 2 * _dot(Nm, Lm) * Nm - Lm
        r_dot_v = _dot(R, V[:, m])
        shine = r_dot_v > 0
        m = m[shine]
        base = r_dot_v[shine] / (_length(R[:, shine]) * length_V[m])
        i[m] = i[m] + light.intensity * np.float_power(base, s[m])
    return i


# ---- TraceRay with reflections (listing 4.4), unrolled ----


def _trace_rays(O, D, recursion_depth: int, sa: _SceneArrays, options: RenderOptions) -> np.ndarray:
    """Colours ``(3, n)`` of rays ``O + t D`` traced from ``t_min = 1`` (the projection plane)."""
    # ---- Forward: follow reflective rays level by level ----
    levels = []  # per level: (colours of its rays, indices of rays that reflect, their r)
    t_min = 1.0
    depth = recursion_depth
    terms = _origin_terms(O, sa)
    while True:
        closest_id, closest_t = _closest_intersection(terms, _Directions(D), t_min, INF, options)
        hit = np.flatnonzero(closest_id >= 0)
        colors = np.empty(D.shape)
        colors[...] = sa.background

        ids = closest_id[hit]
        if options.lighting is Lighting.NONE:  # listing 2-4: the sphere's own colour, nothing reflected
            colors[:, hit] = sa.colors[:, ids]
            levels.append((colors, hit[:0], None))
            break
        Dh = D[:, hit]
        Oh = O[:, hit] if O.shape[1] > 1 else O
        P = Oh + closest_t[hit] * Dh
        N = P - sa.centers[:, ids]
        N = (1.0 / _length(N)) * N
        V = -Dh
        terms = _origin_terms(P, sa)  # shared by the shadow rays and the reflected rays from P
        lighting = _compute_lighting(P, terms, N, V, sa.specular[ids], sa, options)
        colors[:, hit] = lighting * sa.colors[:, ids]

        r = sa.reflective[ids]
        reflects = np.flatnonzero(r > 0) if depth > 0 else hit[:0]
        levels.append((colors, hit[reflects], r[reflects]))
        if reflects.size == 0:
            break

        # Reflected rays leave P along ReflectRay(-D, N)
        Vr, Nr = V[:, reflects], N[:, reflects]
        O = P[:, reflects]
        if reflects.size < P.shape[1]:
            terms = [(CO[:, reflects], c[reflects]) for CO, c in terms]
        D = 2 * _dot(Nr, Vr) * Nr - Vr
        t_min = options.reflection_epsilon
        depth -= 1

    # ---- Backward: mix local and reflected colours, deepest level first ----
    reflected = None
    for colors, reflecting, r in reversed(levels):
        if reflected is not None:
            colors[:, reflecting] = (1 - r) * colors[:, reflecting] + r * reflected
        reflected = colors
    return reflected


def primary_directions(scene: Scene, options: RenderOptions) -> np.ndarray:
    """The main loop's ray directions for every pixel, ``(3, H*W)`` in screen order (row 0 at the top).

    CanvasToViewport with the same products as
    :func:`cgfs.basic_raytracing.canvas_to_viewport`, turned by the camera's
    rotation as :func:`cgfs.camera.camera_ray` turns them (row by row, each
    a dot product summed left to right), so the same bits.
    """
    width, height = options.width, options.height
    x = np.arange(width) - width / 2  # canvas x of each screen column
    y = row_to_canvas_y(np.arange(height), height)  # canvas y of each screen row
    D = np.empty((3, height, width))
    D[0] = (x * scene.viewport_width / width)[None, :]
    D[1] = (y * scene.viewport_height / height)[:, None]
    D[2] = scene.projection_distance
    D = D.reshape(3, -1)
    if rotated(scene):
        D = np.array([_dot(np.reshape(row, (3, 1)), D) for row in scene.camera_rotation])
    return D


def render(scene: Scene, options: RenderOptions, threads: int | None = None) -> np.ndarray:
    """Render ``scene``: the float canvas ``(H, W, 3)``, as the listing backend (:func:`cgfs.model.render`) gives."""
    scene = modelled_scene(scene, options)
    sa = _SceneArrays(scene)
    D = primary_directions(scene, options)
    O = _column(scene.camera_position)
    out = np.empty_like(D)
    chunk = rays_per_chunk(len(scene.spheres), D.shape[1], CHUNK_RAYS)  # fewer rays when spheres are many

    def work(start: int) -> None:
        stop = min(start + chunk, D.shape[1])
        # inf and NaN behave as in the listing (no hit, clamped later); numpy need not warn.
        # The error state is per thread, so it is set here, in the thread that computes.
        with np.errstate(all="ignore"):
            out[:, start:stop] = _trace_rays(O, D[:, start:stop], options.recursion_depth, sa, options)

    run_in_threads(work, range(0, D.shape[1], chunk), threads)
    return out.reshape(3, options.height, options.width).transpose(1, 2, 0).copy()
