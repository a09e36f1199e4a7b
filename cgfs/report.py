"""Self-contained HTML reports: pages, sections, tables, figures, charts and plots.

The building blocks of every page cgfs writes for people to read (the
Mitsuba conformance report, and class or student summaries).  A page is one
HTML file with its style inline; it loads nothing from the network, and its
images are files beside it (referenced by relative path) or embedded as
``data:`` URIs.

Escaping rule
-------------
Every piece of text handed to these functions is HTML-escaped, always: a
``str`` can never become markup, whoever wrote it.  The helpers return
:class:`Markup`, the one type taken as HTML as it is; only this module's
helpers make it.  So a scene name, a metric, a student's answer or an error
message is shown as text, character for character.

Example
-------
>>> from cgfs import report
>>> page = report.page("Results", [
...     report.section("Summary", [
...         report.paragraph("Every feature passed."),
...         report.table(["scene", "SSIM"], [["book-online", report.number(0.9997)]]),
...     ]),
... ])
>>> "<table" in page
True

Why one file of 650-odd lines: the escaping rule holds because :class:`Markup`
is made here alone; split across modules, every module that makes it would
have to keep the rule.  Its sections (text, tables, figures, charts, pages)
are marked ``# ----``.

Importing this module loads neither Mitsuba nor matplotlib.  :func:`bar_chart`
and :func:`histogram` draw inline SVG themselves; :func:`plot` imports
matplotlib (its Agg renderer only) when called, for the figures that need it.
"""

from __future__ import annotations

import base64
import hashlib
import html
import io
import math
import re
from collections.abc import Callable, Iterable
from pathlib import Path
from urllib.parse import quote

from .files import write_atomically

__all__ = [
    "Markup",
    "Cell",
    "escape",
    "number",
    "status",
    "paragraph",
    "note",
    "code",
    "preformatted",
    "link",
    "heading",
    "anchor_id",
    "section",
    "table",
    "figure",
    "gallery",
    "bar_chart",
    "histogram",
    "plot",
    "page",
    "write_page",
    "referenced_files",
    "is_external",
]

#: Passed and failed, as shown in tables.
PASS_TEXT, FAIL_TEXT = "pass", "fail"


class Markup(str):
    """HTML made by this module's helpers, inserted without escaping.

    Anything else (plain ``str``, numbers, ``None``) is escaped first.  Do not
    build a ``Markup`` from text that someone else wrote.
    """

    def __add__(self, other):
        return Markup(str.__add__(self, _html(other)))


def escape(text) -> str:
    """``text`` as HTML text: ``& < > " '`` replaced by entities.

    A :class:`Markup` value is returned as it is; anything else is turned
    into ``str`` and escaped, so it can never open a tag or leave an
    attribute.
    """
    if isinstance(text, Markup):
        return str(text)
    return html.escape("" if text is None else str(text), quote=True)


def _html(part) -> str:
    """One part of a page: Markup as is, a list of parts joined, anything else escaped."""
    if isinstance(part, Markup):
        return str(part)
    if isinstance(part, (list, tuple)):
        return "\n".join(_html(p) for p in part)
    return escape(part)


def _attribute(name: str, value) -> str:
    if not re.fullmatch(r"[a-zA-Z][a-zA-Z0-9-]*", name):  # SVG's viewBox has a capital
        raise ValueError(f"not an attribute name: {name!r}")
    return f' {name}="{escape(value)}"'


def _element(tag: str, content="", **attributes) -> Markup:
    attrs = "".join(_attribute(k.rstrip("_").replace("_", "-"), v) for k, v in attributes.items() if v is not None)
    return Markup(f"<{tag}{attrs}>{_html(content)}</{tag}>")


# ---- Text ----


def number(value, unit: str = "", digits: int = 4) -> Markup:
    """A number for a table or a sentence: ``digits`` significant digits, then its unit.

    Whole numbers print whole; ``None`` and NaN print as an en dash (no
    value).  The unit is separated by a no-break space (``0.9997``,
    ``12.3 s``, ``2.1 %``).
    """
    if value is None or (isinstance(value, float) and math.isnan(value)):
        text = "\u2013"
    elif isinstance(value, bool):
        text = "yes" if value else "no"
    elif isinstance(value, int) or (isinstance(value, float) and value.is_integer() and abs(value) < 1e15):
        text = f"{int(value):,}".replace(",", "\u2009")
    elif isinstance(value, float) and math.isinf(value):
        text = "\u221e" if value > 0 else "\u2212\u221e"
    else:
        text = f"{value:.{digits}g}"
        if "e" in text:
            mantissa, exponent = text.split("e")
            text = f"{mantissa}\u00d710{_superscript(int(exponent))}"
        text = text.replace("-", "\u2212")
    return _element("span", text + (f"\u00a0{unit}" if unit else ""), class_="num")


