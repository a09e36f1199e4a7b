"""Which chapter cgfs check and cgfs grade use, and the first line that says why.

The files are the corpora's own, renamed as students name theirs (``myrt.py``), plus the cases a
name cannot settle: a partial file two chapters share, a file that does not parse.
"""

import shutil

import pytest

from cgfs.teaching.material.which_chapter import ChapterChoiceError, choose

from .teaching import SUBMISSIONS

CORPORA = {number: SUBMISSIONS / f"chapter{number}" for number in (2, 3, 4, 5)}
RIGHT = [(number, path) for number, folder in CORPORA.items() for path in sorted(folder.glob("right_*.py"))]
LIGHTING_ONLY = "def compute_lighting(P, N, V, s, scene, options):\n    return 1.0\n"


@pytest.mark.parametrize(("number", "path"), RIGHT, ids=[f"{n}-{p.stem}" for n, p in RIGHT])
def test_a_right_answer_under_any_name_is_checked_as_its_own_chapter(number, path):
    choice = choose(files=[("myrt.py", path.read_text())])
    assert choice.chapter.number == number
    defined = [f for f in choice.chapter.functions if f"def {f}(" in path.read_text()]
    assert choice.line() == f"chapter {number} ({choice.chapter.title}): the file defines {', '.join(defined)}"


def test_a_file_that_writes_its_own_earlier_helper_is_the_chapter_it_completes():
    """Chapter 3's right answer with its own IntersectRaySphere: two functions each of chapters 2, 3 and 4."""
    source = (CORPORA[3] / "right_book_style.py").read_text()
    assert "def intersect_ray_sphere(" in source
    assert choose(files=[("homework.py", source)]).chapter.number == 3


def test_a_file_two_chapters_share_is_one_line_naming_the_flag_unless_its_name_settles_it():
    with pytest.raises(ChapterChoiceError) as ambiguous:
        choose(files=[("lighting.py", LIGHTING_ONLY)])
    assert str(ambiguous.value) == (
        "the file fits chapters 3 and 4 alike (it defines compute_lighting); give --chapter 3 or --chapter 4"
    )
    assert ambiguous.value.exit_code == 2
    assert choose(files=[("chapter3.py", LIGHTING_ONLY)]).chapter.number == 3
    assert choose(files=[("Chapter4.PY", LIGHTING_ONLY)]).chapter.number == 4


def test_a_file_that_does_not_parse_goes_by_its_name_else_the_default_chapter_said_so():
    broken = "def trace_ray(O, D,\n"
    named = choose(files=[("chapter5.py", broken)])
    assert (named.chapter.number, named.why) == (5, "the file is named chapter5.py")
    unnamed = choose(files=[("homework.py", broken)])
    assert unnamed.chapter.number == 4 and unnamed.why.startswith("the default chapter: the file defines no function")
    assert "--chapter N" in unnamed.why


def test_the_flag_and_exercise_ids_come_first_and_must_agree():
    two = (CORPORA[2] / "right_book_style.py").read_text()
    assert choose(3, files=[("myrt.py", two)]).why == "as asked (--chapter 3)"  # what the user says wins
    by_id = choose(None, ["2.1"], files=[("x.py", LIGHTING_ONLY)])
    assert (by_id.chapter.number, by_id.why) == (2, "exercise 2.1 is chapter 2's")
    with pytest.raises(ChapterChoiceError, match="ids of chapters 2, 3 at once"):
        choose(None, ["2.1", "3.1"])
    with pytest.raises(ChapterChoiceError, match=r"--exercise 2\.\*: not an exercise of chapter 3"):
        choose(3, ["2.1"])
    with pytest.raises(ChapterChoiceError, match="there is no chapter 9"):
        choose(None, ["9.1"])


def test_cgfs_check_says_its_chapter_on_the_first_line_and_in_the_json(cli, tmp_path):
    mine = tmp_path / "myrt.py"
    shutil.copy(CORPORA[2] / "right_book_style.py", mine)
    code, out, err = cli(["check", mine, "--out", tmp_path / "img"])
    assert code == 0, err
    assert out.splitlines()[0] == (
        "chapter 2 (Basic Raytracing): the file defines canvas_to_viewport, intersect_ray_sphere, trace_ray"
    )
    code, out, err = cli(["check", mine, "--out", tmp_path / "img", "--json"])
    assert code == 0 and '"number": 2' in out.split('"submission"')[0]
    shared = tmp_path / "lighting.py"
    shared.write_text(LIGHTING_ONLY)
    code, out, err = cli(["check", shared, "--out", tmp_path / "img2"])
    assert (code, out) == (2, "") and err.count("\n") == 1 and "give --chapter 3 or --chapter 4" in err


@pytest.mark.slow
def test_cgfs_grade_takes_a_class_s_chapter_from_its_hand_ins_taken_together(cli, tmp_path):
    """Chapter 2's class, every file named chapter2.py, graded without --chapter: chapter 2's full marks."""
    export = tmp_path / "export"
    rights = sorted(CORPORA[2].glob("right_*.py"))
    for k, path in enumerate(rights):
        (export / f"student{k}").mkdir(parents=True)
        shutil.copy(path, export / f"student{k}" / "chapter2.py")
    (export / "student9").mkdir()
    (export / "student9" / "chapter2.py").write_text("def trace_ray(O, D,\n")  # one that does not parse
    code, out, err = cli(["grade", export, "--out", tmp_path / "grades"])
    assert code == 0, err
    assert out.splitlines()[0] == (
        f"chapter 2 (Basic Raytracing): {len(rights)} of the {len(rights) + 1} hand-ins define its functions "
        "(canvas_to_viewport, intersect_ray_sphere, trace_ray)"
    )
    rows = (tmp_path / "grades" / "grades.csv").read_text(encoding="utf-8-sig").splitlines()
    header = rows[0].split(",")
    scores = {row.split(",")[0]: row.split(",") for row in rows[1:]}
    score, max_score = header.index("score"), header.index("max_score")
    full = [r for r in scores.values() if r[score] == r[max_score]]
    assert len(full) == len(rights) and all(float(r[max_score]) == 29 for r in scores.values()), rows
