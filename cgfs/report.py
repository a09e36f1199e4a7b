"""Self-contained HTML reports: pages, sections, tables, figures and plots.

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

Importing this module loads neither Mitsuba nor matplotlib; :func:`plot`
imports matplotlib (its Agg renderer only) when called.
"""

from __future__ import annotations

import base64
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
    if not re.fullmatch(r"[a-z][a-z0-9-]*", name):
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
        alt = caption if not isinstance(caption, Markup) else re.sub(r"<[^>]*>", "", caption)
    style = f"width:{int(width)}px" if width else None
    img = Markup(
        f'<img src="{escape(_image_source(image, page_dir, embed))}" alt="{escape(alt)}" loading="lazy"'
        + (f' style="{style}"' if style else "")
        + (' class="pixelated"' if pixelated else "")
        + ">"
    )
    return _element("figure", [img, _element("figcaption", caption)])


def gallery(figures: Iterable[Markup], columns: int | None = None) -> Markup:
    """Figures in a grid that wraps to the page width (``columns`` fixes their number)."""
    style = f"grid-template-columns:repeat({int(columns)},minmax(0,1fr))" if columns else None
    return _element("div", list(figures), class_="gallery", style=style)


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
img.pixelated { image-rendering: pixelated; }
figcaption { color: var(--muted); font-size: .86rem; margin-top: .3rem; max-width: 90ch; }
.gallery { display: grid; grid-template-columns: repeat(auto-fill, minmax(210px, 1fr)); gap: 0 16px; }
.gallery figure img { width: 100%; }
header .meta { color: var(--muted); font-size: .9rem; max-width: none; }
@media print { main { max-width: none; } h2 { break-before: auto; } figure, table { break-inside: avoid; } }
"""


def page(title, parts: Iterable, subtitle=None, lang: str = "en") -> str:
    """One complete, self-contained HTML document.

    ``title`` heads the page (and names the browser tab); ``subtitle`` is a
    line under it (provenance: when, what, where).  ``parts`` are the
    sections, tables and figures, in order.
    """
    header = [heading(title, 1)] + ([_element("p", subtitle, class_="meta")] if subtitle is not None else [])
    body = _element("main", [_element("header", header), *parts])
    return (
        "<!DOCTYPE html>\n"
        f'<html lang="{escape(lang)}">\n<head>\n<meta charset="utf-8">\n'
        '<meta name="viewport" content="width=device-width, initial-scale=1">\n'
        # Nothing may load from anywhere but the page's own folder (and data: images).
        "<meta http-equiv=\"Content-Security-Policy\" content=\"default-src 'none'; img-src 'self' data:; "
        "style-src 'unsafe-inline'\">\n"
        f"<title>{escape(title)}</title>\n<style>{STYLE}</style>\n</head>\n<body>\n{body}\n</body>\n</html>\n"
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
