"""The checks on chapter 4: a mistake costs points in its own function only, broken code fails cleanly.

Right answers at full marks and each catalogued mistake named are every chapter's rules (``test_every_chapter.py``)."""

import pytest

from .teaching import CHAPTER4, CONTRACT, SHORT_TASK_SECONDS, check_text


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
