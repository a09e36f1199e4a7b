"""cgfs.report: pages that load nothing from elsewhere and show every text as text (no Mitsuba needed)."""

import re

import numpy as np
import pytest

import cgfs
from cgfs import report

HOSTILE = '<script>alert("x")</script><img src=x onerror=alert(1)> & "quotes" \'single\''


def _page_with_everything(tmp_path, text=HOSTILE):
    cgfs.write_png(tmp_path / "img.png", np.zeros((4, 6, 3), dtype=np.uint8))
    (tmp_path / "plots").mkdir()
    plot = report.plot(tmp_path / "plots" / "line.svg", lambda fig: fig.add_subplot().plot([1, 2], [3, 4]))
    return report.page(
        text,
        [
            report.section(
                text,
                [
                    report.paragraph(text, " ", report.number(0.5, "s")),
                    report.note(text),
                    report.table(
                        [text, "value"],
                        [[text, 1.5], [report.Cell(text, passed=False), report.status(True)]],
                        caption=text,
                    ),
                    report.figure("img.png", text, alt=text),
                    report.figure(plot.relative_to(tmp_path), text, pixelated=False),
                    report.gallery([report.figure("img.png", text, page_dir=tmp_path, embed=True)]),
                    report.bar_chart([text, "b"], [1.0, 2.0], text, text),
                    report.bar_chart([text], [3.0], text, text, horizontal=True),
                    report.histogram([0.5], 0.0, 1.0, 5, text, text),
                    report.code(text),
                ],
                anchor=text,
            ),
        ],
        subtitle=text,
    )


def test_no_text_becomes_markup(tmp_path):
    document = _page_with_everything(tmp_path)
    assert "<script" not in document.lower()
    assert "<img src=x" not in document
    assert '"quotes"' not in document and "'single'" not in document  # no attribute can be left either
    assert document.count("&lt;script&gt;") >= 8
    tags = set(re.findall(r"<([a-zA-Z0-9]+)", document))
    assert tags <= {
        "html",
        "head",
        "meta",
        "title",
        "style",
        "body",
        "main",
        "header",
        "h1",
        "h2",
        "p",
        "span",
        "section",
        "div",
        "table",
        "caption",
        "thead",
        "tbody",
        "tr",
        "th",
        "td",
        "figure",
        "img",
        "figcaption",
        "code",
        "svg",
        "line",
        "rect",
        "text",
        "tspan",
    }


def test_the_page_is_self_contained(tmp_path):
    document = _page_with_everything(tmp_path)
    addresses = report.referenced_files(document)
    assert addresses  # the figures are found
    for address in addresses:
        assert not report.is_external(address), address
        if not address.startswith(("data:", "#")):
            assert (tmp_path / address).is_file(), address
    assert any(a.startswith("data:image/png;base64,") for a in addresses)
    assert "Content-Security-Policy" in document and "default-src 'none'" in document


def test_is_external_catches_what_would_load_from_elsewhere():
    for address in (
        "https://cdn.example/x.js",
        "//host/x.png",
        "/etc/passwd",
        "../outside.png",
        "file:///x.png",
        "javascript:alert(1)",
    ):
        assert report.is_external(address), address
    for address in ("figures/a.png", "#summary", "data:image/png;base64,AAAA", "a%20b.png"):
        assert not report.is_external(address), address


def test_figures_refuse_paths_outside_the_page_folder(tmp_path):
    with pytest.raises(ValueError, match="page's folder"):
        report.figure("../x.png", "caption")
    with pytest.raises(ValueError):
        report.figure(tmp_path / "x.png", "caption")  # absolute, with no page folder to make it relative to


def test_numbers_carry_units_and_read_well():
    assert report.number(12.3456, "s") == '<span class="num">12.35\u00a0s</span>'
    assert "10\u207b\u2076" in report.number(1e-6)
    assert report.number(None) == '<span class="num">\u2013</span>'
    assert report.number(float("nan")) == '<span class="num">\u2013</span>'
    assert report.number(23830) == '<span class="num">23\u200930</span>'.replace("23\u200930", "23\u2009830")


def test_table_styles_pass_and_fail(tmp_path):
    table = report.table(["a"], [[report.Cell("ok", passed=True)], [report.Cell("no", passed=False)], [3.5]])
    assert '<td class="pass">ok</td>' in table
    assert '<td class="fail">no</td>' in table
    assert '<td class="num"><span class="num">3.5</span></td>' in table


