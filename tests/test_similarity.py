"""Similar hand-ins: a renamed, reordered, re-commented copy is caught, and right answers written independently are
not flagged, in every chapter's hand-written corpus; the starter and the listings count for no one."""

import csv
import importlib
import inspect
import io

import pytest

from .teaching import SUBMISSIONS
from .test_grade import BOOK, grade

pytestmark = pytest.mark.xdist_group("similarity")

RENAMED = (SUBMISSIONS / "similar" / "renamed_own_helpers.py").read_text()
OWN = (SUBMISSIONS / "chapter4" / "right_own_helpers.py").read_text()


def _shared(number: int) -> list[str]:
    from cgfs.teaching.material.chapter import load_chapter

    chapter = load_chapter(number)
    starter = (chapter.folder / "exercises" / "starter.py").read_text()
    return [inspect.getsource(importlib.import_module(m)) for m in chapter.contract.listings] + [starter]


@pytest.mark.parametrize("number", [2, 3, 4, 5])
def test_right_answers_written_independently_are_not_flagged(number):
    from cgfs.teaching.grading.similarity import similar_pairs

    rights = sorted((SUBMISSIONS / f"chapter{number}").glob("right_*.py"))
    assert len(rights) >= 2
    assert similar_pairs([(p.name, p.name, p.read_text()) for p in rights], _shared(number)) == []


def test_a_renamed_reordered_recommented_copy_is_caught_and_says_how():
    from cgfs.teaching.grading.similarity import similar_pairs

    rights = sorted((SUBMISSIONS / "chapter4").glob("right_*.py"))
    hand_ins = [(p.name, p.name, p.read_text()) for p in rights] + [("copy.py", "someone", RENAMED)]
    (pair,) = similar_pairs(hand_ins, _shared(4))
    assert (pair.a, pair.b, pair.similarity) == ("copy.py", "right_own_helpers.py", 1.0)
    assert pair.reason == "the same code after renaming, reordering functions and changing comments and layout"
    assert pair.lines_a and pair.lines_b  # the shared regions, to mark on the side-by-side page


def test_one_function_changed_is_still_similar_and_the_starter_alone_is_not():
    from cgfs.teaching.grading.similarity import THRESHOLD, similar_pairs

    edited = RENAMED.replace("return plus(times(1 - refl, here), times(refl, there))",
                             "mixed = plus(times(1 - refl, here), times(refl, there))\n    return mixed")  # fmt: skip
    (pair,) = similar_pairs([("a.py", "a", OWN), ("b.py", "b", edited)], _shared(4))
    assert pair.similarity >= THRESHOLD and pair.reason.endswith("fingerprints shared")  # not the same code
    starter = _shared(4)[-1]
    assert similar_pairs([("a.py", "a", starter), ("b.py", "b", starter + "\n# mine\n")], _shared(4)) == []


def test_identical_files_are_a_pair_unless_they_are_one_student_s_resubmission():
    from cgfs.teaching.grading.similarity import similar_pairs

    (pair,) = similar_pairs([("a.py", "ann", BOOK), ("b.py", "bob", BOOK)], _shared(4))
    assert (pair.similarity, pair.reason) == (1.0, "identical files (the same SHA-256)")
    assert similar_pairs([("a1.py", "ann", BOOK), ("a2.py", "ann", BOOK)], _shared(4)) == []


def test_cgfs_grade_writes_similar_csv_and_a_side_by_side_page_with_the_code_escaped(tmp_path):
    export = tmp_path / "export"
    export.mkdir()
    (export / "right_own_helpers.py").write_text(OWN)
    (export / "copy.py").write_text("# <script>alert(1)</script>\n" + RENAMED)
    (export / "book.py").write_text(BOOK)
    out = tmp_path / "out"
    assert grade(export, "--out", out, "--exercise", "reflect-ray").returncode == 0
    rows = list(csv.DictReader(io.StringIO((out / "similar.csv").read_text("utf-8-sig"))))
    assert [(r["a"], r["b"], r["similarity"]) for r in rows] == [("copy.py", "right_own_helpers.py", "1")]
    page = (out / rows[0]["page"]).read_text()
    assert "<script>alert" not in page and "&lt;script&gt;alert(1)&lt;/script&gt;" in page and 'class="shared"' in page
    summary = (out / "summary.html").read_text()
    assert "Similar hand-ins" in summary and 'href="similar/pair-001.html"' in summary
