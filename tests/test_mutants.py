"""Mutants of the listings (how the probes' strength is measured): what is made, the equivalent lists, and one
killed and one equivalent mutant through the real checker.  The whole score is scripts/mutation_score.py's."""

import ast
import shutil

import pytest

pytestmark = pytest.mark.xdist_group("mutants")


def _contract(n):
    from cgfs.teaching.material.contract import contract_of

    return contract_of(n)


def test_every_operator_comparison_constant_and_argument_is_changed_once():
    from cgfs.teaching.material.mutants import mutants

    made = mutants(_contract(2), "intersect_ray_sphere")
    names = [m.name for m in made]
    assert len(names) == len(set(names)) == 26
    assert {m.kind for m in made} == {"operator", "constant", "comparison", "argument", "sign"}
    assert "intersect_ray_sphere:operator:65 b * b - 4 * a * c -> b * b + 4 * a * c" in names
    assert "intersect_ray_sphere:comparison:66 discriminant < 0 -> discriminant <= 0" in names
    assert "intersect_ray_sphere:argument:59 subtract(O, sphere.center) -> subtract(sphere.center, O)" in names
    for m in made:  # each a student file: it parses, defines the function once, and differs from the book
        tree = ast.parse(m.source)
        defs = [n.name for n in tree.body if isinstance(n, ast.FunctionDef)]
        assert defs == ["intersect_ray_sphere"]
        assert m.after in m.source and m.before != m.after
    # the docstring and the annotations are not code to change
    assert not any("Solves" in m.before or "Vec3" in m.before for m in made)


def test_each_chapter_s_equivalent_mutants_exist_and_a_stale_name_is_one_line(tmp_path):
    from cgfs.teaching.material.contract import ContractError, load_contract
    from cgfs.teaching.material.mutants import equivalent_mutants

    counts = {n: len(equivalent_mutants(_contract(n))) for n in (2, 3, 4, 5)}
    assert all(counts.values()), counts
    folder = tmp_path / "02-copy"
    shutil.copytree(_contract(2).path.parent, folder)
    (folder / "equivalent_mutants.toml").write_text('[[equivalent]]\nmutant = "trace_ray:sign:1 -x -> x"\nwhy = "-"\n')
    with pytest.raises(ContractError) as raised:
        equivalent_mutants(load_contract(folder))
    assert "no mutant 'trace_ray:sign:1 -x -> x'" in str(raised.value) and "\n" not in str(raised.value)


def test_a_killed_mutant_fails_a_check_and_an_equivalent_one_passes_them_all():
    from dataclasses import replace

    from cgfs.teaching.checking.checker import Checker
    from cgfs.teaching.material.chapter import load_chapter
    from cgfs.teaching.material.mutants import equivalent_mutants, mutants

    chapter = load_chapter(2)
    checker = Checker(chapter)
    exercises = [replace(e, checks=tuple(c for c in e.checks if c.function == "intersect_ray_sphere"))
                 for e in chapter.exercises]  # fmt: skip
    exercises = [e for e in exercises if e.checks]
    by_name = {m.name: m for m in mutants(chapter.contract, "intersect_ray_sphere")}
    (equivalent,) = equivalent_mutants(chapter.contract)
    killed = by_name["intersect_ray_sphere:operator:65 b * b - 4 * a * c -> b * b + 4 * a * c"]
    for mutant, passes in ((by_name[equivalent], True), (killed, False)):
        report = checker.check(mutant.source, exercises, name="mutant", integrated=False, earlier=False)
        assert report.loaded and not any(r.not_implemented for r in report.results)
        assert report.passed is passes, [r.message for r in report.results if not r.passed]
