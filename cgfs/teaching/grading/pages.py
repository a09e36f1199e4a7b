"""The pages people read after grading: each student's feedback, and the class at a glance.

Both are built from :mod:`cgfs.report` (self-contained pages, every piece of
text escaped: a submission's name, its messages and its output are shown as
text, never as markup), after :func:`cgfs.safetext.visible` has written out
any control character.  The summary's charts are inline SVG drawn by
:mod:`cgfs.report` (no plotting library, no image files beside the page).
"""

from __future__ import annotations

from collections import Counter
from pathlib import Path
from urllib.parse import quote

from ... import report as html
from ...safetext import visible
from ..checking.report_views import image_name
from .lms_names import handed_in_name

#: Where ``DIR/summary.html`` finds each submission's folder (``grade.SUBMISSIONS``).
_SUBMISSIONS = "submissions"


def _text(value, limit: int | None = None) -> str:
    return visible(value, limit)


def write_feedback(path: Path, record, check_report, chapter) -> Path:
    """``feedback.html`` for one submission: the checks, the messages, the images, the mistakes."""
    parts = []
    subtitle = f"score {record.score:g} of {record.max_score:g} · status {record.status}"
    whom = record.student or record.submission
    title = f"Chapter {chapter.number} feedback: {_text(whom)}" + (
        f" ({_text(record.submission)})" if record.student else ""
    )
    if check_report is None:
        parts.append(html.section("Not graded", [html.paragraph(_text(record.reason))]))
        return html.write_page(path, html.page(title, parts, subtitle))
    if not check_report.loaded:
        return html.write_page(path, html.page(title, _not_loaded(record, check_report), subtitle))
    if record.reason:
        parts.append(html.paragraph(html.status(False, record.status), " ", _text(record.reason)))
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
    if check_report.own_helpers:
        notes = [html.paragraph(_text(h.line)) for h in check_report.own_helpers]
        parts.append(html.section("Your own functions from earlier chapters", notes))
    if check_report.mistakes:
        items = []
        for mistake_id in check_report.mistakes:
            m = chapter.mistake(mistake_id)
            items.append([html.code(m.id, wrap=False), m.title, m.symptom, m.hint])
        parts.append(
            html.section("Mistakes your answers match", [html.table(["id", "mistake", "in the image", "hint"], items)])
        )
    figures = [
        html.figure(
            Path("images") / image_name(r),
            f"{r.title}: yours | reference | difference (red: differs by more than one level)",
            page_dir=path.parent,
            embed=True,
        )
        for r in check_report.results
        if r.image is not None and (path.parent / "images" / image_name(r)).exists()
    ]
    whole = chapter.contract.integrated
    if check_report.integrated is not None and (path.parent / "images" / "whole-pipeline.png").exists():
        figures.insert(
            0,
            html.figure(
                Path("images") / "whole-pipeline.png",
                f"Your whole pipeline (all your functions together), {whole.scene} at {whole.size} x {whole.size}"
                + (f", recursion depth {whole.recursion_depth}" if whole.recursion_depth else "")
                + ": yours | reference | difference",
                page_dir=path.parent,
                embed=True,
            ),
        )
    if figures:
        parts.append(html.section("Images", [html.gallery(figures, columns=2)]))
    rows = []
    for r in check_report.results:
        words = html.paragraph(_text(r.message))
        if r.hint and not r.passed:
            words = words + html.note(r.hint_label.capitalize(), _text(r.hint))
        if r.output:
            words = words + html.note("What your code printed during this check:") + html.preformatted(r.output)
        rows.append([html.status(r.passed), _text(r.title), html.Cell(words), r.points, r.max_points])
    parts.append(html.section("Checks", [html.table(["", "check", "what happened", "points", "of"], rows)]))
    parts += _printed(check_report)
    parts.append(
        html.note(
            f"Your code ran in a separate process ({check_report.sandbox} sandbox). Each function was "
            "scored with the reference's versions of the others."
        )
    )
    return html.write_page(path, html.page(title, parts, subtitle))


def _not_loaded(record, check_report) -> list:
    """A file that did not load: the error once, at the top, then the points it missed by function."""
    graded = _text(handed_in_name(record.source, record.file) or "your file")
    maxima: dict[str, float] = {}
    for r in check_report.results:
        maxima[r.function] = maxima.get(r.function, 0.0) + r.max_points
    parts = [
        html.section(
            "Your file did not load",
            [
                html.paragraph("The file graded was ", html.code(graded), "."),
                html.paragraph(_text(record.reason)),
                html.note(
                    f"None of the {len(check_report.results)} checks could run, so each scores 0. Run the file "
                    "yourself (",
                    html.code(f"python {graded}"),
                    " or ",
                    html.code(f"cgfs check {graded}"),
                    ") to see the same error, fix it, and hand it in again.",
                ),
            ],
        ),
        html.section(
            "The points it missed",
            [
                html.table(
                    ["function", "points", "of"], [[html.code(f), 0.0, m] for f, m in maxima.items()], compact=True
                )
            ],
        ),
    ]
    return parts + _printed(check_report)


def _printed(check_report) -> list:
    if not check_report.output.strip():
        return []
    return [
        html.section(
            "What your program printed",
            [html.note("Shown for your information; it does not count."), html.code(_text(check_report.output, 4000))],
        )
    ]


