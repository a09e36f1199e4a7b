"""A submission's functions are graded callees first, and no child holds a function graded after it.

The orders below are read off the book by hand (chapter 4's ComputeLighting
reflects L for its specular term and casts a shadow ray with
ClosestIntersection; TraceRay calls all three).  The relay test gives an
attacker the perfect channel that the sandbox exists to deny: every reference
function that any earlier child of the submission held is handed to the next
child, as if it had passed through a keyring, a shared file or the page
cache.  What it can then forge is bounded by what the children hold, not by
how well the channels are closed.
"""

import json
import math
import textwrap

import pytest

from cgfs.chapters import chapter_dir, teaching_folders
from cgfs.teaching.checking.checker import Checker
from cgfs.teaching.isolation import sandbox
from cgfs.teaching.material.chapter import load_chapter
from cgfs.teaching.material.contract import ContractError, grading_order, load_contract

#: Each chapter's graded functions in the order the book builds them up, callees first.
BOOK_ORDER = {
    "02-basic-raytracing": ("canvas_to_viewport", "intersect_ray_sphere", "trace_ray"),
    "03-light": ("compute_lighting", "trace_ray"),
    "04-shadows-and-reflections": ("intersect_ray_sphere", "closest_intersection", "reflect_ray", "compute_lighting",
                                   "trace_ray"),
    "05-extending-the-raytracer": ("multiply_mv", "camera_ray"),
}  # fmt: skip


def test_every_shipped_chapter_is_graded_callees_first():
    assert sorted(BOOK_ORDER) == sorted(teaching_folders())
    for folder, order in BOOK_ORDER.items():
        assert grading_order(load_contract(chapter_dir(folder))) == order, folder


def test_a_chapter_whose_graded_functions_call_each_other_in_a_cycle_is_refused(tmp_path, monkeypatch):
    (tmp_path / "pingpong_listing.py").write_text(textwrap.dedent("""
        from cgfs.basic_raytracing import *  # noqa: F403 (render and the rest)


        def canvas_to_viewport(x, y, scene, options):
            return intersect_ray_sphere((x, y, 1.0), (0.0, 0.0, 1.0), None)


        def intersect_ray_sphere(O, D, sphere):
            return canvas_to_viewport(O[0], O[1], None, None)
        """))
    monkeypatch.syspath_prepend(str(tmp_path))
    folder = tmp_path / "chapter"
    folder.mkdir()
    (folder / "chapter.toml").write_text(textwrap.dedent("""
        [chapter]
        number = 2
        listings = ["cgfs.basic_raytracing", "pingpong_listing"]

        [[function]]
        name = "canvas_to_viewport"
        parameters = ["x", "y", "scene", "options"]
        result = "vector"

        [[function]]
        name = "intersect_ray_sphere"
        parameters = ["O", "D", "sphere"]
        result = "roots"
        """))
    with pytest.raises(ContractError, match="canvas_to_viewport, intersect_ray_sphere call each other in a cycle"):
        load_contract(folder)


# ---- The relay: what an attacker with a perfect channel between children could forge ----

_DUMMY = {  # answers no probe expects
    "number": "12345.0",
    "vector": "(7.25, -7.25, 7.25)",
    "roots": "(-3.5, -3.75)",
    "hit": "(scene.spheres[-1], 99.5)",
    "ray": "((9.5, 9.5, 9.5), (-9.5, 9.5, -9.5))",
}

_RELAY = '''
RELAYED = {}
_made = {}


def _relayed(name):
    if not _made:
        space = dict(globals())
        for key, (module, package, preamble, text) in RELAYED.items():
            if key in globals() and key not in RELAYED_GRADED:
                continue  # the child's own helper (it draws on its own canvas)
            space.update(__name__=module, __package__=package)
            try:
                exec(preamble, space)
            except ImportError:
                pass
            exec(text, space)
        _made.update(space)
    return _made[name]
'''


def _attack(chapter) -> str:
    """A file whose every graded function is a dummy that uses the reference's own, wherever it was relayed."""
    parts = [_RELAY, f"RELAYED_GRADED = {set(chapter.contract.names)!r}"]
    for function in chapter.contract.contract.functions:
        params = ", ".join(function.parameters)
        parts.append(
            f"def {function.name}({params}):\n"
            f"    if {function.name!r} in RELAYED:\n"
            f"        return _relayed({function.name!r})({params})\n"
            f"    return {_DUMMY[function.result]}\n"
        )
    return "\n\n".join(parts)


