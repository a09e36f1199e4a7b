"""Mode ``matched``: the chapters' light models as a Mitsuba 3 integrator.

:class:`ChapterIntegrator` (plugin name ``cgfs_matched``) evaluates the
model a scene's options ask for (:mod:`cgfs.model`): chapter 2's flat
colours, chapter 3's ComputeLighting without shadows, chapter 4's with the
shadow check and reflections, chapter 5's turned camera.  It asks Mitsuba
for everything Mitsuba knows:

* which sphere a ray meets first: ``Scene.ray_intersect``;
* whether a shadow ray is blocked: ``Scene.ray_test``;
* where a light is and which way it shines: ``Emitter.sample_direction``
  of the scene's ``point`` and ``directional`` emitters, and how strong:
  their parameters (the ``pi`` of the translation divided out again);
* the ambient term: the ``constant`` environment's radiance;
* the reflected direction: Mitsuba's ``reflect`` in the hit's shading frame,
  which is what its smooth ``conductor`` samples (no BSDF call, so scenes with
  different materials share one compiled kernel);
* the surface normal: the intersection record's ``n``;
* the camera: the ``perspective`` sensor, whose transform carries the
  scene's rotation matrix as written (:mod:`cgfs.reference.translate`); its
  rays say which canvas point each pixel is.

What it adds is the chapter's arithmetic: no distance falloff, no ``1/pi``,
the Phong lobe tinted by the sphere colour, ambient everywhere, the
background colour for escaping rays, ``local (1 - r) + reflected r`` and the
recursion limit.  Its film holds cgfs units (0..255 colour x intensity),
computed in float64 and stored as float32: a value such as ``0.3 x 255 =
76.5`` then survives exactly, so ties round the same way as in cgfs.  It is
deterministic: one ray per pixel (through the pixel corner, see
:mod:`cgfs.reference.translate`; stretched for non-square pixels, see
:mod:`cgfs.reference.pixels`), no random numbers.

The scene goes to the integrator as data (:class:`ChapterFacts`: the
float64 sphere table, light lengths, background, camera), with the occluder
scenes, when :func:`load_matched_scene` builds it.  The light transport is
written once, with masks, as Mitsuba's own integrators are
(:meth:`ChapterIntegrator.trace`): on the JIT variants it traces all rays
at once, one masked level per recursion step; on the scalar variants the
same code traces one ray, its masks plain booleans, and stops as soon as
the ray escapes.  Importing this package registers the plugin for the active
variant, as Mitsuba's own Python integrators do
(:func:`cgfs.reference.variants.activate` re-imports its modules when the
variant changes).

One concern per module, as Mitsuba keeps one integrator per file over a
shared base: :mod:`.facts` (the scene as data), :mod:`.integrator` (the
light transport) and :mod:`.render` (a scene rendered and read back).  This
package is their door.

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

from .facts import PLUGIN_NAME, ChapterFacts, PrecisionMeasures, integrator_dict, integrator_properties
from .integrator import ChapterIntegrator
from .render import MatchedRender, aov_names_for, load_matched_scene, render_matched

__all__ = [
    "PLUGIN_NAME", "ChapterFacts", "ChapterIntegrator", "MatchedRender", "PrecisionMeasures", "aov_names_for",
    "integrator_dict", "integrator_properties", "load_matched_scene", "render_matched",
]  # fmt: skip
