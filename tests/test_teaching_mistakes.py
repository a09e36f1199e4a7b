"""Catalogued mistakes made in the reference, alone and together; the search for what explains the answers;
the exact relations stated when nothing does."""

import itertools
import shutil
from dataclasses import replace

import pytest

from cgfs.chapters import CHAPTERS_DIR
from cgfs.chapters.raytracer import relations
from cgfs.teaching.checking import diagnosis
from cgfs.teaching.checking.answers import evaluate as _evaluate
from cgfs.teaching.material.chapter import MaterialError, load_chapter
from cgfs.teaching.material.chapter_helpers import Failure
from cgfs.teaching.material.mistakes import edits, made, made_source
from cgfs.teaching.stepthrough.pixel_trace import vector_relation

from .teaching import CONTRACT, chapter, checker


@pytest.mark.parametrize("function", CONTRACT)
def test_mistakes_of_one_function_combine_in_any_order(function):
    mistakes = chapter().mistakes_of(function)
    for a, b in itertools.combinations(mistakes, 2):
        assert made_source([a, b]) == made_source([b, a])
        together = made_source([a, b])
        if together is None:  # they edit the same words: only ever contradictory mistakes
            assert any(x.end > y.start and y.end > x.start for x in edits(a) for y in edits(b)) or (
                a.rewrite or b.rewrite
            )
            continue
        if not (a.rewrite or b.rewrite):  # a rewrite may remove the code the other edits (then they are one)
            assert together not in (made_source([a]), made_source([b]))
        compile(together, "<pair>", "exec")


def test_only_contradictory_mistakes_collide():
    colliding = {
        (a.id, b.id)
        for f in CONTRACT
        for a, b in itertools.combinations(chapter().mistakes_of(f), 2)
        if made([a, b]) is None
    }
    assert colliding == {
        ("irs-tangent-misses", "irs-no-miss-check"),
        ("cl-shadow-t-min-zero", "cl-hardcoded-epsilon"),
        ("cl-no-shadows", "cl-return-when-shadowed"),
        ("cl-no-shadows", "cl-shadow-spares-specular"),
        ("cl-return-when-shadowed", "cl-shadow-spares-specular"),
    }


def test_a_rewrite_composes_with_text_edits():
    ch = chapter()
    both = made_source([ch.mistake("ci-ignores-t-min"), ch.mistake("ci-nearer-root-only")])
    assert "t1" not in both.split("for sphere")[1].split("return")[0].replace("t1, t2", "")
    assert "-INF" in both


def _copy_chapter(tmp_path):
    folder = tmp_path / "ch"
    shutil.copytree(CHAPTERS_DIR / "04-shadows-and-reflections", folder)
    return folder, folder / "mistakes.toml"


def test_a_stale_replacement_is_one_line_naming_the_mistake(tmp_path):
    folder, catalogue = _copy_chapter(tmp_path)
    catalogue.write_text(catalogue.read_text().replace('[["2 * dot(N, R)", "dot(N, R)"]]', '[["3 * dot(N, R)", ""]]'))
    with pytest.raises(
        MaterialError, match=r"mistakes.toml: \[\[mistake\]\] \d+, key 'replace': mistake rr-missing-two"
    ):
        load_chapter(folder=folder)


def test_a_rewrite_must_exist_and_apply(tmp_path):
    folder, catalogue = _copy_chapter(tmp_path)
    text = catalogue.read_text()
    catalogue.write_text(text.replace('rewrite = "return_local_colour"', 'rewrite = "return_colour"'))
    with pytest.raises(MaterialError, match="no function 'return_colour' in .*rewrites.py; known: "):
        load_chapter(folder=folder)
    catalogue.write_text(
        text.replace('function = "trace_ray"\ntitle = "No reflections at all"', 'function = "reflect_ray"\ntitle = "x"')
    )
    with pytest.raises(MaterialError, match="tr-no-recursion: its rewrite does not apply"):
        load_chapter(folder=folder)


