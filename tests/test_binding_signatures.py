"""A signature mistake should cost only the function that has it.

A student who drops ``options`` from ``compute_lighting`` also calls it without ``options`` from their
own ``trace_ray``. The reference's version stands in for the broken function wherever the student calls
it, taking the student's arguments (the options it needs are the task's), so ``trace_ray`` keeps its
points and ``compute_lighting`` alone loses them.
"""

from .teaching import CHAPTER4, check_text

BOOK = (CHAPTER4 / "right_book_style.py").read_text()
NO_OPTIONS = (
    BOOK.replace("def compute_lighting(P, N, V, s, scene, options):", "def compute_lighting(P, N, V, s, scene):")
    .replace(
        "closest_intersection(P, L, options.shadow_epsilon, t_max, scene, options)",
        "closest_intersection(P, L, 0.001, t_max, scene, DEFAULTS)",
    )
    .replace("closest_sphere.specular, scene, options)", "closest_sphere.specular, scene)")
    + "\n\nfrom cgfs.options import RenderOptions\nDEFAULTS = RenderOptions()\n"
)


def test_the_broken_signature_is_what_costs_points():
    assert NO_OPTIONS.count("def compute_lighting(P, N, V, s, scene):") == 1
    report = check_text(NO_OPTIONS, "4.3")
    assert report.points_by_function()["compute_lighting"] == 0 and "compute_lighting" in report.problems


def test_a_dropped_parameter_costs_only_its_own_function():
    report = check_text(NO_OPTIONS, "4.3", "4.2")
    points = report.points_by_function()
    maxima = {}
    for r in report.results:
        maxima[r.function] = maxima.get(r.function, 0) + r.max_points
    assert points["compute_lighting"] == 0
    assert points["trace_ray"] == maxima["trace_ray"], [r.message for r in report.results if not r.passed]


def test_only_a_dropped_scene_or_options_is_filled_in():
    # Without V the reference cannot know what the student meant: their trace_ray's calls then fail too.
    no_v = BOOK.replace(
        "def compute_lighting(P, N, V, s, scene, options):", "def compute_lighting(P, N, s, scene, options):"
    )
    no_v = no_v.replace(
        "compute_lighting(P, N, scale(-1, D), closest_sphere.specular,",
        "compute_lighting(P, N, closest_sphere.specular,",
    )
    assert no_v.count("def compute_lighting(P, N, s, scene, options):") == 1
    assert "compute_lighting(P, N, closest_sphere.specular," in no_v
    report = check_text(no_v, "4.2")
    lost = [r for r in report.results if r.function == "trace_ray" and not r.passed]
    assert lost and all("compute_lighting() missing 1 required positional argument" in r.message for r in lost)
