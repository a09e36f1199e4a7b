"""Slips outside the catalogue that an exact relation states: said on every failing probe of the function.

Each file is written as a student writes the slip, put on top of its chapter's book-style right answer;
the relation must be the one named, and said in the message of every probe check that fails, and no
catalogued mistake is named (``test_chapterN_teaching.py`` holds the same files in their corpora).
"""

import pytest

from .teaching import SUBMISSIONS
from .test_every_chapter import chapter, checker

pytestmark = pytest.mark.slow

#: (chapter folder, file, the relation named, words of its sentence)
SLIPS = [
    ("02-basic-raytracing", "wrong_z_towards_camera", "a component negated", "with its z negated"),
    ("02-basic-raytracing", "wrong_normalized_direction", "normalised", "scaled to length 1"),
    ("02-basic-raytracing", "wrong_one_ratio", "one ratio for both axes", "both scaled by the width's ratio Vw / Cw"),
    ("03-light", "wrong_rounded_colour", "whole numbers", "rounded to whole numbers"),
    ("03-light", "wrong_matte_everywhere", "s = -1", "compute_lighting given s = -1"),
    ("04-shadows-and-reflections", "wrong_matte_everywhere", "s = -1", "compute_lighting given s = -1"),
    ("05-extending-the-raytracer", "wrong_ray_swapped", "O and D swapped", "the reference's D and O, swapped"),
    ("05-extending-the-raytracer", "wrong_normalized_d", "normalised", "D is the reference's D"),
]


@pytest.mark.parametrize(("name", "file", "relation", "words"), SLIPS, ids=[s[1] for s in SLIPS])
def test_a_slip_outside_the_catalogue_is_stated_as_its_exact_relation(name, file, relation, words):
    ch = chapter(name)
    folder = SUBMISSIONS / f"chapter{ch.number}"
    source = (folder / "right_book_style.py").read_text() + "\n\n" + (folder / f"{file}.py").read_text()
    report = checker(name).check(source, list(ch.exercises), integrated=False)
    assert report.mistakes == []
    failed = [r for r in report.results if not r.passed and r.image is None and not r.not_implemented]
    assert failed
    assert {r.relation for r in failed} == {relation}, [(r.title, r.relation, r.message) for r in failed]
    assert all(words in r.message for r in failed)