def _superscript(exponent: int) -> str:
    return str(exponent).translate(
        str.maketrans("-0123456789", "\u207b\u2070\u00b9\u00b2\u00b3\u2074\u2075\u2076\u2077\u2078\u2079")
    )


def status(passed: bool | None, text: str | None = None) -> Markup:
    """A pass/fail badge (``None``: not applicable), with optional text of its own."""
    if passed is None:
        kind, label = "na", "n/a"
    else:
        kind, label = ("pass", PASS_TEXT) if passed else ("fail", FAIL_TEXT)
    return _element("span", label if text is None else text, class_=f"badge {kind}")


def paragraph(*parts) -> Markup:
    """A paragraph of text and inline markup (numbers, badges, code)."""
    return _element("p", Markup("".join(_html(p) for p in parts)))


def note(*parts) -> Markup:
    """A paragraph set apart in a smaller, muted style (how to read a figure, provenance)."""
    return _element("p", Markup("".join(_html(p) for p in parts)), class_="note")


def link(text, href: str) -> Markup:
    """A link within the page (``#anchor``) or to a file beside it; nothing that leaves the folder."""
    if is_external(href):
        raise ValueError(f"{href}: a report links only within its page or its folder")
    return _element("a", text, href=href)


def code(text, wrap: bool = True) -> Markup:
    """Inline code (a file name, a command, a key); ``wrap=False`` keeps it on one line (an id)."""
    return _element("code", text, class_=None if wrap else "nowrap")


def preformatted(text) -> Markup:
    """A block of text shown as it is, line by line (a program's output)."""
    return _element("pre", text, class_="output")


def heading(text, level: int = 2, anchor: str | None = None) -> Markup:
    """``<h1>`` .. ``<h4>``; ``anchor`` gives it an ``id`` to link to."""
    if level not in (1, 2, 3, 4):
        raise ValueError(f"heading level must be 1 to 4, got {level}")
    return _element(f"h{level}", text, id=anchor_id(anchor) if anchor else None)


def anchor_id(text) -> str:
    """The ``id`` that :func:`heading` and :func:`section` give ``text``, to link to with ``#``."""
    return re.sub(r"[^A-Za-z0-9_-]+", "-", str(text)).strip("-") or "section"


def section(title, parts: Iterable, level: int = 2, anchor: str | None = None) -> Markup:
    """A heading and what follows it, as one ``<section>``."""
    return _element("section", [heading(title, level, anchor), *parts])


# ---- Tables ----


class Cell:
    """A table cell with more to say than its text.

    Parameters
    ----------
    content
        Text (escaped) or :class:`Markup`.
    passed : bool, optional
        Colours the cell as passed (green) or failed (red).
    numeric : bool
        Right-aligned, tabular figures (set for :func:`number` values).
    """

    def __init__(self, content, passed: bool | None = None, numeric: bool = False):
        self.content = content
        self.passed = passed
        self.numeric = numeric


def table(header: list, rows: Iterable[list], caption=None, compact: bool = False) -> Markup:
    """A table: ``header`` cells, then ``rows`` of cells.

    A cell is text, :class:`Markup` (for example :func:`number` or
    :func:`status`), or a :class:`Cell`.  Numbers given as ``int`` or
    ``float`` are formatted by :func:`number` and right-aligned.
    """
    head = _element("tr", [_element("th", h, scope="col") for h in header])
    body = []
    for row in rows:
        cells = []
        for cell in row:
            if not isinstance(cell, Cell):
                cell = Cell(cell)
            content, numeric = cell.content, cell.numeric
            if isinstance(content, (int, float)) and not isinstance(content, bool):
                content, numeric = number(content), True
            elif isinstance(content, Markup) and content.startswith('<span class="num"'):
                numeric = True
            classes = [
                name
                for name, on in (("num", numeric), ("pass", cell.passed is True), ("fail", cell.passed is False))
                if on
            ]
            cells.append(_element("td", content, class_=" ".join(classes) or None))
        body.append(_element("tr", cells))
    parts = ([_element("caption", caption)] if caption is not None else []) + [
        _element("thead", head),
        _element("tbody", body),
    ]
    return _element("div", _element("table", parts, class_="compact" if compact else None), class_="table-wrap")


