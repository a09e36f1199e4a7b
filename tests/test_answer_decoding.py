"""Decoding a child's answers is total: any JSON value is a value or an AnswerError, never a crash."""

from __future__ import annotations

import json
import re
import textwrap
from dataclasses import replace

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from cgfs.teaching.checking.answers import AnswerError, decode
from cgfs.teaching.checking.runner import run_tasks
from cgfs.teaching.material.contract import load_contract

from .test_integrity import small_task

CONTRACT = load_contract().contract
#: Every JSON value a child could send: huge integers, NaN and infinities, long strings, deep nesting.
JSON = st.recursive(
    st.none() | st.booleans() | st.integers(min_value=-(10**450), max_value=10**450)
    | st.floats(allow_nan=True, allow_infinity=True) | st.text(max_size=300),
    lambda inner: st.lists(inner, max_size=6) | st.dictionaries(st.text(max_size=8), inner, max_size=6),
    max_leaves=60,
)  # fmt: skip
TASKS = [replace(small_task(), function=f, target=f) for f in CONTRACT.names] + [
    replace(small_task(), kind="render", function=None),
    replace(small_task(), kind="trace", function=None, pixel=(0, 0)),
]


@settings(max_examples=300, deadline=None)
@given(payload=JSON, which=st.integers(0, len(TASKS) - 1))
def test_any_json_answer_is_decoded_or_refused(payload, which):
    try:
        decode(TASKS[which], payload, CONTRACT)
    except AnswerError:
        pass


@pytest.mark.parametrize(
    "payload", [10**400, [10**400, 0, 0], [[0, 0, 0], [1, -(10**400), 0]], [0, 10**400], float("nan")]
)
def test_numbers_a_float_cannot_hold_are_malformed_answers(payload):
    task = small_task()  # reflect_ray: a vector
    for function in CONTRACT.names:
        with pytest.raises(AnswerError, match="malformed answer"):
            decode(replace(task, function=function, target=function), payload, CONTRACT)


def test_a_forged_400_digit_answer_fails_its_task_and_nothing_else():
    source = textwrap.dedent(f"""
        import os
        def reflect_ray(R, N):
            line = '{{"type": "answer", "id": "t", "value": [{10**400}, 0, 0], "output": ""}}\\n'
            os.write(int(os.environ["CGFS_REPLY_FD"]), line.encode())
            os._exit(0)
        """)
    run = run_tasks(source, [small_task()], task_seconds=5.0)
    answer = run.answers["t"]
    assert (answer.ok, answer.status) == (False, "error")
    assert answer.error == "malformed answer: a number too large for a float"
    assert json.dumps(answer.error)  # plain text


# ---- Call trees: read or refused, and every reader takes what is read ----

_VALUE = st.none() | st.booleans() | st.integers(-(10**30), 10**30) | st.floats() | st.text(max_size=20) | st.lists(
    st.floats(allow_nan=False) | st.integers(-5, 5), max_size=4) | st.fixed_dictionaries({"sphere": st.integers(-2, 5)})
_NAMES = st.sampled_from(["trace_ray", "closest_intersection", "compute_lighting", "intersect_ray_sphere",
                          "reflect_ray", "canvas_to_viewport", "render", "pixel", ""])  # fmt: skip


def _node(calls):
    fields = {"function": _NAMES, "args": st.dictionaries(st.text(max_size=4), _VALUE, max_size=3), "result": _VALUE,
              "calls": calls}  # fmt: skip
    return st.fixed_dictionaries(fields, optional={"error": st.text(max_size=10)})


TREES = st.recursive(_node(st.just([])), lambda inner: _node(st.lists(inner, max_size=3)), max_leaves=30)


def _pixel(calls: list) -> dict:
    return {"function": "pixel", "args": {"column": 0, "row": 0, "x": 0.0, "y": 0.0}, "result": [0, 0, 0],
            "calls": calls}  # fmt: skip


def _read_by_everyone(tree: dict) -> None:
    """What cgfs trace, its --json and its views do with a tree read back from a child."""
    from cgfs.teaching.material.contract import load_contract
    from cgfs.teaching.stepthrough.pixel_trace import explain, first_divergence

    scene, options = small_task().scene, small_task().options
    json.dumps(tree)
    divergence = first_divergence(tree, tree)
    explain(tree, scene, options, divergence, load_contract())


@settings(max_examples=200, deadline=None)
@given(tree=TREES)
def test_any_call_tree_is_read_or_refused_and_what_is_read_every_reader_takes(tree):
    from cgfs.teaching.checking.answers import validate_tree

    try:
        checked = validate_tree(_pixel([tree]), CONTRACT)
    except AnswerError:
        return
    _read_by_everyone(checked)


def test_a_call_tree_is_read_to_the_recorders_depth_and_refused_below_it():
    from cgfs.child.record import MAX_DEPTH
    from cgfs.teaching.checking.answers import validate_tree

    def chain(depth: int) -> dict:
        root = _pixel([])
        node = root
        for _ in range(depth):
            deeper = {"function": "trace_ray", "args": {"O": [0, 0, 0]}, "result": [0, 0, 0], "calls": []}
            node["calls"].append(deeper)
            node = deeper
        return root

    _read_by_everyone(validate_tree(chain(MAX_DEPTH), CONTRACT))
    for depth in (MAX_DEPTH + 1, 300, 5000):
        with pytest.raises(AnswerError, match=f"nested more than {MAX_DEPTH} deep"):
            validate_tree(chain(depth), CONTRACT)


def test_numbers_and_vectors_follow_one_rule_numpy_s_included():
    """A number is any real number and a vector any tuple, list or 1-d numpy array of its length (values.py)."""
    from decimal import Decimal
    from fractions import Fraction

    import numpy as np

    from cgfs.child.answers import AnswerError, encode_result
    from cgfs.child.record import plain
    from cgfs.scene import Scene

    scene = Scene(spheres=(), lights=())
    taken = [np.array([1.0, 2.0, 3.0]), [1, 2, 3], (np.float32(1), np.int64(2), Fraction(3)), np.arange(1.0, 4.0)]
    for vector in taken:
        assert encode_result("vector", vector, scene) == [1.0, 2.0, 3.0], vector
    assert encode_result("number", np.float64(0.5), scene) == 0.5 == encode_result("number", np.float32(0.5), scene)
    assert encode_result("roots", np.array([2.0, 1.0]), scene) == [2.0, 1.0]
    refused = [
        (np.array([[1.0], [2.0], [3.0]]), "numpy.ndarray"),
        (np.array([1.0, 2.0]), "length 2"),
        ((Decimal(1), 2.0, 3.0), "decimal.Decimal"),
        ((np.bool_(True), 2.0, 3.0), "numpy.bool"),
        ((True, 2.0, 3.0), "a bool"),
        ((complex(1, 0), 2.0, 3.0), "a complex"),
        ((float("nan"), 2.0, 3.0), "NaN"),
    ]
    for vector, words in refused:
        with pytest.raises(AnswerError, match=re.escape(words)):
            encode_result("vector", vector, scene)
    assert plain(np.array([0.0, 51.0, 0.0]), scene) == [0.0, 51.0, 0.0]  # the step-through records it as a vector
    assert plain(np.float32(0.25), scene) == 0.25 and plain(True, scene) is True
