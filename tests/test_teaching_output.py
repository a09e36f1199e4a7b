"""What a submission prints is shown under the check it came from: `cgfs check`, --json, feedback.html, trace.

The child reports each task's output in ``Answer.output`` (bounded and made visible there); these tests
give :meth:`Checker.judge` answers that carry output and read every place it is shown.
"""

import json

from cgfs.teaching.checking.answers import Answer, decode, encode, evaluate
from cgfs.teaching.checking.report_views import OUTPUT_LINES, dumps, report_lines
from cgfs.teaching.checking.runner import RunResult
from cgfs.teaching.grading.batch import Record
from cgfs.teaching.grading.pages import write_feedback
from cgfs.teaching.material.student_file import reference_listings
from cgfs.teaching.stepthrough.pixel_trace import trace
from cgfs.teaching.stepthrough.ray_pictures import trace_html

from .teaching import CONTRACT, chapter, checker

C = chapter().contract.contract

SPECULAR = "4.3/compute_lighting/specular#0"


def _judged(printed: dict[str, str], *exercises: str):
    """The report of a run whose answers are the reference's, task ``id`` having printed ``printed[id]``."""
    chosen = chapter().select(list(exercises))
    tasks = checker().tasks(chosen, integrated=False)
    reference = reference_listings()
    answers = {
        t.id: Answer(True, decode(t, encode(t, evaluate(reference, t, C), C), C), output=printed.get(t.id, ""))
        for t in tasks
    }
    run = RunResult(answers, defined={f: (f,) for f in CONTRACT}, sandbox="none")
    return checker().judge(run, chosen, name="noisy.py", tasks=tasks)


def test_output_is_shown_under_the_check_it_came_from_and_nowhere_else():
    report = _judged({SPECULAR: "R = (1, 2, 3)\n\x1b[2Jcleared?\n"}, "4.3")
    assert report.passed
    specular = next(r for r in report.results if r.name == "specular")
    assert specular.output == "R = (1, 2, 3)\n\\x1b[2Jcleared?\n"
    assert all(r.output == "" for r in report.results if r is not specular)
    lines = report_lines(report)
    at = lines.index(f"\u2713 {specular.title}  (1/1)")
    assert lines[at + 1 : at + 3] == ["    your code printed:", "      R = (1, 2, 3)\n      \\x1b[2Jcleared?"]
    assert "\x1b" not in "\n".join(lines)
    checks = json.loads(dumps(report.as_dict()))["checks"]
    assert [c["output"] for c in checks if c["check"] == "specular"] == [specular.output]


def test_a_flood_of_output_is_bounded_in_every_view(tmp_path):
    flood = "".join(f"line {k}\n" for k in range(20_000))  # about 200 KB
    report = _judged({SPECULAR: flood}, "4.3")
    specular = next(r for r in report.results if r.name == "specular")
    assert specular.passed and report.score == report.max_score
    assert len(specular.output) < 4100 and "more characters]" in specular.output
    text = "\n".join(report_lines(report)).split("\n")
    shown = [line for line in text if line.startswith("      line ")]
    assert len(shown) == OUTPUT_LINES and any("more lines]" in line for line in text)
    record = Record("noisy", "key", "graded", report.score, report.max_score)
    page = write_feedback(tmp_path / "feedback.html", record, report, chapter()).read_text()
    assert "What your code printed during this check" in page and "line 0\n" in page
    assert "line 19999" not in page


def test_feedback_shows_output_as_text_not_markup(tmp_path):
    report = _judged({SPECULAR: "<script>alert(1)</script>\n"}, "4.3")
    record = Record("noisy", "key", "graded", report.score, report.max_score)
    page = write_feedback(tmp_path / "feedback.html", record, report, chapter()).read_text()
    assert "&lt;script&gt;alert(1)&lt;/script&gt;" in page and "<script>alert" not in page


def test_a_traced_submission_s_output_is_part_of_the_trace():
    import cgfs
    from cgfs.chapters import scenes_dir

    scene = cgfs.load_scene(scenes_dir() / "official-shadows-demo.toml")
    step = trace(scene, 10, 40, cgfs.resolve_options(scene, width=64, height=64), listings=reference_listings())
    step.submission_output = "hello from trace_ray\\x1b[0m"
    assert step.as_dict()["submission_output"] == "hello from trace_ray\\x1b[0m"
    assert "hello from trace_ray" in trace_html(step)


def test_the_notebook_views_escape_what_the_submission_controls():
    from cgfs.teaching.checking.report_views import report_html

    report = _judged({SPECULAR: "<b>bold?</b>\n"}, "4.3")
    page = report_html(report)
    assert "&lt;b&gt;bold?&lt;/b&gt;" in page and "<b>bold?" not in page
