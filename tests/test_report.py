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
