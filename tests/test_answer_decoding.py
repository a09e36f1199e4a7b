"""Decoding a child's answers is total: any JSON value is a value or an AnswerError, never a crash."""

from __future__ import annotations

import json
import textwrap
from dataclasses import replace

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from cgfs.teaching.runner import run_tasks
from cgfs.teaching.tasks import AnswerError, decode
from cgfs.teaching.units import load_contract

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
