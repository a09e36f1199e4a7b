"""Diagnosis you can trust: mistakes students write by hand, named only when they explain every answer.

The corpus in ``tests/submissions/wrong_*.py`` holds wrong functions written as students write them, most
of them *not* mistakes of the catalogue. Each is checked as a whole chapter, on top of a right answer
for the other functions, in the real child process. For each the test states the functions that must
lose points (every other column keeps full marks), exactly which catalogued mistakes are named (so any
other name fails it), and, where the checker finds one, words of the exact relation it reports.
"""

import pytest

from .teaching import CHAPTER4, CONTRACT, assert_named_exactly, chapter, check_text

#: file -> (functions that must lose points, mistakes named (exactly), words of a relation reported or None)
CORPUS = {
    # not in the catalogue
    "wrong_reversed_l": ({"compute_lighting"}, [], None),
    "wrong_no_ambient": ({"compute_lighting"}, [], "without the ambient light's"),
    "wrong_depth_from_options": ({"trace_ray"}, [], None),
    "wrong_normalized_l": ({"compute_lighting"}, [], "without the point light"),
    "wrong_farthest_hit": ({"closest_intersection"}, [], None),
    "wrong_trace_ignores_t_min": ({"trace_ray"}, [], None),
    "wrong_normal_over_r2": ({"trace_ray"}, [], None),
    "wrong_clamps_inside": ({"trace_ray"}, [], "clamped only when it is written to the canvas"),
    "wrong_one_root": ({"intersect_ray_sphere"}, [], "only one of your roots is the reference's"),
    "wrong_integer_roots": ({"intersect_ray_sphere"}, [], "rounded to whole numbers"),
    "wrong_missing_weight": ({"trace_ray"}, [], "without the weight 1 - r on the local colour"),
    "wrong_directional_sign": ({"compute_lighting"}, [], "without the directional light"),
    "wrong_matte_everywhere": ({"trace_ray"}, [], "compute_lighting given s = -1"),
    # found by mutation testing: no probe's reflection ray was longer than 1 with an object within epsilon |R|
    "wrong_unit_reflection": ({"trace_ray"}, [], None),
    # catalogued mistakes, written in a student's own words
    "wrong_no_recursion": ({"trace_ray"}, ["tr-no-recursion"], None),
    "wrong_unnormalized_normal": ({"trace_ray"}, ["tr-unnormalized-normal"], None),
    "wrong_break_when_shadowed": ({"compute_lighting"}, ["cl-return-when-shadowed"], None),
    "wrong_reflect_negated": ({"reflect_ray"}, ["rr-negated"], None),
    # two catalogued mistakes in one function
    "wrong_two_in_lighting": ({"compute_lighting"}, ["cl-negative-diffuse", "cl-specular-on-matte"], None),
    "wrong_fixed_shadow_ray": ({"compute_lighting"}, ["cl-hardcoded-epsilon", "cl-point-t-max-infinite"], None),
    "wrong_reflects_d_swapped_mix": ({"trace_ray"}, ["tr-mix-swapped", "tr-reflects-d"], None),
}
#: The right answers the wrong functions are put on top of (varied, so no style is assumed).
BASES = ["right_book_style", "right_own_helpers", "right_numpy_inside"]


def test_the_corpus_is_mostly_outside_the_catalogue_and_complete():
    files = {p.stem for p in CHAPTER4.glob("wrong_*.py")}
    assert files == set(CORPUS)
    outside = [name for name, (_, named, _) in CORPUS.items() if not named]
    assert len(CORPUS) >= 15 and len(outside) > len(CORPUS) / 2


def _submission(name: str) -> str:
    base = BASES[sorted(CORPUS).index(name) % len(BASES)]
    return (CHAPTER4 / f"{base}.py").read_text() + "\n\n" + (CHAPTER4 / f"{name}.py").read_text()


@pytest.mark.parametrize("name", sorted(CORPUS))
def test_a_hand_written_mistake_is_named_only_if_it_explains_every_answer(name):
    wrong, named, relation = CORPUS[name]
    report = check_text(_submission(name))
    # what is named, and nothing else; every wrong function loses points in its own column, the others keep full marks
    assert report.mistakes == named
    failed = assert_named_exactly(report, chapter(), wrong, named)
    assert set(report.points_by_function()) == set(CONTRACT)
    # a relation is stated only where the test expects one, in plain words, on every failing probe check
    probes = [r for r in failed if r.image is None and not r.message.startswith("rendering")]
    if relation is None:
        assert [r.relation for r in failed if r.relation] == []
    else:
        assert probes and all(r.relation and relation in r.message for r in probes), [r.message for r in probes]


def test_a_right_answer_that_prints_megabytes_keeps_full_marks_and_a_bounded_excerpt():
    report = check_text((CHAPTER4 / "right_noisy.py").read_text(), "4.1", "reflect-ray")
    assert report.score == report.max_score and report.mistakes == []
    assert "loading my chapter 4" in report.output and "\x1b" not in report.output.replace("\\x1b", "")
    assert len(report.output) < 200_000


def test_a_failing_check_without_a_name_points_at_the_smallest_case_of_its_function():
    report = check_text(_submission("wrong_directional_sign"), "4.3")
    acne = next(r for r in report.results if r.name == "no shadow acne")
    assert not acne.passed and acne.mistakes == ()
    assert "in the check '4.3 compute_lighting: a directional light': start there" in acne.hint
    directional = next(r for r in report.results if r.name == "a directional light")
    assert not directional.passed and "start there" not in directional.hint


def test_the_trace_command_in_a_message_names_the_file_as_given():
    report = check_text(_submission("wrong_reversed_l"), "4.3", file="my work/chapter 4.py")
    image = next(r for r in report.results if r.function == "compute_lighting" and r.name == "image")
    assert "--submission 'my work/chapter 4.py'" in image.message


def test_a_clamped_expected_colour_says_the_canvas_clamps_it():
    report = check_text(_submission("wrong_clamps_inside"), "4.2")
    local = next(r for r in report.results if r.name == "local colour")
    assert "expected (0, 329.8002481, 0) (a colour; the canvas clamps it to (0, 255, 0))" in local.message