def write_summary(out: Path, records: list, functions: list[str], chapter, duplicates=None, missing: int = 0,
                  conflicts=None) -> Path:  # fmt: skip
    """``summary.html``: score histogram, mean per function, most common mistakes, a row linking each feedback.

    ``duplicates`` (key -> the key of the same student's counted hand-in)
    are listed but left out of the figures; ``missing`` submissions were
    not graded (the batch was stopped).
    """
    out = Path(out)
    duplicates, conflicts = duplicates or {}, conflicts or {}
    counted = [r for r in records if r.submission not in duplicates]
    parts = []
    if missing:
        parts.append(
            html.paragraph(
                html.status(False, "stopped"),
                f" The batch was stopped before {missing} submissions were graded; "
                "run the same command again to grade them.",
            )
        )
    if counted:
        statuses = Counter(r.status for r in counted)
        scores = [r.score for r in counted]
        top = max(r.max_score for r in counted)
        parts.append(
            html.paragraph(
                f"{len(counted)} submissions; mean score ",
                html.number(sum(scores) / len(scores)),
                f" of {top:g}; ",
                ", ".join(f"{n} {s}" for s, n in sorted(statuses.items())),
                f"; {len(duplicates)} earlier hand-ins of the same students not counted" if duplicates else "",
                f"; {len(conflicts)} with an identity to check (see their rows)" if conflicts else "",
            )
        )
        parts += _figures(counted, functions, chapter)
        mistakes = Counter(m for r in counted for m in r.mistakes).most_common(10)
        if mistakes:
            parts.append(
                html.section(
                    "Most common mistakes",
                    [
                        html.table(
                            ["mistake", "submissions", "what it is"],
                            [[html.code(m, wrap=False), n, chapter.mistake(m).title] for m, n in mistakes],
                        )
                    ],
                )
            )
    if records:
        parts.append(html.section("Submissions", [_submissions_table(records, functions, duplicates, conflicts)]))
    else:
        parts.append(html.paragraph("No submissions were graded."))
    sandbox = next((r.sandbox for r in records if r.sandbox), "none")
    held = next((r.confinement for r in records if r.confinement), "")
    return html.write_page(
        out / "summary.html",
        html.page(f"Chapter {chapter.number} ({chapter.title}): the class at a glance", parts,
                  f"student code ran in the {sandbox} sandbox" + (f": {held}" if held else "")),  # fmt: skip
    )


def _figures(records: list, functions: list[str], chapter) -> list:
    """The class at a glance: the scores, each function's mean share of points, the most common mistakes."""
    scores = [r.score for r in records]
    top = max(r.max_score for r in records)
    figures = [
        html.histogram(scores, 0.0, top or 1.0, min(20, max(5, int(top) or 5)),
                       "Scores: how many submissions got each score", "score"),  # fmt: skip
    ]
    means = [sum(r.points.get(f, 0.0) for r in records) / len(records) for f in functions]
    maxima = [_max_points(chapter, f) for f in functions]
    shares = [m / x if x else 0.0 for m, x in zip(means, maxima)]
    figures.append(
        html.bar_chart(functions, shares, "Mean share of each function's points earned", "mean share of points",
                       top=1.0, percent=True, color="#1e7b34")  # fmt: skip
    )
    mistakes = Counter(m for r in records for m in r.mistakes).most_common(10)
    if mistakes:
        figures.append(
            html.bar_chart([m for m, _ in mistakes], [n for _, n in mistakes],
                           "The most common mistakes: how many submissions make each", "submissions",
                           horizontal=True, color="#b3261e")  # fmt: skip
        )
    return [html.section("The class at a glance", [html.gallery(figures, columns=2)])]


def _submissions_table(records: list, functions: list[str], duplicates: dict, conflicts: dict) -> html.Markup:
    """One row per submission, narrow enough for a 1366-pixel screen.

    The key (which may wrap anywhere) with the hand-in's name and the student
    under it; the reason under the status of a row that is not simply graded.
    """
    rows = []
    for r in records:
        href = f"{_SUBMISSIONS}/{quote(r.submission, safe='')}/feedback.html"
        who = html.link(html.code(_text(r.submission)), href)
        if r.source and r.source != r.submission:
            who = who + html.note("handed in as ", html.code(_text(r.source)))
        if r.student or r.student_id:
            who = who + html.note(_text(r.student) + (f" ({_text(r.student_id)})" if r.student_id else ""))
        state = html.status(r.status == "graded", r.status)
        if r.submission in duplicates:
            state = state + html.note("not counted: a later hand-in is ", html.code(_text(duplicates[r.submission])))
        if r.submission in conflicts:
            state = state + html.note("identity: " + _text(conflicts[r.submission], 300))
        if r.reason:
            state = state + html.note(_text(r.reason, 300))
        rows.append(
            [
                html.Cell(who),
                html.Cell(html.Markup(f"{html.number(r.score)}&nbsp;/&nbsp;{html.number(r.max_score)}"), numeric=True),
                html.Cell(state),
                *(r.points.get(f, 0.0) for f in functions),
                html.Markup(" ".join(html.code(m, wrap=False) for m in r.mistakes)),
            ]
        )
    header = ["submission", "score", "status", *(_breakable(f) for f in functions), "mistakes"]
    return html.table(header, rows, compact=True)


def _breakable(name: str) -> html.Markup:
    """A function name that may wrap after its underscores, and nowhere else (a narrow column heading)."""
    return html.Markup("_<wbr>".join(html.escape(part) for part in name.split("_")))


def _max_points(chapter, function: str) -> float:
    return sum(c.points for e in chapter.exercises for c in e.checks if c.function == function)
