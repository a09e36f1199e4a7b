"""The submission contract: loading a file, the reference in place of what it lacks, signatures."""

import math

import numpy as np
import pytest

import cgfs
from cgfs import listing
from cgfs.chapters import scenes_dir
from cgfs.teaching.material.student_file import (
    SubmissionError,
    bind_source,
    contract_parameters,
    load_submission,
    read_source,
)

from .teaching import CHAPTER4, CONTRACT, RIGHT_ANSWERS, chapter

SCENE = scenes_dir() / "official-reflections-demo.toml"


def small(scene, **overrides):
    return cgfs.resolve_options(scene, width=24, height=24, **overrides)


def test_the_contract_is_listing_py_s_parameters():
    assert CONTRACT == ("intersect_ray_sphere", "closest_intersection", "compute_lighting", "reflect_ray", "trace_ray")
    assert contract_parameters("compute_lighting") == ("P", "N", "V", "s", "scene", "options")
    assert contract_parameters("trace_ray") == ("O", "D", "t_min", "t_max", "recursion_depth", "scene", "options")


@pytest.mark.parametrize("path", RIGHT_ANSWERS, ids=lambda p: p.stem)
def test_a_right_answer_renders_the_reference_s_image(path):
    scene = cgfs.load_scene(SCENE)
    options = small(scene, recursion_depth=3)
    listings = load_submission(path)
    assert set(listings.defined) == set(CONTRACT)
    ours = cgfs.render(scene, options, listings=listings)
    assert ours.backend == "listing"
    reference = cgfs.render(scene, options)
    # within rounding: at most a level here and there, on no more than a few pixels
    difference = np.abs(np.asarray(ours).astype(int) - np.asarray(reference).astype(int))
    assert (difference > 1).mean() <= 0.01


def test_a_function_the_file_lacks_is_the_reference_s_and_calls_the_file_s_by_name(tmp_path):
    path = tmp_path / "only_reflect.py"
    path.write_text(
        "calls = []\n\ndef reflect_ray(R, N):\n    calls.append(1)\n"
        "    d = N[0]*R[0] + N[1]*R[1] + N[2]*R[2]\n    return (2*d*N[0]-R[0], 2*d*N[1]-R[1], 2*d*N[2]-R[2])\n"
    )
    listings = load_submission(path)
    assert listings.defined == ("reflect_ray",)
    scene = cgfs.load_scene(SCENE)
    options = small(scene)
    D = listing.canvas_to_viewport(0, -5, scene, options)
    assert listings.trace_ray((0.0, 0.0, 0.0), D, 1.0, math.inf, 3, scene, options) == listing.trace_ray(
        (0.0, 0.0, 0.0), D, 1.0, math.inf, 3, scene, options
    )
    assert listings.module_globals["calls"], "the reference's trace_ray must reach the file's reflect_ray"
    assert listing.trace_ray.__globals__["reflect_ray"] is listing.reflect_ray  # the module is untouched


def test_only_restricts_the_file_to_one_function():
    source = (CHAPTER4 / "right_own_helpers.py").read_text()
    listings = bind_source(source, only=["compute_lighting"])
    assert listings.defined == ("compute_lighting",)
    # inside the file's namespace too, the other contract names are the reference's
    assert listings.module_globals["closest_intersection"] is listings.namespace["closest_intersection"]
    assert listings.namespace["closest_intersection"].__code__ is listing.closest_intersection.__code__


def test_starter_stubs_count_as_not_implemented():
    listings = bind_source(chapter().starter.read_text())
    assert listings.defined == ()
    scene = cgfs.load_scene(SCENE)
    options = small(scene)
    assert np.array_equal(cgfs.render(scene, options, listings=listings).canvas, listing.render(scene, options))


def test_keyword_defaults_are_kept():
    listings = bind_source(
        "def reflect_ray(R, N, k=2.0):\n    return tuple(k*N[i]*sum(a*b for a,b in zip(N,R)) - R[i]"
        " for i in range(3))\n"
    )
    assert listings.reflect_ray((1.0, 2.0, 3.0), (0.0, 1.0, 0.0)) == (-1.0, 2.0, -3.0)


@pytest.mark.parametrize(
    "source, words",
    [
        ("def compute_lighting(P, N, V, s):\n    return 1.0\n", "does not take the contract's arguments"),
        ("trace_ray = 5\n", "is a int, not a function"),
    ],
)
def test_a_signature_that_breaks_the_contract_is_named(source, words):
    listings = bind_source(source)
    assert listings.defined == ()
    ((name, problem),) = listings.problems.items()
    assert words in problem and "(" in problem


@pytest.mark.parametrize(
    "source, words",
    [
        ("def trace_ray(:\n", "line 1"),
        ("raise RuntimeError('boom')\n", "raises RuntimeError while it is loaded: boom"),
        ("import sys\nsys.exit(3)\n", "exits while it is loaded"),
    ],
)
def test_a_file_that_does_not_load_is_one_error(source, words):
    with pytest.raises(SubmissionError, match=words):
        bind_source(source)


def test_reading_refuses_what_is_not_a_submission(tmp_path):
    with pytest.raises(SubmissionError, match="no such submission file"):
        read_source(tmp_path / "missing.py")
    with pytest.raises(SubmissionError, match="not a regular file"):
        read_source(tmp_path)
    binary = tmp_path / "binary.py"
    binary.write_bytes(b"\xff\xfe\x00def")
    with pytest.raises(SubmissionError, match="not UTF-8"):
        read_source(binary)
    big = tmp_path / "big.py"
    big.write_bytes(b"#" * 1_000_001)
    with pytest.raises(SubmissionError, match="larger than"):
        read_source(big)


def test_render_refuses_a_submission_on_the_fast_backend():
    scene = cgfs.load_scene(SCENE)
    with pytest.raises(cgfs.OptionsError, match="listing backend"):
        cgfs.render(scene, small(scene), backend="fast", listings=bind_source(""))


def test_the_conformance_queries_take_a_submission():
    from cgfs.reference.chapter_queries import ChapterQueries
    from cgfs.teaching.material.student_file import reference_listings

    from .teaching import chapter

    scene = cgfs.load_scene(SCENE)
    options = small(scene)
    vectorized = ChapterQueries(scene, options)
    by_listing = ChapterQueries(scene, options, listings=reference_listings())
    for got, expected in zip(by_listing.primary_hits(), vectorized.primary_hits()):
        assert np.array_equal(got, expected)
    for j, mask in vectorized.light_visibility(0.001).items():
        assert np.array_equal(by_listing.light_visibility(0.001)[j], mask)
    wrong = ChapterQueries(scene, options, listings=chapter().mistake("ci-ignores-t-min").listings())
    assert any(
        not np.array_equal(wrong.light_visibility(0.001)[j], mask)
        for j, mask in vectorized.light_visibility(0.001).items()
    )