def sortable_table(header: list, rows: Iterable[tuple[list, dict]], caption=None, table_id: str = "rows") -> Markup:
    """A table whose columns sort and whose rows filter in the page (:data:`SORTING_SCRIPT`; give ``page`` it).

    Each row is ``(cells, marks)``: ``marks`` become ``data-`` attributes of
    the row (``{"help": "1"}`` is what the "needs help" filter keeps).  A
    cell's sort key is its ``data-key`` where :class:`Cell` content is a
    number, else its text.  Without the script the table reads as any other.
    """
    head = _element("tr", [_element("th", h, scope="col") for h in header])
    body = []
    for cells, marks in rows:
        out = []
        for cell in cells:
            if not isinstance(cell, Cell):
                cell = Cell(cell)
            content, numeric = cell.content, cell.numeric
            key = None
            if isinstance(content, (int, float)) and not isinstance(content, bool):
                key, content, numeric = repr(float(content)), number(content), True
            classes = [name for name, on in (("num", numeric), ("pass", cell.passed is True),
                                             ("fail", cell.passed is False)) if on]  # fmt: skip
            out.append(_element("td", content, class_=" ".join(classes) or None, data_key=key))
        attributes = {f"data_{k}": v for k, v in marks.items() if re.fullmatch(r"[a-z]+", k)}
        body.append(_element("tr", out, **attributes))
    parts = ([_element("caption", caption)] if caption is not None else []) + [
        _element("thead", head),
        _element("tbody", body),
    ]
    table = _element("table", parts, class_="compact sortable", id=table_id)
    return _element("div", table, class_="table-wrap")


#: The one script a page may run (its hash is in the page's Content-Security-Policy): it makes each
#: :func:`sortable_table` sort by a click (or Enter) on a column's heading and adds a text filter and a
#: "needs help only" box above it.  It reads the page's own table, and nothing else.
SORTING_SCRIPT = """
for (const table of document.querySelectorAll("table.sortable")) {
  const body = table.tBodies[0];
  const rows = Array.from(body.rows);
  const tools = document.createElement("p");
  tools.className = "tools";
  const filter = document.createElement("input");
  filter.type = "search";
  filter.placeholder = "filter: a name, a status, a mistake";
  filter.setAttribute("aria-label", "filter the rows");
  const label = document.createElement("label");
  const help = document.createElement("input");
  help.type = "checkbox";
  label.append(help, " needs help only");
  tools.append(filter, " ", label);
  table.parentNode.before(tools);
  const apply = () => {
    const words = filter.value.toLowerCase();
    for (const row of rows) {
      const shown = row.textContent.toLowerCase().includes(words) && (!help.checked || row.dataset.help === "1");
      row.hidden = !shown;
    }
  };
  filter.addEventListener("input", apply);
  help.addEventListener("change", apply);
  Array.from(table.tHead.rows[0].cells).forEach((th, column) => {
    const button = document.createElement("button");
    button.type = "button";
    button.className = "sort";
    button.append(...th.childNodes);
    th.append(button);
    button.addEventListener("click", () => {
      const up = th.getAttribute("aria-sort") !== "ascending";
      for (const other of table.tHead.rows[0].cells) other.removeAttribute("aria-sort");
      th.setAttribute("aria-sort", up ? "ascending" : "descending");
      const key = (row) => {
        const cell = row.cells[column];
        if (cell.dataset.key !== undefined) return parseFloat(cell.dataset.key);
        const text = cell.textContent.trim();
        const value = parseFloat(text.replace("\u2212", "-"));
        return cell.classList.contains("num") && !isNaN(value) ? value : text.toLowerCase();
      };
      rows.sort((a, b) => {
        const x = key(a), y = key(b);
        const order = typeof x === "number" && typeof y === "number" ? x - y : String(x).localeCompare(String(y));
        return up ? order : -order;
      });
      body.append(...rows);
    });
  });
}
"""


# ---- Figures ----


