"""A signature mistake should cost only the function that has it.

A student who drops ``options`` from ``compute_lighting`` also calls it without ``options`` from their
own ``trace_ray``. Today the binding leaves the reference's ``compute_lighting`` in place of theirs,
which their ``trace_ray`` then calls with one argument too few: ``trace_ray`` loses every point too.
The reference's version should stand in for the broken function wherever the student calls it, taking
the student's arguments (the options it needs are the task's).
"""

import pytest

from .teaching import SUBMISSIONS, check_text

BOOK = (SUBMISSIONS / "right_book_style.py").read_text()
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


@pytest.mark.xfail(
    strict=True, reason="binding with the reference standing in for a function with a signature problem"
)
def test_a_dropped_parameter_costs_only_its_own_function():
    report = check_text(NO_OPTIONS, "4.3", "4.2")
    points = report.points_by_function()
    maxima = {}
    for r in report.results:
        maxima[r.function] = maxima.get(r.function, 0) + r.max_points
    assert points["compute_lighting"] == 0
    assert points["trace_ray"] == maxima["trace_ray"], [r.message for r in report.results if not r.passed]
