"""The pages people read after grading: each student's feedback, and the class at a glance.

Both are built from :mod:`cgfs.report` (self-contained pages, every piece of
text escaped: a submission's name, its messages and its output are shown as
text, never as markup), after :func:`cgfs.safetext.visible` has written out
any control character.  The summary's charts are inline SVG drawn by
:mod:`cgfs.report` (no plotting library, no image files beside the page).
"""

from __future__ import annotations

import csv
import importlib
import inspect
import io
import shutil
from collections import Counter
from pathlib import Path
from urllib.parse import quote

from ... import report as html
from ...files import write_atomically
from ...safetext import csv_cell, visible
from ...words import plural
from ..checking.report_views import image_name
from .lms_names import handed_in_name
from .similarity import THRESHOLD, similar_pairs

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
                    ["function", "points", "of", "stopped"],
                    [[html.code(f), points.get(f, 0.0), m, _stopped(check_report.troubles.get(f))]
                     for f, m in maxima.items()],
                    compact=True,
                )
            ],
        )
    )
    if (path.parent / "step-through.html").is_file():
        parts.append(html.paragraph(html.link("Step through your images and the calls behind their pixels",
                                               "step-through.html"),
                                    " (one page: click a pixel where your image differs, then step through the "
                                    "calls beside the book's)."))  # fmt: skip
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


def _stopped(trouble: str | None) -> str:
    """What stopped some of a function's tasks, in words for its row; "" where nothing did."""
    return {"timeout": "ran out of time", "memory": "ran out of memory", "crash": "its process crashed"}.get(
        trouble or "", ""
    )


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
                    f"None of the {plural(len(check_report.results), 'check')} could run, so each scores 0. Run the "
                    "file "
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


#: The share of the points below which a counted hand-in is on the summary's "needs help" list.
HELP_BELOW = 0.5


def needs_help(record, help_below: float = HELP_BELOW) -> str:
    """Why a counted hand-in's student needs help, in a few words; "" where they do not."""
    if record.status == "grader-error":
        return "the grader lost some of its checks: run the command again"
    if record.status == "rejected":
        return "nothing gradable was handed in"
    if record.status == "error":
        return "the file does not load"
    if record.status in ("timeout", "memory"):
        return f"its process ran out of {'time' if record.status == 'timeout' else 'memory'}"
    if record.max_score and record.score < help_below * record.max_score:
        return f"below {help_below:.0%} of the points"
    return ""


#: The file of similar pairs, and the folder of their side-by-side pages.
SIMILAR_CSV = "similar.csv"
SIMILAR_PAGES = "similar"


def write_similar(out: Path, submissions: list, chapter) -> list:
    """``OUT/similar.csv`` and a side-by-side page per pair (:mod:`.similarity`); returns the pairs.

    The starter and the chapter's listings are everyone's code and count for no one.
    """
    graded = [s for s in submissions if s.code is not None]
    shared = [inspect.getsource(importlib.import_module(m)) for m in chapter.contract.listings]
    starter = chapter.folder / "exercises" / "starter.py"
    if starter.is_file():
        shared.append(starter.read_text(encoding="utf-8"))
    who = {s.key: s.identity.student_id or s.identity.student for s in graded}
    pairs = similar_pairs([(s.key, who[s.key], s.code) for s in graded], shared)
    folder = Path(out) / SIMILAR_PAGES
    if folder.is_dir() and not folder.is_symlink():
        shutil.rmtree(folder)
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    writer.writerow(["a", "b", "similarity", "reason", "page"])
    code = {s.key: s.code for s in graded}
    for n, pair in enumerate(pairs, start=1):
        page = f"{SIMILAR_PAGES}/pair-{n:03d}.html"
        folder.mkdir(mode=0o700, exist_ok=True)
        _side_by_side(Path(out) / page, pair, code[pair.a], code[pair.b])
        writer.writerow([csv_cell(pair.a), csv_cell(pair.b), f"{pair.similarity:g}", pair.reason, page])
    write_atomically(Path(out) / SIMILAR_CSV, ("\ufeff" + buffer.getvalue()).encode())
    return [(pair, f"{SIMILAR_PAGES}/pair-{n:03d}.html") for n, pair in enumerate(pairs, start=1)]


