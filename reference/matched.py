"""Mode ``matched``: the chapter's light model as a Mitsuba 3 integrator.

:class:`ChapterIntegrator` (plugin name ``cgfs_matched``) evaluates listing
4.4's TraceRay with listing 4.3's ComputeLighting, but asks Mitsuba for
everything Mitsuba knows:

* which sphere a ray meets first: ``Scene.ray_intersect``;
* whether a shadow ray is blocked: ``Scene.ray_test``;
* where a light is and which way it shines: ``Emitter.sample_direction``
  of the scene's ``point`` and ``directional`` emitters, and how strong:
  their parameters (the ``pi`` of the translation divided out again);
* the ambient term: the ``constant`` environment's radiance;
* the reflected direction: sampling the sphere's ``conductor`` lobe;
* the surface normal: the intersection record's ``n``.

What it adds is the chapter's arithmetic: no distance falloff, no ``1/pi``,
the Phong lobe tinted by the sphere colour, ambient everywhere, the
background colour for escaping rays, ``local (1 - r) + reflected r`` and the
recursion limit.  Its film holds cgfs units (0..255 colour x intensity),
computed in float64 and stored as float32: a value such as ``0.3 x 255 =
76.5`` then survives exactly, so ties round the same way as in cgfs.  It is
deterministic: one ray per pixel (through the pixel corner, see
:mod:`cgfs.reference.translate`), no random numbers.

Single precision
----------------
On the JIT variants Mitsuba intersects spheres in float32, and the ground is
a sphere of radius 5000.  Near its surface float32 resolves a point only to
about ``ulp(5000) = 4.9e-4`` along the normal: of the order of the chapter's
``epsilon`` offsets.  ``docs/mitsuba-mapping.md`` has the measurements.  Two
measures, both on by default and both switchable for that study:

``hit_refinement = "float64"``
    Mitsuba decides *which* sphere is hit; the hit parameter ``t`` is then
    re-solved on that sphere in float64 (the chapter's quadratic, the root
    nearest Mitsuba's), and the hit point is ``O + t D`` in float64.
``exclude_origin = True``
    A ray that leaves a sphere's surface outwards cannot meet that sphere
    again (spheres are convex).  Such rays are traced against a Mitsuba scene
    without their own sphere, so float32 cannot invent a self-intersection.
    Rays that go into their sphere are traced against the full scene.

``continuation = "mitsuba"`` replaces the chapter's ``epsilon`` by
Mitsuba's own ``spawn_ray`` / ``spawn_ray_to`` offsets, for comparison.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass

import drjit as dr
import mitsuba as mi
import numpy as np

from cgfs.options import RenderOptions
from cgfs.scene import AmbientLight, DirectionalLight, PointLight, Scene

from . import translate

#: Mitsuba plugin name of :class:`ChapterIntegrator`.
PLUGIN_NAME = "cgfs_matched"


def chapter_tables(scene: Scene) -> str:
    """The scene facts the integrator needs beyond Mitsuba's own, as JSON.

    Per sphere: centre and radius in float64 (for the hit refinement),
    colour, Phong exponent, ``reflective``.  Per point/directional light:
    its index and ``|L|`` for directional lights (the shadow ray's
    ``t_min = epsilon`` is measured in units of the unnormalized ``L``).
    Also the background colour, the camera and the projection distance.
    """
    lights = []
    for j, light in enumerate(scene.lights):
        if isinstance(light, DirectionalLight):
            lights.append({"index": j, "direction_length": math.sqrt(sum(c * c for c in light.direction))})
        elif isinstance(light, PointLight):
            lights.append({"index": j})
    return json.dumps(
        {
            "spheres": [
                {
                    "center": list(s.center),
                    "radius": s.radius,
                    "color": list(s.color),
                    "specular": s.specular,
                    "reflective": s.reflective,
                }
                for s in scene.spheres
            ],
            "lights": lights,
            "background": list(scene.background),
            "camera": list(scene.camera_position),
            "projection_distance": scene.projection_distance,
        }
    )


@dataclass(frozen=True)
class PrecisionMeasures:
    """The float32 counter-measures of the matched mode (see the module docstring).

    The defaults are the fix; the float32 study switches them off one by one.
    """

    hit_refinement: str = "float64"  #: ``"float64"`` or ``"none"`` (Mitsuba's hit point)
    exclude_origin: bool = True  #: trace outgoing rays without their own sphere
    continuation: str = "chapter"  #: ``"chapter"`` epsilon or ``"mitsuba"`` spawn offsets


def integrator_dict(scene: Scene, options: RenderOptions, measures: PrecisionMeasures = PrecisionMeasures()) -> dict:
    """The ``integrator`` entry of the Mitsuba scene dictionary for this mode."""
    return {
        "type": PLUGIN_NAME,
        "recursion_depth": int(options.recursion_depth),
        "shadow_epsilon": float(options.shadow_epsilon),
        "reflection_epsilon": float(options.reflection_epsilon),
        "hit_refinement": measures.hit_refinement,
        "exclude_origin": bool(measures.exclude_origin),
        "continuation": measures.continuation,
        "chapter_tables": chapter_tables(scene),
    }


def aov_names_for(scene: Scene) -> list[str]:
    """The extra film channels: primary sphere index, primary ``t``, one ``sees`` per light."""
    names = ["sphere", "depth"]
    names += [
        f"sees_{translate.light_key(j)}" for j, light in enumerate(scene.lights) if not isinstance(light, AmbientLight)
    ]
    return names


@dataclass(frozen=True)
class MatchedRender:
    """What :func:`render_matched` returns.

    Attributes
    ----------
    canvas : ndarray
        ``(H, W, 3)`` float64 in cgfs units (0..255 colour x intensity).
    sphere_index : ndarray
        ``(H, W)`` int, the sphere the primary ray hit, -1 for none.
    depth : ndarray
        ``(H, W)`` float64, Mitsuba's primary hit ``t`` (float32 on JIT
        variants, before any refinement) in CanvasToViewport units
        (``t >= 1``), ``inf`` for none.
    sees_light : dict
        Light index -> ``(H, W)`` bool: the primary hit sees that light
        (Mitsuba's visibility query); False where nothing is hit.
    variant : str
        The Mitsuba variant used.
    seconds : float
        Wall time of ``mi.render`` (and the evaluation of its result).
    """

    canvas: np.ndarray
    sphere_index: np.ndarray
    depth: np.ndarray
    sees_light: dict
    variant: str
    seconds: float


def render_matched(
    scene: Scene,
    options: RenderOptions,
    measures: PrecisionMeasures = PrecisionMeasures(),
    mitsuba_scene=None,
) -> MatchedRender:
    """Render ``scene`` in the matched mode on the active Mitsuba variant.

    ``mitsuba_scene`` may pass a scene already loaded from the same
    dictionary (the benchmark does, to time the render alone).
    """
    import time

    register()
    if mitsuba_scene is None:
        mitsuba_scene = load_matched_scene(scene, options, measures)
    start = time.perf_counter()
    result = mi.render(mitsuba_scene, spp=1, seed=0)
    channels = np.array(result, dtype=np.float64)
    seconds = time.perf_counter() - start
    names = aov_names_for(scene)
    aov = {name: channels[:, :, 3 + i] for i, name in enumerate(names)}
    sphere_index = np.rint(aov["sphere"]).astype(int)
    depth = np.where(sphere_index >= 0, aov["depth"], np.inf)
    sees = {}
    for j, light in enumerate(scene.lights):
        if not isinstance(light, AmbientLight):
            sees[j] = aov[f"sees_{translate.light_key(j)}"] > 0.5
    return MatchedRender(
        canvas=channels[:, :, :3],
        sphere_index=sphere_index,
        depth=depth,
        sees_light=sees,
        variant=mi.variant(),
        seconds=seconds,
    )


def load_matched_scene(scene: Scene, options: RenderOptions, measures: PrecisionMeasures = PrecisionMeasures()):
    """Load the Mitsuba scene of the matched mode, with its occluder scenes attached."""
    register()
    integrator = integrator_dict(scene, options, measures)
    mitsuba_scene = mi.load_dict(translate.scene_dict(scene, options, integrator))
    if measures.exclude_origin:
        occluders = [mi.load_dict(translate.occluder_dict(scene, skip=k)) for k in range(len(scene.spheres))]
        mitsuba_scene.integrator().set_occluders(occluders)
    return mitsuba_scene


# ---- The integrator (defined per variant: Mitsuba's base classes are) ----


def register() -> type:
    """Define :class:`ChapterIntegrator` for the active variant and register it.

    Idempotent per variant; returns the class.
    """
    variant = mi.variant()
    cls = _REGISTERED.get(variant)
    if cls is None:
        cls = _define_integrator()
        mi.register_integrator(PLUGIN_NAME, lambda props: cls(props))
        _REGISTERED[variant] = cls
    return cls


#: Plugin registration, one class per variant (Mitsuba's own registry is per variant too).
_REGISTERED: dict = {}


def _define_integrator() -> type:
    jit = dr.is_jit_v(mi.Float)

    def safe_divide(a, b):
        # Masked-off lanes may hold zeros; Python floats (scalar variant) raise on them.
        return a / dr.select(b != 0.0, b, 1.0)

    def phong_power(cosine, exponent):
        # ``cosine ** exponent`` for the Phong lobe.  Dr.Jit's float64 ``exp2``
        # (inside ``dr.power``) returns -inf near 2^-1024 instead of a tiny
        # number, so results below 2^-1000 (1e-301, far below one 8-bit
        # level) are flushed to 0 before it can.
        exponent = dr.select(exponent == -1.0, 1.0, exponent)
        if not jit:
            return cosine**exponent if cosine > 0.0 else 0.0
        log2_value = exponent * dr.log2(dr.maximum(cosine, 1e-300))
        return dr.select((cosine > 0.0) & (log2_value > -1000.0), dr.exp2(log2_value), 0.0)

    def logical_not(mask):
        # ``~`` on a Python bool is an integer (-2), so the scalar variant needs ``not``.
        return ~mask if jit else not mask

    class _Lookup:
        """Per-sphere values indexed by a (per-lane) sphere index."""

        def __init__(self, values, dtype):
            self.values = list(values) or [0.0]  # a scene without spheres still gathers (masked off)
            self.array = dtype(self.values) if jit else None
            self.dtype = dtype

        def __call__(self, index, active):
            if jit:
                return dr.gather(self.dtype, self.array, mi.UInt32(dr.maximum(index, 0)), active)
            return self.dtype(self.values[index]) if active and index >= 0 else self.dtype(0)

    class ChapterIntegrator(mi.SamplingIntegrator):
        """Listing 4.4's TraceRay on Mitsuba's intersection, emitters and mirror BSDF."""

        def __init__(self, props):
            super().__init__(props)
            self.recursion_depth = props.get("recursion_depth", 3)
            self.shadow_epsilon = props.get("shadow_epsilon", 1e-3)
            self.reflection_epsilon = props.get("reflection_epsilon", 1e-3)
            self.hit_refinement = props.get("hit_refinement", "float64")
            self.exclude_origin = props.get("exclude_origin", True)
            self.continuation = props.get("continuation", "chapter")
            tables = json.loads(props.get("chapter_tables", "{}"))
            spheres = tables.get("spheres", [])
            self.sphere_count = len(spheres)
            self.center = [_Lookup([s["center"][i] for s in spheres], mi.Float64) for i in range(3)]
            self.radius = _Lookup([s["radius"] for s in spheres], mi.Float64)
            self.color = [_Lookup([s["color"][i] for s in spheres], mi.Float64) for i in range(3)]
            self.specular = _Lookup([s["specular"] for s in spheres], mi.Float64)
            self.reflective = _Lookup([s["reflective"] for s in spheres], mi.Float64)
            self.light_tables = {entry["index"]: entry for entry in tables.get("lights", [])}
            self.background = mi.Vector3d(*tables.get("background", [0, 0, 0]))
            self.camera = mi.Point3d(*tables.get("camera", [0, 0, 0]))
            self.projection_distance = tables.get("projection_distance", 1.0)
            self.occluders = None
            self._aov_names = ["sphere", "depth"] + [
                f"sees_{translate.light_key(j)}" for j in sorted(self.light_tables)
            ]

        def set_occluders(self, occluders):
            """The Mitsuba scenes without sphere ``k``, ``occluders[k]``, for ``exclude_origin``."""
            self.occluders = list(occluders)

        def aov_names(self):
            return self._aov_names

        # ---- Mitsuba's answers, one query per question ----

        def _sphere_index(self, si, active):
            """Which of the scene's spheres ``si`` lies on (-1 for none)."""
            if jit:
                lookup = self._shape_lookup
                index = dr.gather(mi.Int32, lookup, dr.reinterpret_array(mi.UInt32, si.shape), active)
                return dr.select(active & si.is_valid(), index, -1)
            if not (active and si.is_valid()):
                return -1
            return translate.sphere_index_of(si.shape.id())

        def _prepare_lookups(self, scene):
            if not jit:
                return
            scenes = [scene] + list(self.occluders or [])
            pairs = []
            for s in scenes:
                ids = dr.reinterpret_array(mi.UInt32, s.shapes_dr()).numpy()
                pairs += [(int(i), translate.sphere_index_of(shape.id())) for i, shape in zip(ids, s.shapes())]
            table = np.full(max((i for i, _ in pairs), default=0) + 1, -1, dtype=np.int32)
            for i, k in pairs:
                table[i] = k
            self._shape_lookup = mi.Int32(table)

        def _query_scenes(self, scene, origin_index, outgoing, active):
            """``(mitsuba_scene, mask)`` pairs that together answer a query for the ``active`` lanes.

            A lane whose ray leaves sphere ``k`` outwards asks the scene without
            sphere ``k``; every other lane asks the full scene.
            """
            if not (self.exclude_origin and self.occluders):
                return [(scene, active)]
            leaving = active & outgoing & (origin_index >= 0)
            pairs = [(scene, active & logical_not(leaving))]
            pairs += [(occluder, leaving & (origin_index == k)) for k, occluder in enumerate(self.occluders)]
            return pairs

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
                # ``& mask``: the scalar variants answer the query whatever the mask says.
                blocked |= query_scene.ray_test(ray, mask) & mask
            return blocked

        def _refine(self, O, D, t_estimate, index, active):
            """The root of ``|O + t D - c|^2 = r^2`` nearest ``t_estimate``, in float64."""
            c = mi.Point3d(self.center[0](index, active), self.center[1](index, active), self.center[2](index, active))
            r = self.radius(index, active)
            CO = O - c
            a = dr.dot(D, D)
            b = 2.0 * dr.dot(CO, D)
            cc = dr.dot(CO, CO) - r * r
            disc = b * b - 4.0 * a * cc
            root = dr.sqrt(dr.maximum(disc, 0.0))
            # The stable pair of roots: q / a and cc / q.
            q = -0.5 * (b + dr.copysign(root, b))
            t_a = safe_divide(q, a)
            t_b = dr.select(q != 0.0, safe_divide(cc, q), t_a)
            nearest = dr.select(dr.abs(t_a - t_estimate) < dr.abs(t_b - t_estimate), t_a, t_b)
            return dr.select(disc >= 0.0, nearest, t_estimate)

        # ---- TraceRay (listing 4.4), unrolled over the recursion depth ----

        def sample(self, scene, sampler, ray, medium=None, active=True):
            if jit and not hasattr(self, "_shape_lookup"):
                self._prepare_lookups(scene)
            lights = self._lights(scene)
            ambient = self._ambient(scene)

            # ---- Primary ray in the chapter's terms: O + t D, t >= 1 ----
            d = mi.Vector3d(ray.d)
            D = d * safe_divide(self.projection_distance, d.z)
            O = mi.Point3d(self.camera)
            t_offset = mi.Float64(1.0)  # Mitsuba's ray starts at t = 1 (near_clip = d)
            mitsuba_ray = mi.Ray3f(ray)

            result = mi.Vector3d(0.0)
            weight = mi.Float64(1.0)
            alive = mi.Bool(active)
            origin_index = mi.Int32(-1)
            outgoing = mi.Bool(False)
            aovs = None

            for depth_left in range(self.recursion_depth, -1, -1):
                # ---- Closest intersection (Mitsuba) ----
                si = self._intersect(scene, mitsuba_ray, origin_index, outgoing, alive)
                index = self._sphere_index(si, alive)
                hit = alive & (index >= 0)

                # ---- Escaping rays see the background ----
                result += dr.select(alive & logical_not(hit), weight, 0.0) * self.background

                # ---- Hit point: Mitsuba's, or re-solved in float64 on Mitsuba's sphere ----
                length_D = dr.norm(D)
                t_estimate = t_offset + safe_divide(mi.Float64(si.t), length_D)
                if self.hit_refinement == "float64":
                    t = self._refine(O, D, t_estimate, index, hit)
                    P = O + t * D
                else:
                    t = t_estimate
                    P = mi.Point3d(si.p)
                N = mi.Vector3d(si.n)
                V = -D

                if aovs is None:
                    # Mitsuba's own hit (index and float32 t), for the geometry check.
                    aovs = [mi.Float(dr.select(hit, mi.Float(index), -1.0)), mi.Float(dr.select(hit, t_estimate, 0.0))]

                # ---- Local colour: ComputeLighting (listing 4.3) ----
                intensity = dr.select(hit, mi.Float64(ambient), 0.0)
                s = self.specular(index, hit)
                for j, emitter, is_point, i in lights:
                    L, shadow_ray = self._shadow_ray(emitter, j, is_point, si, P, hit)
                    blocked = self._blocked(scene, shadow_ray, index, dr.dot(N, L) > 0.0, hit)
                    lit = hit & logical_not(blocked)
                    n_dot_l = dr.dot(N, L)
                    diffuse = dr.select(lit & (n_dot_l > 0.0), i * safe_divide(n_dot_l, dr.norm(N) * dr.norm(L)), 0.0)
                    R = 2.0 * N * n_dot_l - L
                    r_dot_v = dr.dot(R, V)
                    cosine = dr.maximum(safe_divide(r_dot_v, dr.norm(R) * dr.norm(V)), 0.0)
                    specular = dr.select(lit & (s != -1.0) & (r_dot_v > 0.0), i * phong_power(cosine, s), 0.0)
                    intensity += diffuse + specular
                    if len(aovs) < len(self._aov_names):
                        aovs.append(mi.Float(dr.select(lit, 1.0, 0.0)))
                color = mi.Vector3d(self.color[0](index, hit), self.color[1](index, hit), self.color[2](index, hit))
                local = intensity * color

                # ---- Reflection: local (1 - r) + reflected r, up to the recursion limit ----
                r = self.reflective(index, hit)
                reflects = hit & (r > 0.0) & (depth_left > 0)
                result += dr.select(hit & logical_not(reflects), weight, 0.0) * local
                result += dr.select(reflects, weight * (1.0 - r), 0.0) * local
                weight = dr.select(reflects, weight * r, weight)
                alive = reflects
                if depth_left == 0 or (not jit and not reflects):
                    break  # (the scalar variant also stops at once: it has no BSDF to ask on a miss)

                # ---- The reflected ray: direction from the conductor lobe ----
                ctx = mi.BSDFContext()
                bsdf = si.bsdf(mitsuba_ray)
                bs, _ = bsdf.sample(ctx, si, 0.0, mi.Point2f(0.5, 0.5), reflects)
                mirror_direction = mi.Vector3d(si.to_world(bs.wo))
                R = mirror_direction * length_D  # ReflectRay keeps |D|
                origin_index = index
                outgoing = dr.dot(N, R) > 0.0
                if self.continuation == "mitsuba":
                    mitsuba_ray = si.spawn_ray(mi.Vector3f(mirror_direction))
                    t_offset = mi.Float64(0.0)
                    O = mi.Point3d(si.p) if self.hit_refinement != "float64" else P
                else:
                    start = P + self.reflection_epsilon * R
                    mitsuba_ray = mi.Ray3f(mi.Point3f(start), mi.Vector3f(mirror_direction))
                    t_offset = mi.Float64(self.reflection_epsilon)
                    O = P
                D = R

            rgb = mi.Color3f(mi.Float(result.x), mi.Float(result.y), mi.Float(result.z))
            while len(aovs) < len(self._aov_names):
                aovs.append(mi.Float(0.0))
            return rgb, mi.Bool(active), aovs

        # ---- Lights: where (Mitsuba's emitters), how strong, and the shadow ray ----

        def _lights(self, scene):
            """``(j, emitter, is_point, i)`` per point/directional light, in scene order.

            ``i`` is the chapter's intensity: the emitter's strength over ``pi``.
            """
            found = []
            for emitter in scene.emitters():
                j = translate.light_index_of(emitter.id())
                if j is None or j not in self.light_tables:
                    continue
                params = mi.traverse(emitter)
                is_point = mi.has_flag(emitter.flags(), mi.EmitterFlags.DeltaPosition)
                strength = params["intensity.value" if is_point else "irradiance.value"]
                found.append((j, emitter, is_point, float(np.array(strength).ravel()[0]) / math.pi))
            return sorted(found, key=lambda entry: entry[0])

        def _ambient(self, scene):
            environment = scene.environment()
            if environment is None:
                return 0.0
            value = mi.traverse(environment)["radiance.value"]
            return float(np.array(value).ravel()[0])

        def _shadow_ray(self, emitter, j, is_point, si, P, active):
            """``L`` and the Mitsuba shadow ray for one light (listing 4.3's shadow check)."""
            ds, _ = emitter.sample_direction(si, mi.Point2f(0.5, 0.5), active)
            if is_point:
                L = mi.Point3d(ds.p) - P  # point light: L = position - P, blocked only for t < 1
            else:
                L = mi.Vector3d(ds.d) * self.light_tables[j]["direction_length"]
            if self.continuation == "mitsuba":
                return L, (si.spawn_ray_to(ds.p) if is_point else si.spawn_ray(ds.d))
            eps = self.shadow_epsilon
            start = P + eps * L
            length_L = dr.norm(L)
            maxt = (1.0 - eps) * length_L if is_point else mi.Float64(math.inf)
            shadow_ray = mi.Ray3f(mi.Point3f(start), mi.Vector3f(safe_divide(L, length_L)))
            shadow_ray.maxt = mi.Float(maxt)  # set by name: a third positional argument is taken as the time
            return L, shadow_ray

        def to_string(self):
            return f"ChapterIntegrator[recursion_depth={self.recursion_depth}, hit_refinement={self.hit_refinement}]"

    return ChapterIntegrator