def _image_source(image: str | Path, page_dir: Path | None, embed: bool) -> str:
    path = Path(image)
    if embed:
        full = path if path.is_absolute() or page_dir is None else page_dir / path
        kind = {".png": "image/png", ".svg": "image/svg+xml", ".jpg": "image/jpeg", ".jpeg": "image/jpeg"}.get(
            full.suffix.lower()
        )
        if kind is None:
            raise ValueError(f"{full}: cannot embed a {full.suffix or 'suffix-less'} file (png, svg, jpg)")
        return f"data:{kind};base64," + base64.b64encode(full.read_bytes()).decode("ascii")
    if path.is_absolute():
        if page_dir is None:
            raise ValueError(f"{path}: give images relative to the page (or page_dir to make them so)")
        path = path.relative_to(page_dir)
    if ".." in path.parts:
        raise ValueError(f"{image}: images must lie in the page's folder or below it")
    return quote(path.as_posix())


def figure(
    image: str | Path,
    caption,
    alt=None,
    page_dir: Path | None = None,
    embed: bool = False,
    width: int | None = None,
    pixelated: bool = True,
) -> Markup:
    """An image with its caption.

    Parameters
    ----------
    image : path
        Relative to the page's folder (or absolute below ``page_dir``).
    caption
        What the figure shows and how to read it (text or Markup).
    alt
        Alternative text; default: the caption when it is plain text.
    embed : bool
        Put the file's bytes into the page as a ``data:`` URI instead of
        linking it (needs the file to exist now, relative to ``page_dir``).
    width : int, optional
        Displayed width in CSS pixels (default: as wide as the column allows).
    pixelated : bool
        Scale rendered images without smoothing, so single pixels stay sharp.
    """
    if alt is None:
        alt = _words(caption)
    style = f"width:{int(width)}px" if width else None
    img = Markup(
        f'<img src="{escape(_image_source(image, page_dir, embed))}" alt="{escape(alt)}" loading="lazy"'
        + (f' style="{style}"' if style else "")
        + (' class="pixelated"' if pixelated else "")
        + ">"
    )
    return _element("figure", [img, _element("figcaption", caption)])


def _words(caption):
    """A caption as plain words, for an ``alt`` or ``aria-label``: a Markup caption without its tags."""
    return caption if not isinstance(caption, Markup) else re.sub(r"<[^>]*>", "", caption)


def gallery(figures: Iterable[Markup], columns: int | None = None) -> Markup:
    """Figures in a grid that wraps to the page width (``columns`` fixes their number)."""
    style = f"grid-template-columns:repeat({int(columns)},minmax(0,1fr))" if columns else None
    return _element("div", list(figures), class_="gallery", style=style)


# ---- Charts: inline SVG, drawn here ----
#
# A chart is a <figure> holding an <svg> in the page itself: no file beside it, no plotting library,
# the same bytes for the same data, text that scales with the page, and each bar's exact figure in a
# tooltip (<title>).  Every label goes through the escaping rule like any other text.

#: The drawing's size in SVG user units (the figure scales it to the column's width).
CHART_WIDTH = 640
_CHART_FONT = 12  #: label size, user units
_CHAR_WIDTH = 7.0  #: a label character's width, about, for fitting labels


def bar_chart(
    labels: list,
    values: list[float],
    caption,
    axis_label: str,
    *,
    horizontal: bool = False,
    top: float | None = None,
    percent: bool = False,
    color: str = "#24508f",
) -> Markup:
    """A bar per label, as a figure: vertical bars (labels under them) or horizontal ones (labels before them).

    ``top`` is the value axis's end (default: a round number at or above the
    largest value); ``percent`` shows values in ``[0, 1]`` as percentages.
    """
    if len(labels) != len(values):
        raise ValueError(f"{len(labels)} labels for {len(values)} values")
    values = [float(v) for v in values]
    end = top if top is not None else _round_up(max(values, default=0.0))
    shown = [_figure_text(v, percent) for v in values]
    draw = _horizontal_bars if horizontal else _vertical_bars
    height, parts = draw([str(x) for x in labels], values, shown, end, axis_label, percent, color)
    return _chart_figure(_svg(height, parts, caption), caption)


