"""Chapters as data: the engine names no chapter, and a chapter of a course's own is listed, checked and traced.

The fake chapter (``tests/fake_chapter/07-fog``) grades one function of a listing module of its own
(``tests/fake_chapter/toylistings.py``), which no part of cgfs knows: everything the engine uses comes
from that folder.
"""

import ast
import io
import os
import shutil
import subprocess
import sys
import tokenize
from pathlib import Path

import pytest

from cgfs.chapters import teaching_folders
from cgfs.teaching.material.contract import load_contract

ROOT = Path(__file__).resolve().parents[1]
FAKE = Path(__file__).resolve().parent / "fake_chapter"
ENGINE = [ROOT / "cgfs" / "teaching", ROOT / "cgfs" / "child"]

RIGHT = '''
def fog(color, t):
    dim = 1 / t
    return tuple(c * dim for c in color)
'''
#: the catalogued mistake, in a student's words
TIMES_T = '''
def fog(color, t):
    return (color[0] * t, color[1] * t, color[2] * t)
'''
#: a mistake in no catalogue
SQUARED = '''
def fog(color, t):
    return tuple(c / (t * t) for c in color)
'''


def _chapter_words() -> set[str]:
    """Every name a shipped chapter's contract gives the engine, and the chapters' own names."""
    words = set()
    for folder in teaching_folders():
        chapter = load_contract(ROOT / "chapters" / folder)
        words |= set(chapter.contract.recorded) | set(chapter.names) | {folder, Path(chapter.starter).stem}
        for hidden in chapter.hides.values():
            words |= set(hidden)
        words |= set(chapter.listings)
    return words


def test_the_engine_names_no_chapter_and_no_listing_function():
    """Code of ``cgfs/teaching`` and ``cgfs/child`` (names and strings; not docstrings, comments or help
    examples) holds no function name of any chapter's contract, no listing module and no chapter folder."""
    words = _chapter_words()
    assert {"trace_ray", "compute_lighting", "04-shadows-and-reflections", "cgfs.listing"} <= words  # it can fail
    found = []
    for path in sorted(p for folder in ENGINE for p in folder.glob("*.py")):
        source = path.read_text()
        tree = ast.parse(source)
        prose = {  # docstrings, and the CLI's help examples (module constants ending in _EPILOG)
            node.body[0].value.lineno
            for node in ast.walk(tree)
            if isinstance(node, (ast.Module, ast.ClassDef, ast.FunctionDef, ast.AsyncFunctionDef))
            and node.body
            and isinstance(node.body[0], ast.Expr)
            and isinstance(node.body[0].value, ast.Constant)
        } | {
            node.value.lineno
            for node in tree.body
            if isinstance(node, ast.Assign) and any(getattr(t, "id", "").endswith("_EPILOG") for t in node.targets)
        }
        for token in tokenize.generate_tokens(io.StringIO(source).readline):
            if token.type == tokenize.NAME and token.string in words:
                found.append(f"{path.relative_to(ROOT)}:{token.start[0]}: {token.string}")
            elif token.type == tokenize.STRING and token.start[0] not in prose:
                found += [f"{path.relative_to(ROOT)}:{token.start[0]}: {w!r}" for w in words if w in token.string]
    assert found == []


@pytest.fixture(scope="module")
def fake(tmp_path_factory):
    """The fake chapter copied to a temporary folder, its listing module importable here and in children."""
    where = tmp_path_factory.mktemp("course")
    shutil.copytree(FAKE / "07-fog", where / "07-fog")
    shutil.copy(FAKE / "toylistings.py", where / "toylistings.py")
    sys.path.insert(0, str(where))
    yield where / "07-fog"
    sys.path.remove(str(where))
    sys.modules.pop("toylistings", None)


def _cli(fake, *args, cwd=None):
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(fake.parent), os.environ.get("PYTHONPATH", "")])}
    return subprocess.run(
        [sys.executable, "-m", "cgfs", *map(str, args)], capture_output=True, text=True, env=env, cwd=cwd, timeout=180
    )


@pytest.fixture(scope="module")
def checker(fake):
    from cgfs.teaching.checking.checker import Checker
    from cgfs.teaching.material.chapter import load_chapter

    return Checker(load_chapter(fake))


def test_the_fake_chapter_loads_from_its_folder(checker):
    chapter = checker.chapter
    assert (chapter.number, chapter.title, chapter.functions) == (7, "Fog", ("fog",))
    assert [e.id for e in chapter.exercises] == ["7.1"] and [m.id for m in chapter.mistakes] == ["fog-times-t"]
    assert chapter.contract.helpers == "" and chapter.contract.starter == "fog.py"


@pytest.mark.parametrize(
    "source, score, named",
    [(RIGHT, 3.0, []), (TIMES_T, 0.0, ["fog-times-t"]), (SQUARED, 0.0, [])],
    ids=["right", "catalogued", "uncatalogued"],
)
def test_the_fake_chapter_is_checked_against_its_own_reference(checker, source, score, named):
    report = checker.check(source, list(checker.chapter.exercises), integrated=True)
    assert report.score == score and report.max_score == 3.0
    assert report.mistakes == named
    assert report.integrated is not None  # its whole-pipeline image, rendered by its own listings
    assert (report.integrated.share == 0.0) == (source == RIGHT)
    if source == SQUARED:
        assert "for t = 2: expected (100, 50, 25), got (50, 25, 12.5)" in report.results[0].message


