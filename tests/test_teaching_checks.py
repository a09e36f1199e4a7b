"""The checks on chapter 4: a mistake costs points in its own function only, broken code fails cleanly.

Right answers at full marks and each catalogued mistake named are every chapter's rules (``test_every_chapter.py``)."""

import re

import pytest

from .teaching import CHAPTER4, CONTRACT, SHORT_TASK_SECONDS, chapter, check_text


def test_a_mistake_in_one_function_does_not_fail_another():
    source = (CHAPTER4 / "right_book_style.py").read_text()
    wrong = source.replace(
        "closest_intersection(P, L, options.shadow_epsilon, t_max,", "closest_intersection(P, L, 0, t_max,"
    )
    assert wrong != source
    report = check_text(wrong)
    failed = {r.function for r in report.results if not r.passed}
    assert failed == {"compute_lighting"}
    assert report.mistakes == ["cl-shadow-t-min-zero"]
    acne = next(r for r in report.results if r.name == "no shadow acne")
    assert "shadow acne" in acne.hint and "options.shadow_epsilon" in acne.hint
    assert "expected" in acne.message and "got" in acne.message and "pixel" in acne.message


def test_functions_not_written_are_failed_and_not_implemented():
    report = check_text((CHAPTER4 / "partial_lighting_only.py").read_text())
    by_function = {}
    for r in report.results:
        by_function.setdefault(r.function, set()).add((r.passed, r.not_implemented))
    assert by_function["compute_lighting"] == {(True, False)}
    for name in set(CONTRACT) - {"compute_lighting"}:
        assert by_function[name] == {(False, True)}, name
    assert all("not implemented" in r.message for r in report.results if r.not_implemented)


BROKEN = {
    "an infinite loop": ("def reflect_ray(R, N):\n    while True:\n        pass\n", "did not finish"),
    "an exception": ("def reflect_ray(R, N):\n    return R[5]\n", "IndexError at line 2"),
    "sys.exit": ("import sys\ndef reflect_ray(R, N):\n    sys.exit(0)\n", "sys.exit(0)"),
    "os._exit": ("import os\ndef reflect_ray(R, N):\n    os._exit(0)\n", "ended the process"),
    "NaN": ("def reflect_ray(R, N):\n    return (float('nan'), 0.0, 0.0)\n", "NaN"),
    "None": ("def reflect_ray(R, N):\n    return None\n", "returned None"),
    "a wrong length": ("def reflect_ray(R, N):\n    return (1.0, 2.0)\n", "length 2"),
    "a Decimal": (
        "from decimal import Decimal\ndef reflect_ray(R, N):\n    return tuple(Decimal(c) for c in R)\n",
        "decimal.Decimal",
    ),
    "a string": ("def reflect_ray(R, N):\n    return 'up'\n", "a str"),
    "exit at load": ("import sys\nsys.exit(0)\n", "does not load"),
    "a syntax error": ("def reflect_ray(R, N)\n    return R\n", "does not load"),
}


@pytest.mark.parametrize("case", sorted(BROKEN), ids=str)
def test_broken_code_gives_a_failed_check_with_a_clear_message(case):
    source, words = BROKEN[case]
    # The loop needs only a task that never ends: each of its two tasks is stopped after 0.5 s, not 5 s.
    report = check_text(source, "reflect-ray", task_seconds=SHORT_TASK_SECONDS if "loop" in case else None)
    formula = next(r for r in report.results if r.name == "the formula")
    assert not formula.passed
    assert words in formula.message
    assert "Traceback" not in formula.message


def test_a_hung_function_costs_its_own_check_only():
    source = (CHAPTER4 / "right_book_style.py").read_text() + (
        "\n\ndef reflect_ray(R, N):\n    import os\n    if R == (0.0, 0.0, 2.0):\n        os._exit(1)\n"
        "    return subtract(scale(2 * dot(N, R), N), R)\n"
    )
    report = check_text(source, "reflect-ray", "4.3")
    lighting = [r for r in report.results if r.function == "compute_lighting"]
    assert lighting and all(r.passed for r in lighting)
    formula = next(r for r in report.results if r.name == "the formula")
    assert not formula.passed and "ended the process" in formula.message


def test_the_json_form_has_the_documented_keys():
    report = check_text((CHAPTER4 / "partial_lighting_only.py").read_text(), "4.3")
    data = report.as_dict()
    assert {"submission", "passed", "checks"} <= set(data)
    for check in data["checks"]:
        assert {"name", "function", "listing", "passed", "message", "hint", "points", "max_points"} <= set(check)
        assert check["listing"] == "4.3"


def test_after_an_endless_loop_no_message_points_at_a_check_that_did_not_run():
    """Two tasks that never end stop the function's child for good; its other checks are not run, so no
    "start there" may send the student to one of them."""
    source = "def intersect_ray_sphere(O, D, sphere):\n    while True:\n        pass\n"
    report = check_text(source, "4.1", task_seconds=SHORT_TASK_SECONDS)
    own = [r for r in report.results if r.function == "intersect_ray_sphere"]
    not_run = {r.title for r in own if "not run" in r.message}
    assert not_run and len(not_run) < len(own)  # some checks ran (and did not finish), the rest did not run
    for r in own:
        named = re.search(r"in the check '([^']+)': start there", r.hint)
        assert named is None or named.group(1) not in not_run, (r.title, r.hint)


def test_a_crash_in_a_call_at_the_top_level_names_the_function_s_line_and_the_call_s():
    source = "def reflect_ray(R, N):\n    return R[5]\n\n\nprint(reflect_ray((1.0, 2.0, 3.0), (0.0, 1.0, 0.0)))\n"
    report = check_text(source, "reflect-ray", file="mine.py")
    assert not report.loaded
    assert "mine.py, line 2 (in reflect_ray, called at line 5): raises IndexError while it is loaded" in (
        report.load_error
    )
    assert {r.message for r in report.results} == {"not run: the file does not load"}  # said once, not per check
    assert all(r.hint == "" for r in report.results)
    data = report.as_dict()
    assert data["loaded"] is False and data["load_error"] == report.load_error  # --json says why, once


def test_hint_introduces_only_a_hint_and_what_a_check_looks_at_is_said_as_such():
    from cgfs.teaching.checking.report_views import report_lines

    odd = "def reflect_ray(R, N):\n    return (R[1], R[0], R[2])\n"  # outside the catalogue: nothing to hint
    lines = report_lines(check_text(odd, "reflect-ray"))
    assert any(line.startswith("    What this checks: ") for line in lines)
    assert not any(line.startswith("    hint: What this checks") for line in lines)
    mistake = chapter().mistakes_of("reflect_ray")[0]
    named = report_lines(check_text(mistake.submission_text(), "reflect-ray"))
    assert any(line == f"    hint: {mistake.hint}" for line in named), named