def histogram(values: list[float], low: float, high: float, bins: int, caption, axis_label: str,
              color: str = "#24508f") -> Markup:  # fmt: skip
    """How many ``values`` fall in each of ``bins`` equal bins of ``[low, high]``, as a figure.

    Each bin holds its left edge and not its right one, but the last holds
    both ends (as ``numpy.histogram``); values outside ``[low, high]`` are
    not counted.
    """
    if bins < 1 or not high > low:
        raise ValueError(f"a histogram needs bins >= 1 and high > low (got {bins}, [{low}, {high}])")
    width = (high - low) / bins
    counts = [0] * bins
    for v in values:
        if low <= v <= high:
            counts[min(bins - 1, int((v - low) / width))] += 1
    top = _round_up(max(counts, default=0), whole=True)
    left, right, upper, lower = 52.0, CHART_WIDTH - 16.0, 14.0, 300 - 44.0
    x = _scale(low, high, left, right)
    y = _scale(0.0, top, lower, upper)
    parts = _value_axis(top, y, left, right, whole=True, vertical=True)
    for k, n in enumerate(counts):
        a, b = low + k * width, low + (k + 1) * width
        closing = "]" if k == bins - 1 else ")"
        tip = f"[{_figure_text(a)}, {_figure_text(b)}{closing}: {n}"
        parts.append(_bar(x(a) + 0.5, y(n), x(b) - x(a) - 1.0, y(0.0) - y(n), color, tip))
    for t in _ticks(low, high):
        parts.append(_element("line", x1=_u(x(t)), x2=_u(x(t)), y1=_u(lower), y2=_u(lower + 4), stroke="#5b6472"))
        parts.append(_text(_figure_text(t), x(t), lower + 17, anchor="middle"))
    parts.append(_element("line", x1=_u(left), x2=_u(right), y1=_u(lower), y2=_u(lower), stroke="#5b6472"))
    parts.append(_text(axis_label, (left + right) / 2, lower + 36, anchor="middle"))
    parts.append(_text("submissions", 14, (upper + lower) / 2, anchor="middle", rotate=True))
    return _chart_figure(_svg(300, parts, caption), caption)


def _vertical_bars(labels, values, shown, end, axis_label, percent, color) -> tuple[float, list]:
    slot_chars = max(4, int((CHART_WIDTH - 80) / max(1, len(labels)) / _CHAR_WIDTH))
    lines = [_wrapped(label, slot_chars) for label in labels]
    height = 250 + 15 * max((len(x) for x in lines), default=1)
    left, right, upper, lower = 60.0, CHART_WIDTH - 16.0, 20.0, 232.0
    y = _scale(0.0, end, lower, upper)
    parts = _value_axis(end, y, left, right, percent=percent, vertical=True)
    slot = (right - left) / max(1, len(labels))
    for k, (value, text, label) in enumerate(zip(values, shown, lines)):
        x0 = left + k * slot
        top = y(min(max(value, 0.0), end))
        parts.append(_bar(x0 + slot * 0.2, top, slot * 0.6, lower - top, color, f"{''.join(label)}: {text}"))
        parts.append(_text(text, x0 + slot / 2, top - 5, anchor="middle"))
        parts.append(_text(label, x0 + slot / 2, lower + 17, anchor="middle", monospace=True))
    parts.append(_element("line", x1=_u(left), x2=_u(right), y1=_u(lower), y2=_u(lower), stroke="#5b6472"))
    parts.append(_text(axis_label, 14, (upper + lower) / 2, anchor="middle", rotate=True))
    return height, parts


def _horizontal_bars(labels, values, shown, end, axis_label, percent, color) -> tuple[float, list]:
    longest = max((len(label) for label in labels), default=1)
    left = min(12 + _CHAR_WIDTH * longest, CHART_WIDTH / 2)
    fits = int((left - 12) / _CHAR_WIDTH)
    right, upper, row = CHART_WIDTH - 56.0, 12.0, 22.0
    lower = upper + row * max(1, len(labels))
    x = _scale(0.0, end, left, right)
    parts = _value_axis(end, x, upper, lower, whole=not percent, percent=percent, vertical=False)
    for k, (value, text, label) in enumerate(zip(values, shown, labels)):
        middle = upper + row * (k + 0.5)
        width = x(min(max(value, 0.0), end)) - left
        parts.append(_bar(left, middle - row * 0.35, width, row * 0.7, color, f"{label}: {text}"))
        short = label if len(label) <= fits else label[: max(1, fits - 1)] + "\u2026"
        parts.append(_text(short, left - 6, middle + 4, anchor="end", monospace=True))
        parts.append(_text(text, left + width + 5, middle + 4, anchor="start"))
    parts.append(_element("line", x1=_u(left), x2=_u(left), y1=_u(upper), y2=_u(lower), stroke="#5b6472"))
    parts.append(_text(axis_label, (left + right) / 2, lower + 36, anchor="middle"))
    return lower + 44, parts


