"""What every chapter's probes must vary, read from the probes themselves (cgfs.chapters.raytracer.probe_inputs):
the inputs where the slips students write show.  docs/mistakes.md's tables of the same are checked with
scripts/mistakes_doc.py --check (test_teaching_material.py)."""

from functools import cache

import pytest

#: function -> properties its probes must vary, in every chapter that grades it (lights: where it lights)
MUST_VARY = {
    "canvas_to_viewport": ["Vw / Cw = Vh / Ch", "a square canvas", "x below 0", "y below 0"],
    "intersect_ray_sphere": ["O at the origin", "a component of D below 0", "|D| = 1"],
    "closest_intersection": ["O at the origin", "a component of D below 0"],
    "compute_lighting": ["the ambient light listed first", "two ambient lights or more", "matte (s = -1)",
                         "a light with <N, L> <= 0 and <R, V> > 0", "a component of P below 0"],  # fmt: skip
    "trace_ray": ["O at the origin", "a component of D below 0", "|D| = 1"],
    "camera_ray": ["Vw / Cw = Vh / Ch", "the camera at the origin", "the camera not turned", "x below 0", "y below 0"],
}
#: trace_ray where it lights (chapters 3 and 4), and where it reflects (chapter 4)
LIT_TRACE = ["the ambient light listed first", "two ambient lights or more"]
REFLECTING_TRACE = ["recursion depth 0", "a reflective sphere"]


@cache
def variation(number: int):
    from cgfs.chapters.raytracer.probe_inputs import variation
    from cgfs.teaching.material.chapter import load_chapter

    return variation(load_chapter(number))


@pytest.mark.parametrize("number", [2, 3, 4, 5])
def test_every_graded_function_s_probes_vary_what_its_slips_hide_behind(number):
    found = variation(number)
    assert found, "no function's probes were read"
    for function, answer in found.items():
        wanted = list(MUST_VARY.get(function, []))
        if function == "trace_ray" and number >= 3:
            wanted += LIT_TRACE
        if function == "trace_ray" and number == 4:
            wanted += REFLECTING_TRACE
        held = [p for p in wanted if p not in answer["varied"]]
        assert not held, f"chapter {number} {function}: its probes hold fixed {held}"


def test_what_is_held_fixed_is_said_too():
    """Not only what varies: chapter 4 hands ComputeLighting only unit normals (its TraceRay divides N by |N|),
    and lights every TraceRay probe with a point light, and the answer says so."""
    assert "|N| = 1" in variation(4)["compute_lighting"]["always"]
    assert "a point light" in variation(4)["trace_ray"]["always"]
    assert "no ambient light" in variation(4)["trace_ray"]["never"]


def test_one_case_varies_nothing():
    from cgfs.chapters.raytracer import probe_inputs
    from cgfs.teaching.material.chapter import load_chapter

    chapter = load_chapter(2)

    class OneCase:
        def cases(self, function, name):
            return chapter.probes.cases(function, name)[:1]

    class Narrowed:
        def __getattr__(self, name):
            return OneCase() if name == "probes" else getattr(chapter, name)

    narrowed = Narrowed()
    narrowed.exercises = [e for e in chapter.exercises if "canvas_to_viewport" in e.functions][:1]
    narrowed.exercises = [type(e)(**{**e.__dict__, "checks": e.checks[:1]}) for e in narrowed.exercises]
    answer = probe_inputs.variation(narrowed)["canvas_to_viewport"]
    assert answer["varied"] == [] and len(answer["always"]) + len(answer["never"]) == 5