def _side_by_side(path: Path, pair, a: str, b: str) -> Path:
    """The two files side by side, the lines their shared fingerprints cover marked."""

    def column(key, text, covered):
        marked = {line for first, last in covered for line in range(first, last + 1)}
        lines = text.splitlines() or [""]
        rows = [html.Markup(f'<span class="{"shared" if k in marked else "own"}">')
                + html.Markup(html.escape(f"{k:4d}  " + visible(line, 400, newlines=False)))
                + html.Markup("</span>") for k, line in enumerate(lines, start=1)]  # fmt: skip
        return html.section(_text(key), [html.Markup('<pre class="code">') + html.Markup("\n".join(rows))
                                         + html.Markup("</pre>")], level=3)  # fmt: skip

    everything = not pair.lines_a  # identical files: every line is shared
    parts = [
        html.paragraph(f"similarity {pair.similarity:g}: {pair.reason}. Highlighted: the lines the shared "
                       "fingerprints cover (the starter's and the listings' code is left out of the match)."),
        html.Markup('<div class="pair">')
        + column(pair.a, a, [(1, len(a.splitlines()))] if everything else pair.lines_a)
        + column(pair.b, b, [(1, len(b.splitlines()))] if everything else pair.lines_b)
        + html.Markup("</div>"),
    ]
    style = html.Markup('<style>.pair{display:grid;grid-template-columns:repeat(auto-fit,minmax(420px,1fr));'
                        'gap:16px}pre.code{font-size:.8rem;overflow-x:auto}span.shared{background:#ffe08a}</style>')
    return html.write_page(path, html.page(f"Similar hand-ins: {_text(pair.a)} and {_text(pair.b)}",
                                           [style, *parts]))  # fmt: skip


def write_summary(out: Path, records: list, functions: list[str], chapter, duplicates=None, missing: int = 0,
                  conflicts=None, help_below: float = HELP_BELOW, similar=None) -> Path:  # fmt: skip
    """``summary.html``: who needs help, score histogram, mean per function, most common mistakes, and a table
    of every hand-in (sorting and filtering in the page) linking each feedback.

    ``duplicates`` (key -> the key of the same student's counted hand-in)
    are listed but left out of the figures; ``missing`` submissions were
    not graded (the batch was stopped).
    """
    out = Path(out)
    duplicates, conflicts = duplicates or {}, conflicts or {}
    counted = [r for r in records if r.submission not in duplicates]
    parts = []
    helped = [(r, needs_help(r, help_below)) for r in counted]
    helped = [(r, why) for r, why in helped if why]
    if missing:
        parts.append(
            html.paragraph(
                html.status(False, "stopped"),
                f" The batch was stopped before {plural(missing, 'submission')} {'was' if missing == 1 else 'were'} "
                "graded; "
                "run the same command again to grade them.",
            )
        )
    if counted:
        statuses = Counter(r.status for r in counted)
        scores = [r.score for r in counted]
        top = max(r.max_score for r in counted)
        parts.append(
            html.paragraph(
                f"{plural(len(counted), 'submission')}; mean score ",
                html.number(sum(scores) / len(scores)),
                f" of {top:g}; ",
                ", ".join(f"{n} {s}" for s, n in sorted(statuses.items())),
                f"; {len(duplicates)} earlier hand-ins of the same students not counted" if duplicates else "",
                f"; {len(conflicts)} with an identity to check (see their rows)" if conflicts else "",
            )
        )
        parts.append(_needs_help_section(helped, help_below))
        parts.append(_similar_section(similar or []))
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
        table = _submissions_table(records, functions, duplicates, conflicts, {r.submission for r, _ in helped})
        parts.append(html.section("Submissions", [table]))
    else:
        parts.append(html.paragraph("No submissions were graded."))
    sandbox = next((r.sandbox for r in records if r.sandbox), "none")
    held = next((r.confinement for r in records if r.confinement), "")
    return html.write_page(
        out / "summary.html",
        html.page(f"Chapter {chapter.number} ({chapter.title}): the class at a glance", parts,
                  f"student code ran in the {sandbox} sandbox" + (f": {held}" if held else ""),
                  script=html.SORTING_SCRIPT),  # fmt: skip
    )


