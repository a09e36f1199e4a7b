"""One Checker shared by a batch's workers: its trusted answers are the same as one thread's, each computed once."""

import sys
import threading
from concurrent.futures import ThreadPoolExecutor
from dataclasses import replace

import pytest

from cgfs.teaching.checking.answers import Task
from cgfs.teaching.checking.checker import Checker
from cgfs.teaching.checking.trusted import Computing, Memo

from .teaching import chapter


def _tasks() -> list[Task]:
    """Traced pixels (which rebind the listings while they record) mixed with the chapter's own probe calls."""
    checker = Checker(chapter())
    calls = [t for t in checker.tasks(chapter().exercises, integrated=False) if t.kind == "call"][:40]
    scene, options = calls[0].scene, calls[0].options
    traces = [Task(f"trace-{x}", "trace", scene, replace(options, width=16, height=16), pixel=(x, 8))
              for x in range(16)]  # fmt: skip
    mixed = []
    for k in range(max(len(calls), len(traces))):
        mixed += calls[k : k + 1] + traces[k : k + 1]
    return mixed


def test_trusted_answers_from_many_threads_equal_one_threads():
    tasks = _tasks()
    alone = Checker(chapter())
    expected = {t.id: alone.trusted.outcome("reference", alone.trusted.reference, t) for t in tasks}
    shared = Checker(chapter())
    calls = []
    computed = threading.Lock()
    seen: dict = {}

    def one(task):
        outcome = shared.trusted.outcome("reference", shared.trusted.reference, task)
        with computed:
            seen.setdefault(task.id, set()).add(id(outcome))
        return task.id, outcome

    interval = sys.getswitchinterval()
    sys.setswitchinterval(1e-6)  # threads change hands often, as on a loaded machine
    try:
        with ThreadPoolExecutor(8) as pool:
            for _ in range(3):
                calls += list(pool.map(one, tasks))
    finally:
        sys.setswitchinterval(interval)
    for task_id, outcome in calls:
        assert outcome == expected[task_id], task_id  # a traced tree holds no call of another thread's task
    assert all(len(ids) == 1 for ids in seen.values())  # each key computed once, the same object for all


def _asking(memo: Memo, key, compute) -> tuple[threading.Thread, list]:
    """A thread that asks ``memo`` for ``key``; its answer (or exception) lands in the list returned."""
    got: list = []

    def ask():
        try:
            got.append(memo.get(key, compute))
        except Exception as exc:  # the test looks at what came back
            got.append(exc)

    thread = threading.Thread(target=ask, daemon=True)
    thread.start()
    return thread, got


def test_a_ready_answer_is_read_while_another_key_is_computed_and_each_key_is_computed_once():
    memo = Memo(Computing())
    ready = memo.get("ready", lambda: object())
    entered, release = threading.Event(), threading.Event()
    computed = []

    def slow():
        computed.append("slow")
        entered.set()
        assert release.wait(30)
        return object()

    first, first_got = _asking(memo, "slow", slow)
    assert entered.wait(30)
    reader, read = _asking(memo, "ready", lambda: pytest.fail("a ready key is computed again"))
    reader.join(10)
    assert read and read[0] is ready  # read at once, not held up by "slow" being computed
    second, second_got = _asking(memo, "slow", slow)  # waits for the first thread's value, computes nothing
    release.set()
    for thread in (first, second):
        thread.join(30)
    assert computed == ["slow"]
    assert first_got[0] is second_got[0] is memo.get("slow", slow)


def test_a_computation_that_fails_reaches_every_waiter_and_leaves_the_key_to_compute_again():
    memo = Memo(Computing())
    entered, release = threading.Event(), threading.Event()

    def failing():
        entered.set()
        assert release.wait(30)
        raise ValueError("the reference failed")

    first, first_got = _asking(memo, "key", failing)
    assert entered.wait(30)
    second, second_got = _asking(memo, "key", lambda: pytest.fail("a waiter computed the key itself"))
    release.set()
    for thread in (first, second):
        thread.join(30)
    assert isinstance(first_got[0], ValueError) and second_got[0] is first_got[0]
    assert memo.get("key", lambda: 42) == 42  # not kept: the next ask computes it


def test_a_computation_that_asks_for_another_missing_key_is_refused_rather_than_deadlocking():
    computing = Computing()
    memo, other = Memo(computing), Memo(computing)
    with pytest.raises(RuntimeError, match="asked for another key"):
        memo.get("outer", lambda: memo.get("inner", lambda: 1))
    with pytest.raises(RuntimeError, match="asked for another key"):  # of another memo sharing the lock, too
        memo.get("outer", lambda: other.get("inner", lambda: 1))
    assert memo.get("inner", lambda: 1) == 1 and other.get("inner", lambda: 2) == 2  # nothing was left pending
