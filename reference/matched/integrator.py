"""The matched integrator: the chapters' light transport, written once with masks, as a Mitsuba plugin.

:class:`ChapterIntegrator` (plugin ``cgfs_matched``) traces all rays at once
on the JIT variants, one masked level per recursion step, and one ray on the
scalar variants with the same code.  Importing this module registers the
plugin for the active variant, as Mitsuba's own Python integrators do.
"""

from __future__ import annotations

import math

import drjit as dr
import mitsuba as mi
import numpy as np

from cgfs.options import RenderOptions

from .. import translate
from ..pixels import camera_turn, canvas_direction, ray_through
from .facts import FACT_FIELDS, PLUGIN_NAME, VECTOR_FACTS, ChapterFacts, gather_tables

if mi.variant() is None:
    raise ImportError("cgfs.reference.matched defines a Mitsuba plugin: set a variant first (cgfs.reference.variants)")


def safe_divide(a, b):
    """``a / b`` where ``b`` may be 0 in masked-off lanes (a Python float would raise)."""
    return a / dr.select(b != 0.0, b, 1.0)


def refine_root(O, D, center, radius, t_estimate):
    """The root of ``|O + t D - c|^2 = r^2`` nearest ``t_estimate``, in float64 (``t_estimate`` on a miss)."""
    CO = O - center
    a = dr.dot(D, D)
    b = 2.0 * dr.dot(CO, D)
    cc = dr.dot(CO, CO) - radius * radius
    disc = b * b - 4.0 * a * cc
    root = dr.sqrt(dr.maximum(disc, 0.0))
    # The stable pair of roots: q / a and cc / q.
    q = -0.5 * (b + dr.copysign(root, b))
    t_a = safe_divide(q, a)
    t_b = dr.select(q != 0.0, safe_divide(cc, q), t_a)
    nearest = dr.select(dr.abs(t_a - t_estimate) < dr.abs(t_b - t_estimate), t_a, t_b)
    return dr.select(disc >= 0.0, nearest, t_estimate)


def phong_power(cosine, exponent):
    """``cosine ** exponent`` for the Phong lobe, on JIT arrays.

    Dr.Jit's float64 ``exp2`` (inside ``dr.power``) returns -inf near
    2^-1024 instead of a tiny number, so results below 2^-1000 (1e-301, far
    below one 8-bit level) are flushed to 0 before it can.
    """
    log2_value = exponent * dr.log2(dr.maximum(cosine, 1e-300))
    return dr.select((cosine > 0.0) & (log2_value > -1000.0), dr.exp2(log2_value), 0.0)


