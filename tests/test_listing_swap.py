"""The listing functions can be re-bound to a replaced function without editing the module."""

import types

import cgfs
from cgfs import listing

from .paths import SCENES_DIR


def rebind(replacements):
    """Copies of every listing function whose globals hold ``replacements``."""
    namespace = {**vars(listing), **replacements}
    for name, value in vars(listing).items():
        if isinstance(value, types.FunctionType) and value.__module__ == listing.__name__ and name not in replacements:
            namespace[name] = types.FunctionType(value.__code__, namespace, name, value.__defaults__)
    return types.SimpleNamespace(**namespace)


def test_a_replaced_function_is_called_by_the_others_and_the_module_is_untouched():
    scene = cgfs.load_scene(SCENES_DIR / "official-reflections-demo.toml")
    options = cgfs.resolve_options(scene, width=6, height=6)
    calls = []

    def recording_closest_intersection(O, D, t_min, t_max, scene, options):
        calls.append((t_min, t_max))
        return listing.closest_intersection(O, D, t_min, t_max, scene, options)

    swapped = rebind({"closest_intersection": recording_closest_intersection})
    D = listing.canvas_to_viewport(0, -2, scene, options)
    assert swapped.trace_ray((0.0, 0.0, 0.0), D, 1.0, listing.INF, 3, scene, options) == listing.trace_ray(
        (0.0, 0.0, 0.0), D, 1.0, listing.INF, 3, scene, options)
    assert calls[0] == (1.0, listing.INF)  # the primary ray
    assert (0.001, 1.0) in calls  # a point light's shadow ray
    assert (0.001, listing.INF) in calls  # a directional shadow ray or a reflection
    assert listing.trace_ray.__globals__["closest_intersection"] is listing.closest_intersection
