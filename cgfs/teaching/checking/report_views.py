"""How a check report reads: terminal lines, JSON, images on disk, HTML for a notebook."""

from __future__ import annotations

import json
import math
import re
from pathlib import Path

from ...canvas import write_png
from ...report import Cell, code, note, paragraph, preformatted, status, table

PASS, FAIL = "\u2713", "\u2717"


#: Most lines of a check's printed output shown in the terminal (all of it is in ``--json``).
OUTPUT_LINES = 12


def report_lines(report) -> list[str]:
    """One line per check (with the message and hint under a failure, and what it printed), then the summary.

    What every check of a function shares is said once, above them: that the file does not load (and
    why), or that a function is not written yet (and how to start it); each such check is then one line.
    Only a check's line starts with a mark (a tick or a cross).
    """
    lines = []
    if not report.loaded:
        lines.append(f"The file does not load, so no check could run: {report.load_error}")
    lines += [f"note: {h.line}" for h in report.own_helpers]
    unwritten = {r.function: r.hint for r in report.results if r.not_implemented}
    for function, how in unwritten.items():
        lines.append(f"{function} is not written yet (it is missing, or still raises NotImplementedError): "
                     f"{how[:1].lower()}{how[1:]}")  # fmt: skip
    for r in report.results:
        mark = PASS if r.passed else FAIL
        said = "  (not written yet)" if r.not_implemented else ""
        lines.append(f"{mark} {r.title}  ({_points(r.points)}/{_points(r.max_points)}){said}")
        if not r.passed and not r.not_implemented and report.loaded:
            lines.append(f"    {r.message}")
            if r.hint:
                lines.append(f"    {r.hint_label}{r.hint}")
        if r.output:
            lines.append("    your code printed:")
            lines.append(indented(r.output, "      ", OUTPUT_LINES))
    lines.append(summary_line(report))
    return lines


def indented(text: str, prefix: str = "  ", most: int | None = None) -> str:
    """``text`` (already made visible) with each line indented, at most ``most`` lines of it."""
    rows = text.rstrip("\n").split("\n")
    shown = rows if most is None else rows[:most]
    out = "\n".join(prefix + row for row in shown)
    if len(shown) < len(rows):
        out += f"\n{prefix}[... {len(rows) - len(shown)} more lines]"
    return out


def summary_line(report) -> str:
    failed = sum(not r.passed for r in report.results)
    not_implemented = sum(r.not_implemented for r in report.results)
    parts = [
        f"score {_points(report.score)}/{_points(report.max_score)}",
        f"{len(report.results) - failed} of {len(report.results)} checks passed",
    ]
    if not_implemented:
        parts.append(f"{not_implemented} not implemented")
    if report.mistakes:
        parts.append("mistakes: " + ", ".join(report.mistakes))
    if report.lost:
        parts.append(f"{report.lost} could not be run (the machine stopped them, not your code): run it again")
    parts.append(f"sandbox {report.sandbox}" + (f" ({report.confinement})" if report.confinement else ""))
    return " \u00b7 ".join(parts)


def _points(x: float) -> str:
    return f"{x:g}"


def json_safe(value):
    """``value`` with infinities written as the strings ``"inf"`` / ``"-inf"`` (strict JSON has none)."""
    if isinstance(value, float) and math.isinf(value):
        return "inf" if value > 0 else "-inf"
    if isinstance(value, float) and value != value:
        return "nan"
    if isinstance(value, dict):
        return {k: json_safe(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [json_safe(v) for v in value]
    return value


def dumps(value) -> str:
    return json.dumps(json_safe(value), indent=2, allow_nan=False)


def image_name(result) -> str:
    """A file name for a check's side-by-side image: ``4.3-compute_lighting-image.png``."""
    return re.sub(r"[^A-Za-z0-9._-]+", "-", f"{result.exercise}-{result.function}-{result.name}").strip("-") + ".png"


def write_images(report, folder: Path) -> list[Path]:
    """Every image comparison of ``report`` as ``yours | reference | difference`` PNGs in ``folder``."""
    written = []
    for r in report.results:
        if r.image is not None:
            written.append(write_png(folder / image_name(r), r.image.side_by_side()))
    if report.integrated is not None:
        written.append(write_png(folder / "whole-pipeline.png", report.integrated.side_by_side()))
    return written


def report_html(report) -> str:
    """The checks as an HTML table, for Jupyter (built with :mod:`cgfs.report`, every text escaped)."""
    rows = []
    for r in report.results:
        words = paragraph(r.title)
        if not r.passed:
            words += note(r.message) + (note(r.hint_label, r.hint) if r.hint else "")
        if r.output:
            words += note("your code printed:") + preformatted(r.output)
        rows.append(
            [
                status(r.passed, PASS if r.passed else FAIL),
                Cell(words, passed=r.passed),
                f"{_points(r.points)}/{_points(r.max_points)}",
            ]
        )
    summary = paragraph(code(report.submission), ": ", summary_line(report))
    if not report.loaded:
        summary += note("The file does not load, so no check could run: ", report.load_error)
    for h in report.own_helpers:
        summary += note("note: ", h.line)
    return "<div>" + summary + table(["", "check", "points"], rows, compact=True) + "</div>"
