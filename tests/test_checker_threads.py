"""One Checker shared by a batch's workers: its trusted answers are the same as one thread's, each computed once."""

import sys
import threading
from concurrent.futures import ThreadPoolExecutor
from dataclasses import replace

from cgfs.teaching.checking.answers import Task
from cgfs.teaching.checking.checker import Checker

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
    expected = {t.id: alone._outcome("reference", alone._reference, t) for t in tasks}
    shared = Checker(chapter())
    calls = []
    computed = threading.Lock()
    seen: dict = {}

    def one(task):
        outcome = shared._outcome("reference", shared._reference, task)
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