def _value_axis(end, position, first, last, *, whole=False, percent=False, vertical=True) -> list:
    """Grid lines and tick labels along the value axis, at round steps from 0 to ``end``."""
    parts = []
    for t in _ticks(0.0, end, whole=whole):
        p = position(t)
        text = f"{100 * t:g}%" if percent else _figure_text(t)
        if vertical:
            parts.append(_element("line", x1=_u(first), x2=_u(last), y1=_u(p), y2=_u(p), stroke="#d9dee5"))
            parts.append(_text(text, first - 6, p + 4, anchor="end"))
        else:
            parts.append(_element("line", x1=_u(p), x2=_u(p), y1=_u(first), y2=_u(last), stroke="#d9dee5"))
            parts.append(_text(text, p, last + 17, anchor="middle"))
    return parts


def _chart_figure(drawing: Markup, caption) -> Markup:
    return _element("figure", [drawing, _element("figcaption", caption)])


def _svg(height: float, parts: list, label) -> Markup:
    return _element("svg", parts, viewBox=f"0 0 {CHART_WIDTH} {_u(height)}", role="img", aria_label=_words(label),
                    class_="chart")  # fmt: skip


def _bar(x: float, y: float, width: float, height: float, color: str, tip: str) -> Markup:
    return _element("rect", _element("title", tip), x=_u(x), y=_u(y), width=_u(max(width, 0.0)),
                    height=_u(max(height, 0.0)), fill=color)  # fmt: skip


def _text(content, x: float, y: float, *, anchor: str, rotate: bool = False, monospace: bool = False) -> Markup:
    """A label; a list of strings is set as lines, one under the other."""
    lines = content if isinstance(content, list) else [content]
    body = Markup("".join([escape(lines[0])] + [_element("tspan", line, x=_u(x), dy="1.2em") for line in lines[1:]]))
    return _element(
        "text",
        body,
        x=_u(x),
        y=_u(y),
        text_anchor=anchor,
        font_size=_CHART_FONT,
        font_family="ui-monospace, Menlo, Consolas, monospace" if monospace else None,
        fill="#1d2430",
        transform=f"rotate(-90 {_u(x)} {_u(y)})" if rotate else None,
    )


def _wrapped(label: str, width: int) -> list[str]:
    """``label`` in lines of about ``width`` characters, broken after underscores or hyphens where it can be."""
    pieces = re.findall(r"[^_-]*[_-]|[^_-]+", label) or [label]
    lines = [""]
    for piece in pieces:
        if lines[-1] and len(lines[-1]) + len(piece) > width:
            lines.append("")
        lines[-1] += piece
    return lines


def _scale(a: float, b: float, to_a: float, to_b: float) -> Callable[[float], float]:
    return lambda v: to_a + (v - a) * (to_b - to_a) / (b - a) if b != a else to_a


def _round_up(value: float, whole: bool = False) -> float:
    """The end of an axis that holds ``value``: the first of its round ticks (:func:`_ticks`) at or above it."""
    if value <= 0:
        return 1.0
    step = _step(value, whole)
    return math.ceil(value / step - 1e-9) * step


def _ticks(low: float, high: float, whole: bool = False) -> list[float]:
    """Round values from ``low`` to ``high``, about five of them (whole numbers when ``whole``)."""
    step = _step(high - low, whole)
    first = math.ceil(low / step - 1e-9)
    return [k * step for k in range(first, int(math.floor(high / step + 1e-9)) + 1)]


def _step(span: float, whole: bool) -> float:
    """1, 2, 2.5 or 5 times a power of ten, the first that cuts ``span`` into at most five steps."""
    raw = span / 5
    if raw <= 0:
        return 1.0
    power = 10 ** math.floor(math.log10(raw))
    step = next(m * power for m in (1, 2, 2.5, 5, 10) if m * power >= raw * (1 - 1e-9))
    return max(1.0, math.ceil(step)) if whole else step


def _figure_text(value: float, percent: bool = False) -> str:
    return f"{100 * value:.0f}%" if percent else f"{value:.4g}"