class ChapterIntegrator(mi.SamplingIntegrator):
    """Listing 4.4's TraceRay on Mitsuba's intersection, emitters and mirror BSDF.

    Parameters
    ----------
    props : mitsuba.Properties
        ``recursion_depth``, ``shadow_epsilon``, ``reflection_epsilon``,
        ``hit_refinement``, ``exclude_origin``, ``continuation``
        (:func:`integrator_properties`).
    facts : ChapterFacts
        The scene as data.
    occluders : list of mitsuba.Scene
        ``occluders[k]``: the spheres without sphere ``k`` (for ``exclude_origin``).
        Without them (a scene loaded from XML), every ray asks the full scene.
    """

    def __init__(self, props, facts: ChapterFacts | None = None, occluders=()):
        super().__init__(props)
        if facts is None:  # loaded from a file: the facts are among the properties
            if "sphere_count" not in props:
                raise ValueError(f"{PLUGIN_NAME} needs the chapter's scene facts: build it with load_matched_scene()")
            facts = ChapterFacts.from_properties(props)
        self.lit = props.get("lit", True)
        self.shadows = props.get("shadows", True)
        # read either way: Mitsuba refuses a property never read
        depth = props.get("recursion_depth", RenderOptions.recursion_depth)
        self.recursion_depth = depth if self.lit else 0  # chapter 2 reflects nothing
        self.shadow_epsilon = props.get("shadow_epsilon", RenderOptions.shadow_epsilon)
        self.reflection_epsilon = props.get("reflection_epsilon", RenderOptions.reflection_epsilon)
        self.hit_refinement = props.get("hit_refinement", "float64")
        self.exclude_origin = props.get("exclude_origin", True)
        self.continuation = props.get("continuation", "chapter")
        self.facts = facts
        self.occluders = list(occluders) if self.exclude_origin else []
        self.jit = dr.is_jit_v(mi.Float)
        # On the JIT variants the scene's numbers enter the kernels as opaque
        # values, not literals: scenes of the same shape then share compiled
        # kernels (the shipped scenes compile once for all four).
        number = self._opaque
        self.shadow_epsilon, self.reflection_epsilon = number(self.shadow_epsilon), number(self.reflection_epsilon)
        self.background = mi.Vector3d(*map(number, facts.background))
        self.camera = mi.Point3d(*map(number, facts.camera))
        self.geometry = tuple(map(number, (*facts.viewport, *facts.canvas, facts.projection_distance)))
        turn = camera_turn(facts.rotation)  # the rotation as written, and its inverse (into the camera's frame)
        self.turn = None if turn is None else tuple(tuple(tuple(map(number, row)) for row in m) for m in turn)
        self.direction_lengths = {j: number(n) for j, n in facts.lights.items() if n is not None}
        self._aov_names = ["sphere", "depth"] + [f"sees_{translate.light_key(j)}" for j in sorted(facts.lights)]
        if self.jit:
            self._tables = gather_tables(facts)
            self._shape_lookup = None

    def _opaque(self, value: float):
        return dr.opaque(mi.Float64, value) if self.jit else value

    def aov_names(self):
        return self._aov_names

    def to_string(self):
        return (f"ChapterIntegrator[lit={self.lit}, shadows={self.shadows}, recursion_depth={self.recursion_depth}, "
                f"hit_refinement={self.hit_refinement}]")

    def sample(self, scene, sampler, ray, medium=None, active=True):
        lights = self._lights(scene)
        ambient = self._ambient(scene)
        # ---- Primary ray in the chapter's terms: O + t D, t >= 1 ----
        D = canvas_direction(ray.d, *self.geometry, turn=self.turn)
        rgb, aovs = self.trace(scene, D, lights, ambient, mi.Bool(active))
        return mi.Color3f(mi.Float(rgb.x), mi.Float(rgb.y), mi.Float(rgb.z)), mi.Bool(active), aovs

    # ---- Lights: where (Mitsuba's emitters), how strong, and the shadow ray ----

    def _lights(self, scene):
        """``(j, emitter, is_point, i)`` per point/directional light, in scene order.

        ``i`` is the chapter's intensity: the emitter's strength over ``pi``.
        """
        found = []
        for emitter in scene.emitters():
            j = translate.light_index_of(emitter.id())
            if j is None or j not in self.facts.lights:
                continue
            params = mi.traverse(emitter)
            is_point = mi.has_flag(emitter.flags(), mi.EmitterFlags.DeltaPosition)
            strength = params["intensity.value" if is_point else "irradiance.value"]
            found.append((j, emitter, is_point, self._opaque(float(np.array(strength).ravel()[0]) / math.pi)))
        return sorted(found, key=lambda entry: entry[0])

    def _ambient(self, scene):
        environment = scene.environment()
        if environment is None:
            return self._opaque(0.0)
        return self._opaque(float(np.array(mi.traverse(environment)["radiance.value"]).ravel()[0]))

    def _shadow_ray(self, emitter, j, is_point, si, P, active):
        """``L`` and the Mitsuba shadow ray for one light (listing 4.3's shadow check)."""
        ds, _ = emitter.sample_direction(si, mi.Point2f(0.5, 0.5), active)
        if is_point:
            L = mi.Point3d(ds.p) - P  # point light: L = position - P, blocked only for t < 1
        else:
            L = mi.Vector3d(ds.d) * self.direction_lengths[j]
        if self.continuation == "mitsuba":
            return L, (si.spawn_ray_to(ds.p) if is_point else si.spawn_ray(ds.d))
        eps = self.shadow_epsilon
        length_L = dr.norm(L)
        shadow_ray = mi.Ray3f(mi.Point3f(P + eps * L), mi.Vector3f(safe_divide(L, length_L)))
        # set by name: a third positional argument is taken as the time
        shadow_ray.maxt = mi.Float((1.0 - eps) * length_L) if is_point else mi.Float(math.inf)
        return L, shadow_ray

    def _hit_point(self, si, O, D, t_offset, center, radius):
        """``(t_estimate, P)``: Mitsuba's ``t`` in the chapter's units, and the hit point used."""
        t_estimate = t_offset + safe_divide(mi.Float64(si.t), dr.norm(D))
        if self.hit_refinement != "float64":
            return t_estimate, mi.Point3d(si.p)
        return t_estimate, O + refine_root(O, D, center, radius, t_estimate) * D

    def _reflected_ray(self, si, P, D):
        """``(R, ray, t_offset, origin)``: the mirror direction (``|R| = |D|``) and the continuation ray."""
        wo = mi.reflect(si.wi)  # what Mitsuba's smooth conductor samples, in the hit's shading frame
        mirror_direction = mi.Vector3d(si.to_world(wo))
        R = mirror_direction * dr.norm(D)  # ReflectRay keeps |D|
        if self.continuation == "mitsuba":
            origin = mi.Point3d(si.p) if self.hit_refinement != "float64" else P
            return R, si.spawn_ray(mi.Vector3f(mirror_direction)), mi.Float64(0.0), origin
        ray = mi.Ray3f(mi.Point3f(P + self.reflection_epsilon * R), mi.Vector3f(mirror_direction))
        return R, ray, mi.Float64(self.reflection_epsilon), P

    # ---- TraceRay: listing 2-4, 3-3 or 4.4, for every ray at once ----

    def trace(self, scene, D, lights, ambient, active):
        """The model's TraceRay for the rays ``camera + t D``: their colours and the film's extra channels.

        The recursion is unrolled into masked levels: a lane stays ``alive``
        while its ray still reflects.  On the JIT variants every lane runs
        every level; on the scalar variants (one ray, masks that are plain
        booleans) the loop stops as soon as the ray escapes.
        """
        O = mi.Point3d(self.camera)
        mitsuba_ray, t_offset = ray_through(self.camera, D), mi.Float64(1.0)
        result, weight = mi.Vector3d(0.0), mi.Float64(1.0)
        alive = mi.Bool(active)
        origin_index, outgoing = mi.Int32(-1), mi.Bool(False)
        aovs = None
        for depth_left in range(self.recursion_depth, -1, -1):
            # ---- Closest intersection (Mitsuba), under the exclusion rule ----
            si = self._intersect(scene, mitsuba_ray, origin_index, outgoing, alive)
            index = self._sphere_index(scene, si, alive)
            hit = alive & (index >= 0)

            # ---- Escaping rays see the background ----
            result += dr.select(alive & negate(hit), weight, 0.0) * self.background

            # ---- Hit point: Mitsuba's, or re-solved in float64 on Mitsuba's sphere ----
            center = mi.Point3d(*self._gather("center", index, hit))
            t_estimate, P = self._hit_point(si, O, D, t_offset, center, self._gather("radius", index, hit))
            N, V = mi.Vector3d(si.n), -D
            if aovs is None:
                # Mitsuba's own hit (index and float32 t), for the geometry check.
                aovs = [mi.Float(dr.select(hit, mi.Float(index), -1.0)), mi.Float(dr.select(hit, t_estimate, 0.0))]
            if not self.jit and not hit:
                break
            color = mi.Vector3d(*self._gather("color", index, hit))

            # ---- Local colour: the sphere's own (listing 2-4), or lit by ComputeLighting (3-2, 4.3) ----
            if not self.lit:
                result += dr.select(hit, weight, 0.0) * color
                break
            intensity = dr.select(hit, mi.Float64(ambient), 0.0)
            s = self._gather("specular", index, hit)
            for j, emitter, is_point, i in lights:
                L, shadow_ray = self._shadow_ray(emitter, j, is_point, si, P, hit)
                n_dot_l = dr.dot(N, L)
                lit = hit & negate(self._blocked(scene, shadow_ray, index, n_dot_l > 0.0, hit)) if self.shadows else hit
                diffuse = dr.select(lit & (n_dot_l > 0.0), i * safe_divide(n_dot_l, dr.norm(N) * dr.norm(L)), 0.0)
                R = 2.0 * N * n_dot_l - L
                r_dot_v = dr.dot(R, V)
                cosine = dr.maximum(safe_divide(r_dot_v, dr.norm(R) * dr.norm(V)), 0.0)
                exponent = dr.select(s == -1.0, 1.0, s)
                specular = dr.select(lit & (s != -1.0) & (r_dot_v > 0.0), i * phong_power(cosine, exponent), 0.0)
                intensity += diffuse + specular
                if len(aovs) < len(self._aov_names):
                    aovs.append(mi.Float(dr.select(lit, 1.0, 0.0)))
            local = intensity * color

            # ---- Reflection: local (1 - r) + reflected r, up to the recursion limit ----
            r = self._gather("reflective", index, hit)
            reflects = hit & (r > 0.0) & (depth_left > 0)
            result += dr.select(hit & negate(reflects), weight, 0.0) * local
            result += dr.select(reflects, weight * (1.0 - r), 0.0) * local
            weight = dr.select(reflects, weight * r, weight)
            alive = reflects
            if depth_left == 0 or (not self.jit and not alive):
                break

            # ---- The reflected ray: the mirror direction in Mitsuba's shading frame ----
            R, mitsuba_ray, t_offset, O = self._reflected_ray(si, P, D)
            origin_index, outgoing = index, dr.dot(N, R) > 0.0
            D = R
        while len(aovs) < len(self._aov_names):
            aovs.append(mi.Float(0.0))
        return result, aovs

    # ---- Per-sphere facts and Mitsuba's queries, for both kinds of variant ----

    def _gather(self, name, index, active):
        """The per-sphere value ``name`` of each lane's sphere (a list of three for vectors)."""
        if not self.jit:  # one ray: plain indexing (sphere 0's value where nothing is hit, masked off)
            values = getattr(self.facts, FACT_FIELDS[name])
            value = values[max(index, 0)] if values else (0.0, 0.0, 0.0) if name in VECTOR_FACTS else 0.0
            return list(value) if name in VECTOR_FACTS else value
        table = self._tables[name]
        at = mi.UInt32(dr.maximum(index, 0))
        if isinstance(table, list):
            return [dr.gather(mi.Float64, column, at, active) for column in table]
        return dr.gather(mi.Float64, table, at, active)

    def _sphere_index(self, scene, si, active):
        """Which of the scene's spheres ``si`` lies on (-1 for none), through a shape-pointer table."""
        if not self.jit:
            found = translate.sphere_index_of(si.shape.id()) if active and si.is_valid() else None
            return -1 if found is None else found
        if self._shape_lookup is None:
            pairs = []
            for s in [scene] + self.occluders:
                ids = dr.reinterpret_array(mi.UInt32, s.shapes_dr()).numpy()
                pairs += [(int(i), translate.sphere_index_of(shape.id())) for i, shape in zip(ids, s.shapes())]
            table = np.full(max((i for i, _ in pairs), default=0) + 1, -1, dtype=np.int32)
            for i, k in pairs:
                table[i] = k
            self._shape_lookup = mi.Int32(table)
        index = dr.gather(mi.Int32, self._shape_lookup, dr.reinterpret_array(mi.UInt32, si.shape), active)
        return dr.select(active & si.is_valid(), index, -1)

    def _query_scenes(self, scene, origin_index, outgoing, active):
        """``(mitsuba_scene, mask)`` pairs that together answer a query for the ``active`` lanes.

        A lane whose ray leaves sphere ``k`` outwards asks the scene without
        sphere ``k``; every other lane asks the full scene.  On the scalar
        variants only the one pair whose mask holds is kept.
        """
        if not self.occluders:
            return [(scene, active)]
        leaving = active & outgoing & (origin_index >= 0)
        pairs = [(scene, active & negate(leaving))]
        pairs += [(occluder, leaving & (origin_index == k)) for k, occluder in enumerate(self.occluders)]
        return pairs if self.jit else [pair for pair in pairs if pair[1]] or [(scene, False)]

    def _intersect(self, scene, ray, origin_index, outgoing, active):
        """Closest hit (``Scene.ray_intersect``) under the exclusion rule."""
        pairs = self._query_scenes(scene, origin_index, outgoing, active)
        si = pairs[0][0].ray_intersect(ray, pairs[0][1])
        for occluder, mask in pairs[1:]:
            si = dr.select(mask, occluder.ray_intersect(ray, mask), si)
        return si

    def _blocked(self, scene, ray, origin_index, outgoing, active):
        """Whether anything blocks the shadow ray (``Scene.ray_test``), same rule."""
        blocked = mi.Bool(False)
        for query_scene, mask in self._query_scenes(scene, origin_index, outgoing, active):
            blocked |= query_scene.ray_test(ray, mask) & mask
        return blocked


def negate(mask):
    """``~mask`` for a Dr.Jit mask, ``not mask`` for the scalar variants' plain booleans (where ``~True`` is -2)."""
    return not mask if isinstance(mask, bool) else ~mask


mi.register_integrator(PLUGIN_NAME, lambda props: ChapterIntegrator(props))