def _similar_section(similar: list) -> html.Markup:
    """The pairs of hand-ins that share their code (similar.csv), each linking its side-by-side page."""
    if not similar:
        return html.section("Similar hand-ins", [html.paragraph(
            "None: no two students' hand-ins share their code beyond the starter and the listings.")])
    rows = [[html.link(_text(pair.a), page), html.link(_text(pair.b), page), pair.similarity, _text(pair.reason)]
            for pair, page in similar]  # fmt: skip
    return html.section("Similar hand-ins", [
        html.paragraph(f"{plural(len(similar), 'pair')} of hand-ins share their code (a similarity from 0 to 1; "
                       f"pairs from {THRESHOLD:g} are listed, and identical files always): look before you decide."),
        html.table(["hand-in", "and", "similarity", "why"], rows, compact=True),
    ])  # fmt: skip


def _needs_help_section(helped: list, help_below: float) -> html.Markup:
    """The students to look at first: below ``help_below`` of the points, or whose hand-in could not be graded."""
    if not helped:
        return html.section("Needs help", [html.paragraph(
            f"No one: every counted hand-in was graded and earned at least {help_below:.0%} of the points.")])
    rows = []
    for r, why in sorted(helped, key=lambda item: (item[0].score, item[0].submission)):
        href = f"{_SUBMISSIONS}/{quote(r.submission, safe='')}/feedback.html"
        who = html.link(_text(r.student or r.submission), href)
        rows.append([html.Cell(who), html.Cell(html.Markup(f"{html.number(r.score)}&nbsp;/&nbsp;"
                                                           f"{html.number(r.max_score)}"), numeric=True),
                     _text(why), _text(r.reason, 200)])  # fmt: skip
    count = plural(len(helped), "student")
    return html.section("Needs help", [
        html.paragraph(f"{count}: below {help_below:.0%} of the points, or a hand-in that could not be graded "
                       "as it is (lowest score first)."),
        html.table(["student", "score", "why", "reason"], rows, compact=True),
    ])  # fmt: skip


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


def _submissions_table(records: list, functions: list[str], duplicates: dict, conflicts: dict,
                       helped: set) -> html.Markup:  # fmt: skip
    """One row per submission, narrow enough for a 1366-pixel screen; its columns sort and its rows filter.

    The key (which may wrap anywhere) with the hand-in's name and the student
    under it; the reason under the status of a row that is not simply graded;
    a function's points with what stopped its tasks (timeout, memory).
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
        if r.late:
            state = state + html.note("late")
        troubles = getattr(r, "troubles", {}) or {}
        points = [html.Cell(html.number(r.points.get(f, 0.0)) + (html.note(troubles[f]) if f in troubles else ""),
                            numeric=True) for f in functions]  # fmt: skip
        rows.append(
            (
                [
                    html.Cell(who),
                    r.score,
                    html.Cell(state),
                    *points,
                    html.Markup(" ".join(html.code(m, wrap=False) for m in r.mistakes)),
                ],
                {"help": "1" if r.submission in helped else "0"},
            )
        )
    header = ["submission", "score", "status", *(_breakable(f) for f in functions), "mistakes"]
    return html.sortable_table(header, rows, table_id="submissions")


def _breakable(name: str) -> html.Markup:
    """A function name that may wrap after its underscores, and nowhere else (a narrow column heading)."""
    return html.Markup("_<wbr>".join(html.escape(part) for part in name.split("_")))


def _max_points(chapter, function: str) -> float:
    return sum(c.points for e in chapter.exercises for c in e.checks if c.function == function)