def _u(value: float) -> str:
    """A coordinate, in user units, to a tenth."""
    return f"{value:.1f}".rstrip("0").rstrip(".")


def plot(path: str | Path, draw: Callable, size: tuple[float, float] = (6.4, 3.6), dpi: int = 120) -> Path:
    """Draw a matplotlib figure and save it beside the page, atomically.

    ``draw(figure)`` receives a fresh :class:`matplotlib.figure.Figure` and
    adds its axes.  The suffix of ``path`` picks the format (``.png`` or
    ``.svg``).  Only matplotlib's Agg/SVG renderers are used (no window, no
    global ``pyplot`` state), and the file holds no date, so the same data
    gives the same bytes.
    """
    from matplotlib import rc_context
    from matplotlib.figure import Figure

    path = Path(path)
    suffix = path.suffix.lower()
    if suffix not in (".png", ".svg"):
        raise ValueError(f"{path}: a plot is saved as .png or .svg")
    fig = Figure(figsize=size, dpi=dpi, layout="constrained")
    draw(fig)
    buffer = io.BytesIO()
    metadata = {"Date": None} if suffix == ".svg" else {"Software": None}
    with rc_context({"svg.hashsalt": "cgfs"}):  # the SVG's element ids, otherwise random
        fig.savefig(buffer, format=suffix[1:], metadata=metadata)
    return write_atomically(path, buffer.getvalue())


# ---- Pages ----

STYLE = """
:root { --fg:#1d2430; --muted:#5b6472; --line:#d9dee5; --pass:#1e7b34; --pass-bg:#e3f4e7;
        --fail:#b3261e; --fail-bg:#fbe5e3; --na:#6b7280; --na-bg:#eceff3; --accent:#24508f; }
* { box-sizing: border-box; }
body { margin: 0; color: var(--fg); background: #fff;
       font: 15px/1.5 system-ui, -apple-system, "Segoe UI", Roboto, "Noto Sans", sans-serif; }
main { max-width: 1180px; margin: 0 auto; padding: 24px 28px 64px; }
h1 { font-size: 1.7rem; margin: 0 0 .3rem; }
h2 { font-size: 1.35rem; margin: 2.2rem 0 .6rem; padding-bottom: .25rem; border-bottom: 2px solid var(--line); }
h3 { font-size: 1.1rem; margin: 1.6rem 0 .4rem; }
h4 { font-size: 1rem; margin: 1.2rem 0 .3rem; }
p { margin: .45rem 0; max-width: 80ch; }
.note { color: var(--muted); font-size: .9rem; }
code { font: .88em ui-monospace, "SFMono-Regular", Menlo, Consolas, monospace; background: #f3f5f8;
       padding: 0 .25em; border-radius: 3px; overflow-wrap: anywhere; }
code.nowrap { white-space: nowrap; overflow-wrap: normal; }
pre.output { font: .82em/1.35 ui-monospace, "SFMono-Regular", Menlo, Consolas, monospace; background: #f3f5f8;
             padding: .4em .6em; margin: .3rem 0; max-height: 16em; overflow: auto; white-space: pre-wrap; }
nav ul { columns: 2 18rem; padding-left: 1.2rem; margin: .4rem 0; }
a { color: var(--accent); }
.table-wrap { overflow-x: auto; margin: .6rem 0 1rem; }
table { border-collapse: collapse; font-size: .92rem; }
caption { text-align: left; color: var(--muted); font-size: .88rem; padding-bottom: .3rem; }
th, td { border: 1px solid var(--line); padding: .3rem .55rem; text-align: left; vertical-align: top; }
th { background: #f5f7fa; font-weight: 600; }
table.compact th, table.compact td { padding: .15rem .45rem; }
td.num { text-align: right; font-variant-numeric: tabular-nums; white-space: nowrap; }
td .num { white-space: nowrap; }
td.pass { background: var(--pass-bg); }
td.fail { background: var(--fail-bg); }
.num { font-variant-numeric: tabular-nums; }
.badge { display: inline-block; min-width: 3.2em; text-align: center; font-size: .8rem; font-weight: 600;
         padding: 0 .45em; border-radius: 999px; letter-spacing: .02em; }
.badge.pass { color: #fff; background: var(--pass); }
.badge.fail { color: #fff; background: var(--fail); }
.badge.na { color: #fff; background: var(--na); }
figure { margin: .6rem 0 1.1rem; max-width: 100%; }
figure img { display: block; max-width: 100%; height: auto; border: 1px solid var(--line); background: #fff; }
svg.chart { display: block; width: 100%; height: auto; border: 1px solid var(--line); background: #fff; }
img.pixelated { image-rendering: pixelated; }
figcaption { color: var(--muted); font-size: .86rem; margin-top: .3rem; max-width: 90ch; }
.gallery { display: grid; grid-template-columns: repeat(auto-fill, minmax(210px, 1fr)); gap: 0 16px; }
.gallery figure img { width: 100%; }
header .meta { color: var(--muted); font-size: .9rem; max-width: none; }
button.sort { font: inherit; font-weight: 600; background: none; border: 0; padding: 0; cursor: pointer; color: inherit;
  text-align: left; }
th[aria-sort="ascending"] button.sort::after { content: " \\2191"; }
th[aria-sort="descending"] button.sort::after { content: " \\2193"; }
p.tools input[type=search] { font: inherit; padding: .2rem .4rem; min-width: 18rem; max-width: 100%; }
@media print { main { max-width: none; } h2 { break-before: auto; } figure, table { break-inside: avoid; } }
"""