def test_plot_writes_a_reproducible_file(tmp_path):
    def draw(fig):
        fig.add_subplot().plot([0, 1, 2], [1, 0, 1])

    first = report.plot(tmp_path / "a.svg", draw).read_bytes()
    second = report.plot(tmp_path / "b.svg", draw).read_bytes()
    assert first == second and b"<svg" in first
    assert b"http://" not in first.replace(b"http://www.w3.org", b"").replace(b"http://purl.org", b"").replace(
        b"http://creativecommons.org", b""
    ).replace(b"http://matplotlib.org", b"")
    assert report.plot(tmp_path / "c.png", draw).read_bytes().startswith(b"\x89PNG")
    with pytest.raises(ValueError):
        report.plot(tmp_path / "d.gif", draw)


def test_write_page_is_atomic_and_utf8(tmp_path):
    path = report.write_page(tmp_path / "page.html", report.page("Ünïcode \u2265", []))
    assert "Ünïcode \u2265" in path.read_text(encoding="utf-8")
    assert [p.name for p in tmp_path.iterdir()] == ["page.html"]


def test_links_stay_within_the_page_and_its_folder():
    assert report.link(HOSTILE, "#" + report.anchor_id(HOSTILE)).startswith('<a href="#script-alert-x-script-img-src-x')
    assert report.link("figures", "scene/a.png") == '<a href="scene/a.png">figures</a>'
    for href in ("https://example.com", "javascript:alert(1)", "//host/x", "../up.html"):
        with pytest.raises(ValueError):
            report.link("x", href)


def _bars(chart: str) -> list[tuple[float, float, str]]:
    """(height, width, tooltip) of each bar of a chart."""
    return [(float(h), float(w), t) for w, h, t in re.findall(
        r'<rect [^>]*width="([0-9.]+)" height="([0-9.]+)"[^>]*><title>([^<]*)</title>', chart)]  # fmt: skip


def test_a_histogram_counts_each_value_once_in_its_bin():
    chart = report.histogram([0.0, 0.5, 1.0, 1.99, 2.5, 4.0, 4.5, -1.0], 0.0, 4.0, 4, "caption", "score")
    bars = _bars(chart)
    # [0, 1) holds 0 and 0.5; the last bin holds its right end; 4.5 and -1 are outside
    assert [t for _, _, t in bars] == ["[0, 1): 2", "[1, 2): 2", "[2, 3): 1", "[3, 4]: 1"]
    heights = [h for h, _, _ in bars]
    assert heights[0] == heights[1] == 2 * heights[2] == 2 * heights[3] > 0
    assert chart == report.histogram([0.0, 0.5, 1.0, 1.99, 2.5, 4.0, 4.5, -1.0], 0.0, 4.0, 4, "caption", "score")
    assert chart.startswith("<figure><svg") and "<figcaption>caption</figcaption>" in chart
    with pytest.raises(ValueError):
        report.histogram([1.0], 1.0, 1.0, 4, "c", "x")


def test_bars_are_as_long_as_their_values_and_labels_wrap_or_shorten():
    names = ["closest_intersection", "reflect_ray", "a", "b", "c"]
    vertical = report.bar_chart(names, [0.25, 1.0, 0, 0, 0], "c", "share", top=1.0, percent=True)
    (short, _, first), (tall, _, second), *_ = _bars(vertical)
    assert tall == pytest.approx(4 * short, abs=0.2) and (first, second) == (
        "closest_intersection: 25%", "reflect_ray: 100%")  # fmt: skip
    assert ">closest_<tspan " in vertical  # five to a chart: the long name wraps after its underscore
    assert "reflect_ray<" in vertical  # and a short one does not
    horizontal = report.bar_chart(["cl-shadow-t-min-zero", "x" * 200], [3, 1], "c", "submissions", horizontal=True)
    (_, long_bar, tip), (_, short_bar, _) = _bars(horizontal)
    assert long_bar == pytest.approx(3 * short_bar, abs=0.2) and tip == "cl-shadow-t-min-zero: 3"
    assert "x" * 200 not in horizontal.replace("<title>" + "x" * 200, "")  # shortened on the chart, whole in its tip
    assert "\u2026" in horizontal
    with pytest.raises(ValueError):
        report.bar_chart(["a"], [1.0, 2.0], "c", "x")