def test_the_fake_chapter_from_the_command_line(fake, tmp_path):
    listed = _cli(fake, "exercise", "list", "--chapter", fake)
    assert listed.returncode == 0, listed.stderr
    assert "chapter 7: Fog (fog.py)" in listed.stdout and "7.1" in listed.stdout
    started = _cli(fake, "exercise", "start", "--chapter", fake, cwd=tmp_path)
    assert started.returncode == 0, started.stderr
    assert (tmp_path / "fog" / "fog.py").read_text() == (fake / "exercises" / "starter.py").read_text()
    wrong = tmp_path / "fog" / "fog.py"
    wrong.write_text(TIMES_T)
    checked = _cli(fake, "check", wrong, "--chapter", fake, "--out", tmp_path / "images")
    assert checked.returncode == 1, checked.stderr
    assert "fog-times-t" in checked.stdout and "Traceback" not in checked.stderr
    traced = _cli(fake, "trace", fake / "scenes" / "fogged.toml", "--chapter", fake, "--size", "16x16",
                  "--pixel", "8,8", "--submission", wrong)  # fmt: skip
    assert traced.returncode == 0, traced.stderr
    lines = traced.stdout.splitlines()
    assert lines[0] == "pixel (8, 8) = canvas (0, -1)"
    assert any(line.startswith("fog(color = (255, 0, 0), t = ") for line in lines)  # told in the plain form
    assert "first divergence in pixel > fog: fog returned" in traced.stdout


def test_a_malformed_chapter_is_one_line_naming_the_file_and_key(fake, tmp_path):
    broken = tmp_path / "07-fog"
    shutil.copytree(fake, broken)
    toml = broken / "chapter.toml"
    toml.write_text(toml.read_text().replace('result = "vector"', 'result = "colour"'))
    done = _cli(fake, "exercise", "list", "--chapter", broken)
    assert done.returncode == 2 and "Traceback" not in done.stderr
    assert done.stderr.strip().splitlines() == [
        f"cgfs: error: {toml}: [[function]] 1: result must be one of number, vector, roots, hit, ray, got 'colour'"
    ]
    nothing = _cli(fake, "exercise", "list", "--chapter", tmp_path)
    assert nothing.returncode == 2 and "holds no chapter.toml" in nothing.stderr


def test_every_shipped_image_check_renders_its_chapter_s_model():
    """An image check's scene and options ask for the model of the chapter it is in (shadows in 4, a turned camera
    in 5, ...), so the fast backend's reference image is that chapter's listings' picture."""
    from cgfs.model import model_chapter
    from cgfs.teaching.checking.checker import Checker
    from cgfs.teaching.material.chapter import load_chapters

    for chapter in load_chapters():
        checker = Checker(chapter)
        for spec in (c for e in chapter.exercises for c in e.checks if c.image is not None):
            scene, options = checker.plan.image_setup(spec.image)
            assert model_chapter(scene, options) == chapter.number, spec.title


def test_each_shipped_chapter_s_reference_is_the_book_s_listings_up_to_it():
    """chapter.toml names a chapter's reference modules; the renderer's model (cgfs.model) knows the same chain."""
    from cgfs.model import CHAPTER_MODULES

    for folder in teaching_folders():
        chapter = load_contract(ROOT / "chapters" / folder)
        assert chapter.listings == tuple(m for c, m in CHAPTER_MODULES.items() if c <= chapter.number), folder


@pytest.mark.parametrize(
    ("edit", "expected"),
    [
        (lambda text: "function = 3\n" + text, "not valid TOML: "),  # TOML itself refuses the key redefined
        (lambda text: "function = 3\n" + text.split("[[function]]")[0], "key 'function': must be an array of tables"),
        (lambda text: text + "\n[chapters]\n", "unknown key 'chapters' (did you mean 'chapter'?)"),
        (lambda text: text.replace("[chapter]", "[chapter]\nnumbr = 7", 1), "[chapter]: unknown key 'numbr'"),
        (lambda text: text.replace("[[function]]", "[[function]]\nhide = []", 1), "[[function]] 1: unknown key 'hide'"),
    ],
)
def test_chapter_toml_is_read_as_every_toml_file_is_read(fake, tmp_path, edit, expected):
    """chapter.toml goes through the one TOML reader (cgfs.tomltable): one line naming the file, table and key."""
    from cgfs.teaching.material.contract import ContractError

    broken = tmp_path / "07-fog"
    shutil.copytree(fake, broken)
    toml = broken / "chapter.toml"
    toml.write_text(edit(toml.read_text()))
    with pytest.raises(ContractError) as refused:
        load_contract(broken)
    assert str(refused.value).startswith(f"{toml}: ") and expected in str(refused.value)
    assert "\n" not in str(refused.value)


def test_a_manifest_saved_with_a_byte_order_mark_loads_and_one_not_in_utf8_is_one_line(fake, tmp_path):
    from cgfs.teaching.material.chapter import MaterialError, load_chapter

    for name, encode, expected in [("bom", lambda t: b"\xef\xbb\xbf" + t.encode(), None),
                                   ("latin", lambda t: ("# café\n" + t).encode("latin-1"), "not UTF-8")]:  # fmt: skip
        copy = tmp_path / name / "07-fog"
        shutil.copytree(fake, copy)
        manifest = next(copy.glob("exercises/*/manifest.toml"))
        manifest.write_bytes(encode(manifest.read_text()))
        if expected is None:
            assert load_chapter(copy).exercises  # a Windows editor's file is read as any other
        else:
            with pytest.raises(MaterialError, match=rf"^{manifest}: not a TOML manifest \(not UTF-8 text\)$"):
                load_chapter(copy)