def test_the_search_names_the_smallest_sets_that_explain_everything():
    # Three items of evidence; "a" and "b" each explain two, together all three; "c" explains nothing.
    explains = {("a",): {0, 1}, ("b",): {1, 2}, ("a", "b"): {0, 1, 2}, ("a", "b", "c"): {0, 1, 2}}

    def reproduces(combo, item):
        return item in explains.get(combo, set())

    assert diagnosis.explanations(["a", "b", "c"], [0, 1, 2], reproduces) == [("a", "b")]
    assert diagnosis.explanations(["a", "b", "c"], [1], reproduces) == [("a",), ("b",)]
    assert diagnosis.explanations(["a", "b", "c"], [0, 1, 2, 3], reproduces) == []
    assert diagnosis.needed(("a", "b"), [0], reproduces) == ("a",)


def test_triples_are_skipped_where_there_are_too_many():
    tried = []

    def reproduces(combo, item):
        tried.append(combo)
        return False

    many = [f"m{k}" for k in range(20)]  # 190 pairs are tried; C(20, 3) = 1140 triples are too many
    diagnosis.explanations(many, [0], reproduces)
    assert max(len(c) for c in tried) == 2


def _probe_tasks(function, probe):
    spec = next(c for e in chapter().exercises for c in e.checks if c.function == function and c.probe == probe)
    return [
        t
        for t in checker().tasks(chapter().select([spec.exercise]), integrated=False)
        if t.id.startswith(f"{spec.exercise}/{function}/{spec.name}#")
    ]


def test_a_relation_is_stated_only_when_it_holds_on_every_failing_case():
    from cgfs.teaching.material.student_file import reference_listings

    ref = reference_listings()
    tasks = _probe_tasks("compute_lighting", "two_lights") + _probe_tasks("compute_lighting", "specular")
    expected = [evaluate(ref, t) for t in tasks]
    ambient = [
        sum(light.intensity for light in t.scene.lights if type(light).__name__ == "AmbientLight") for t in tasks
    ]
    without = [Failure(t, e, e - a) for t, e, a in zip(tasks, expected, ambient)]
    found = find_relation("compute_lighting", without)
    assert found.name == "without the ambient light"
    assert found.sentences[0] == "your result equals the reference's without the ambient light's 0.2"
    # one case that does not fit, and nothing is claimed
    assert find_relation("compute_lighting", without[:-1] + [Failure(tasks[-1], expected[-1], 0.123)]) is None


def test_every_relation_variant_can_be_made_from_the_listing():
    variants = [relations._mix_variant(name, a, b) for name, a, b, _ in relations._MIXES] + [relations._CLAMPED_LOCAL]
    for variant in variants:
        assert made([replace(variant, chapter=chapter().contract)]) is not None, variant.id


def test_vector_words():
    assert vector_relation([1.0, 2.0, 3.0], [-1.0, -2.0, -3.0], {}) == "is negated"
    assert vector_relation([1.0, 2.0, 3.0], [0.0, 0.0, 1.0], {"N": [0.0, 0.0, 1.0]}) == "equals N"
    assert vector_relation([1.0, 2.0, 3.0], [2.0, 4.0, 6.0], {}) == "is scaled by 2"
    assert vector_relation([1.0, 2.0, 3.0], [3.0, 2.0, 1.0], {}) == "has its components in another order"
    assert vector_relation([1.0, 2.0, 3.0], [1.0, 2.0, 4.0], {}) == ""


def test_trace_ray_relations_read_the_parts_of_listing_4_4():
    from cgfs.teaching.material.student_file import reference_listings

    ref = reference_listings()
    tasks = _probe_tasks("trace_ray", "local")
    expected = [evaluate(ref, t) for t in tasks]
    colours = [relations.parts_of(chapter().contract, t).color for t in tasks]
    found = find_relation("trace_ray", [Failure(t, e, c) for t, e, c in zip(tasks, expected, colours)])
    assert found.name == "unlit" and "as if the light at the point were 1" in found.sentences[0]
    bright = _probe_tasks("trace_ray", "bright")
    parts = relations.parts_of(chapter().contract, bright[0])
    assert parts.hit and parts.r == 0.5 and parts.reflected == (0.0, 0.0, 0.0)
    assert evaluate(ref, bright[0]) == tuple(0.5 * c for c in parts.local)


def evaluate(listings, task):
    return _evaluate(listings, task, chapter().contract.contract)


def find_relation(function, failures):
    return relations.find_relation(chapter().contract, function, failures)
