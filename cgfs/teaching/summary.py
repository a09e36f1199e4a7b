"""The pages people read after grading: each student's feedback, and the class at a glance.

Both are built from :mod:`cgfs.report` (self-contained pages, every piece of
text escaped: a submission's name, its messages and its output are shown as
text, never as markup).
"""

from __future__ import annotations

from collections import Counter
from pathlib import Path

from .. import report as html
from .views import image_name


def write_feedback(path: Path, record, check_report, chapter) -> Path:
    """``feedback.html`` for one submission: the checks, the messages, the images, the mistakes."""
    parts = []
    subtitle = f"score {record.score:g} of {record.max_score:g} · status {record.status}"
    if check_report is None:
        parts.append(html.section("Not graded", [html.paragraph(record.reason)]))
        return html.write_page(path, html.page(f"Chapter 4 feedback: {record.submission}", parts, subtitle))
    points = check_report.points_by_function()
    maxima: dict[str, float] = {}
    for r in check_report.results:
        maxima[r.function] = maxima.get(r.function, 0.0) + r.max_points
    parts.append(
        html.section(
            "By function",
            [
                html.table(
                    ["function", "points", "of"],
                    [[html.code(f), points.get(f, 0.0), m] for f, m in maxima.items()],
                    compact=True,
                )
            ],
        )
    )
    if check_report.mistakes:
        items = []
        for mistake_id in check_report.mistakes:
            m = chapter.mistake(mistake_id)
            items.append([html.code(m.id), m.title, m.symptom, m.hint])
        parts.append(
            html.section("Mistakes your answers match", [html.table(["id", "mistake", "in the image", "hint"], items)])
        )
    figures = [
        html.figure(
            Path("images") / image_name(r),
            f"{r.title}: yours | reference | difference (red: differs by more than one level)",
            page_dir=path.parent,
        )
        for r in check_report.results
        if r.image is not None and (path.parent / "images" / image_name(r)).exists()
    ]
    if check_report.integrated is not None and (path.parent / "images" / "whole-pipeline.png").exists():
        figures.insert(
            0,
            html.figure(
                Path("images") / "whole-pipeline.png",
                "Your whole pipeline (all your functions together), the reflections demo at "
                "recursion depth 3: yours | reference | difference",
                page_dir=path.parent,
            ),
        )
    if figures:
        parts.append(html.section("Images", [html.gallery(figures, columns=2)]))
    rows = []
    for r in check_report.results:
        words = html.paragraph(r.message)
        if r.hint and not r.passed:
            words = words + html.note("Hint: ", r.hint)
        if r.output:
            words = words + html.note("What your code printed during this check:") + html.preformatted(r.output)
        rows.append([html.status(r.passed), r.title, html.Cell(words), r.points, r.max_points])
    parts.append(html.section("Checks", [html.table(["", "check", "what happened", "points", "of"], rows)]))
    if check_report.output.strip():
        parts.append(
            html.section(
                "What your program printed",
                [html.note("Shown for your information; it does not count."), html.code(check_report.output[:4000])],
            )
        )
    parts.append(
        html.note(
            f"Your code ran in a separate process ({check_report.sandbox} sandbox). Each function was "
            "scored with the reference's versions of the others."
        )
    )
    return html.write_page(path, html.page(f"Chapter 4 feedback: {record.submission}", parts, subtitle))


def write_summary(out: Path, records: list, functions: list[str], chapter) -> Path:
    """``summary.html``: score histogram, mean per function, most common mistakes, a link to each feedback."""
    out = Path(out)
    parts = []
    if records:
        statuses = Counter(r.status for r in records)
        scores = [r.score for r in records]
        top = max(r.max_score for r in records)
        parts.append(
            html.paragraph(
                f"{len(records)} submissions; mean score ",
                html.number(sum(scores) / len(scores)),
                f" of {top:g}; ",
                ", ".join(f"{n} {s}" for s, n in sorted(statuses.items())),
            )
        )
        html.plot(out / "scores.png", lambda fig: _histogram(fig, scores, top))
        figures = [html.figure("scores.png", "Scores: how many submissions got each score", pixelated=False)]
        means = [sum(r.points.get(f, 0.0) for r in records) / len(records) for f in functions]
        maxima = [_max_points(chapter, f) for f in functions]
        html.plot(
            out / "functions.png",
            lambda fig: _bars(
                fig, functions, [m / x if x else 0 for m, x in zip(means, maxima)], "mean share of points"
            ),
        )
        figures.append(html.figure("functions.png", "Mean share of each function's points earned", pixelated=False))
        mistakes = Counter(m for r in records for m in r.mistakes).most_common(10)
        if mistakes:
            html.plot(
                out / "mistakes.png",
                lambda fig: _bars(
                    fig, [m for m, _ in mistakes], [n for _, n in mistakes], "submissions", horizontal=True
                ),
            )
            figures.append(
                html.figure("mistakes.png", "The most common mistakes: how many submissions make each", pixelated=False)
            )
        parts.append(html.section("The class at a glance", [html.gallery(figures, columns=2)]))
        if mistakes:
            parts.append(
                html.section(
                    "Most common mistakes",
                    [
                        html.table(
                            ["mistake", "submissions", "what it is"],
                            [[html.code(m), n, chapter.mistake(m).title] for m, n in mistakes],
                        )
                    ],
                )
            )
        rows = [
            [
                html.Markup(f'<a href="{html.escape(r.submission)}/feedback.html">{html.escape(r.submission)}</a>'),
                r.score,
                r.max_score,
                html.status(r.status == "graded", r.status),
                *(r.points.get(f, 0.0) for f in functions),
                "; ".join(r.mistakes),
            ]
            for r in records
        ]
        parts.append(
            html.section(
                "Submissions",
                [html.table(["submission", "score", "of", "status", *functions, "mistakes"], rows, compact=True)],
            )
        )
    else:
        parts.append(html.paragraph("No submissions were graded."))
    sandbox = next((r.sandbox for r in records if r.sandbox), "none")
    return html.write_page(
        out / "summary.html",
        html.page("Chapter 4: the class at a glance", parts, f"student code ran in the {sandbox} sandbox"),
    )


def _max_points(chapter, function: str) -> float:
    return sum(c.points for e in chapter.exercises for c in e.checks if c.function == function)


def _histogram(fig, scores, top):
    ax = fig.add_subplot()
    ax.hist(scores, bins=min(20, max(5, int(top) or 5)), range=(0, top or 1), color="#24508f")
    ax.set_xlabel("score")
    ax.set_ylabel("submissions")


def _bars(fig, labels, values, axis_label, horizontal=False):
    ax = fig.add_subplot()
    if horizontal:
        ax.barh(labels[::-1], values[::-1], color="#b3261e")
        ax.set_xlabel(axis_label)
    else:
        ax.bar(labels, values, color="#1e7b34")
        ax.set_ylabel(axis_label)
        ax.set_ylim(0, 1)
        ax.tick_params(axis="x", labelrotation=20)