def page(
    title, parts: Iterable, subtitle=None, lang: str = "en", script: str | None = None, style: str = "",
    connect: bool = False,
) -> str:  # fmt: skip
    """One complete, self-contained HTML document.

    ``title`` heads the page (and names the browser tab); ``subtitle`` is a
    line under it (provenance: when, what, where).  ``parts`` are the
    sections, tables and figures, in order.  ``script`` (this module's own,
    such as :data:`SORTING_SCRIPT`) runs at the end of the page: its hash is
    the only script the page's Content-Security-Policy allows.  ``style`` is
    CSS of the caller's own, added to the page's.  ``connect`` lets the script
    fetch from the page's own origin (a local server's page), and nowhere else.
    """
    header = [heading(title, 1)] + ([_element("p", subtitle, class_="meta")] if subtitle is not None else [])
    body = _element("main", [_element("header", header), *parts])
    scripts, allowed = "", ""
    if script is not None:
        digest = base64.b64encode(hashlib.sha256(script.encode("utf-8")).digest()).decode()
        scripts, allowed = f"\n<script>{script}</script>", f"; script-src 'sha256-{digest}'"
    if connect:
        allowed += "; connect-src 'self'"
    return (
        "<!DOCTYPE html>\n"
        f'<html lang="{escape(lang)}">\n<head>\n<meta charset="utf-8">\n'
        '<meta name="viewport" content="width=device-width, initial-scale=1">\n'
        # Nothing may load from anywhere but the page's own folder (and data: images); no script but its own.
        "<meta http-equiv=\"Content-Security-Policy\" content=\"default-src 'none'; img-src 'self' data:; "
        f"style-src 'unsafe-inline'{allowed}\">\n"
        f"<title>{escape(title)}</title>\n<style>{STYLE}{style}</style>\n</head>\n<body>\n{body}{scripts}\n</body>\n"
        "</html>\n"
    )


def write_page(path: str | Path, document: str) -> Path:
    """Write a page made by :func:`page` as UTF-8, atomically (see :mod:`cgfs.files`)."""
    return write_atomically(path, document.encode("utf-8"))


_REFERENCE = re.compile(r"""\b(?:src|href|srcset|poster|data|action)\s*=\s*["']([^"']*)["']""", re.IGNORECASE)
_CSS_URL = re.compile(r"""url\(\s*["']?([^"')]*)""", re.IGNORECASE)


def referenced_files(document: str) -> list[str]:
    """Every address the page points at (``src``, ``href``, CSS ``url()``), as written.

    For checking a page: each must be a relative path to a file that
    exists, an in-page ``#anchor``, or a ``data:`` URI; anything with a
    scheme or starting with ``//`` would load from elsewhere.
    """
    return [html.unescape(m) for m in _REFERENCE.findall(document) + _CSS_URL.findall(document)]


def is_external(address: str) -> bool:
    """Whether ``address`` (from :func:`referenced_files`) would load something from outside the page's folder."""
    if address.startswith("#") or address.startswith("data:"):
        return False
    has_scheme = re.match(r"^[a-zA-Z][a-zA-Z0-9+.-]*:", address) is not None
    return has_scheme or address.startswith("/") or ".." in Path(address).parts