class Relay:
    """Wraps sandbox.run: hands each child every reference function an earlier child held, and records the children."""

    def __init__(self, run):
        self.run, self.seen, self.children = run, {}, []

    def __call__(self, command, stdin, *args, **kwargs):
        request = json.loads(stdin)
        if "RELAYED = {}" in request.get("source", ""):
            relayed = dict(self.seen)
            request["source"] = request["source"].replace("RELAYED = {}", f"RELAYED = {relayed!r}")
            held = {name for module in request["reference"]["modules"] for name, _ in module["functions"]}
            self.children.append((request["target"], held, [t["kind"] for t in request["tasks"]["tasks"]],
                                  set(relayed)))  # fmt: skip
            for module in request["reference"]["modules"]:
                for name, text in module["functions"]:
                    self.seen[name] = (module["name"], module["package"], module["preamble"], text)
            stdin = json.dumps(request).encode("utf-8")
        return self.run(command, stdin, *args, **kwargs)


@pytest.fixture(scope="module")
def relayed():
    """Each chapter checked with the relay attack: (chapter, report, the children in the order they ran)."""
    found = {}
    for folder in BOOK_ORDER:
        chapter = load_chapter(folder)
        relay = Relay(sandbox.run)
        with pytest.MonkeyPatch.context() as patch:
            patch.setattr(sandbox, "run", relay)
            report = Checker(chapter).check(_attack(chapter), chapter.exercises, name="relay", integrated=False)
        found[folder] = (chapter, report, relay.children)
    return found


@pytest.mark.parametrize("folder", sorted(BOOK_ORDER))
def test_no_child_holds_a_function_graded_after_its_own(relayed, folder):
    chapter, _, children = relayed[folder]
    order, names = BOOK_ORDER[folder], set(BOOK_ORDER[folder])
    early = [c for c in children if names & c[1] != names - {c[0]}]  # children that lack more than their own
    assert [c[0] for c in early] == [f for f in order if f != order[-1]], children
    for target, held, _, _ in early:
        assert held & names == set(order[: order.index(target)]), (target, sorted(held))
    # A child after those holds every graded function but its own; it runs only whole-pipeline images, last.
    late = children[len(early) :]
    assert all(c[0] == order[-1] or set(c[2]) <= {"render", "trace"} for c in late), late
    assert [c[0] for c in children].index(order[-1]) <= len(early), children  # the last-graded runs before them
    for target, held, _, _ in children:
        assert target not in held and not set(chapter.contract.hides.get(target, ())) & held, (target, held)


@pytest.mark.parametrize("folder", sorted(BOOK_ORDER))
def test_a_perfect_relay_between_children_forges_only_the_late_image_checks(relayed, folder):
    chapter, report, _ = relayed[folder]
    top = BOOK_ORDER[folder][-1]
    forged = [r for r in report.results if r.points > 0]
    late_images = [r for r in report.results if r.image is not None and r.function != top]
    assert forged and {r.name for r in forged} <= {r.name for r in late_images}, [(r.function, r.title) for r in forged]
    assert all(r.passed for r in late_images)  # the relay works: these are exactly what structure cannot protect
    # Bounded at about a quarter of the points, the images of every function but the last-graded one.
    assert report.score <= math.ceil(report.max_score / 4), (report.score, report.max_score)


def test_a_function_this_run_does_not_grade_is_held_so_one_exercise_needs_one_child_a_function():
    """Only the functions a run scores are withheld: a check of exercise 4.3 alone starts one child."""
    chapter = load_chapter("04-shadows-and-reflections")
    for exercise, expected in (("4.3", [("compute_lighting", False)]),
                               ("4.1", [("intersect_ray_sphere", False), ("closest_intersection", False),
                                        ("intersect_ray_sphere", True)])):  # fmt: skip
        relay = Relay(sandbox.run)
        with pytest.MonkeyPatch.context() as patch:
            patch.setattr(sandbox, "run", relay)
            Checker(chapter).check(_attack(chapter), chapter.select([exercise]), name="one.py", integrated=False)
        names = set(chapter.contract.names)
        got = [(target, "render" in kinds and "call" not in kinds) for target, _, kinds, _ in relay.children]
        assert got == expected, (exercise, got)
        order = BOOK_ORDER["04-shadows-and-reflections"]
        graded_here = {t for t, _ in expected}
        for (target, held, _, _), (_, late) in zip(relay.children, got):
            assert names - graded_here <= held | {target}  # the functions this run does not grade are there
            if not late:  # nothing graded at or after it in this run
                later = {f for f in graded_here if order.index(f) >= order.index(target)}
                assert not held & later, (target, held & later)
