"""The conformance report: ``conformance.json`` as a page an instructor or reviewer reads.

:func:`build_report` turns the document :func:`~cgfs.reference.conformance.run_conformance`
writes into one self-contained HTML page, made of :mod:`cgfs.report`'s parts:
a summary table (scene x feature, pass or fail, the value against its
threshold), then per scene and feature the numbers with their units, the
figures with captions that say how to read them, and matplotlib plots of
the epsilon sweep and of reflection convergence.  ``cgfs conform --out DIR``
writes ``DIR/report.html``; ``cgfs report DIR/conformance.json`` rebuilds it.

Figures are linked by relative path when the page lies in the report
folder (or above them); a page written elsewhere embeds them.  Plots are
written beside the page, in ``plots/``.  Nothing reads Mitsuba here.

Why one file of 570-odd lines: it is one page, and the builder's methods are
its parts in reading order (the summary, then each chapter, scene and
feature); each feature's words are one entry of :data:`SECTIONS`, as each
feature is one entry of :data:`~cgfs.reference.conformance.FEATURES`.
"""

from __future__ import annotations

import os
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from cgfs import report as html
from cgfs.model import CHAPTER_TITLES

#: Captions of the plots across the scenes.
SWEEP_PLOT_CAPTION = (
    "The epsilon sweep, every scene. Left: acne, the share of hit pixels that cgfs shadows although they see the "
    "light (points shadowing themselves). Right: lost shadows, the share cgfs lights although something blocks the "
    "light within epsilon |L| of the point. Log axes: the leftmost tick is epsilon = 0, the dotted line the "
    "chapter's 0.001, and a line stops where its share is 0."
)
CONVERGENCE_PLOT_CAPTION = (
    "Reflection convergence, every scene: how much cgfs's image changes when the recursion limit goes from r \u2212 1 "
    "to r. Left: mean absolute change in 8-bit levels (log axis); right: the share of pixels that change at all."
)
COMPARISON_SIGNS = {">=": "\u2265", "<=": "\u2264"}


def write_report(document: dict, page_path: Path, figures_dir: Path | None = None) -> Path:
    """Build the page for ``document`` and write it (and its plots) at ``page_path``, atomically.

    ``figures_dir`` is the folder the document's image paths are relative to
    (default: the page's folder).
    """
    page_path = Path(page_path)
    page_dir = page_path.parent if str(page_path.parent) else Path(".")
    builder = _Builder(document, page_dir.resolve(), Path(figures_dir or page_dir).resolve())
    return html.write_page(page_path, builder.page())


class _Builder:
    def __init__(self, document: dict, page_dir: Path, figures_dir: Path):
        self.document = document
        self.page_dir = page_dir
        self.figures_dir = figures_dir

    # ---- figures and plots ----

    def _figure(self, entry: dict, width: int | None = None):
        """A figure of the document (``{"path", "caption"}``), linked or embedded."""
        source = (self.figures_dir / entry["path"]).resolve()
        try:
            relative = source.relative_to(self.page_dir)
        except ValueError:
            return html.figure(source, entry.get("caption", ""), embed=True, width=width)
        return html.figure(relative, entry.get("caption", ""), width=width)

    def _figures(self, name: str, feature: dict) -> dict:
        """The feature's figures by stem (``geometry_differences.png`` -> ``differences``)."""
        entries = feature.get("figures") or [{"path": p, "caption": ""} for p in feature.get("images", [])]
        found = {}
        for entry in entries:
            stem = Path(entry["path"]).stem
            found[stem[len(name) + 1 :] if stem.startswith(name + "_") else stem] = entry
        return found

    def _plot(self, name: str, draw, caption: str):
        path = self.page_dir / "plots" / f"{name}.svg"
        path.parent.mkdir(exist_ok=True)
        html.plot(path, draw, size=(10.0, 3.6))
        return html.figure(path.relative_to(self.page_dir), caption, pixelated=False)

    # ---- the page ----

    def page(self) -> str:
        doc = self.document
        scenes = doc["scenes"]
        verdict = html.status(
            bool(doc.get("passed")), "all features pass" if doc.get("passed") else "some features fail"
        )
        subtitle = html.Markup(
            f"{verdict} \u00b7 {len(scenes)} scene{'s' if len(scenes) != 1 else ''} \u00b7 Mitsuba "
            f"{html.escape(doc.get('mitsuba_version', '?'))}, variant {html.code(doc.get('variant', '?'))} \u00b7 "
            f"{html.number(doc.get('seconds'), 's', 3)} \u00b7 created {html.escape(doc.get('created_utc', '?'))}"
        )
        parts = [self._summary(), self._plots()]
        for chapter, names in _by_chapter(scenes).items():
            sections = [self._scene(name, scenes[name]) for name in names]
            parts.append(html.section(_chapter_title(chapter), sections, anchor=html.anchor_id(f"chapter-{chapter}")))
        return html.page("cgfs against Mitsuba 3: conformance", parts, subtitle=subtitle)

    def _summary(self):
        scenes = self.document["scenes"]
        features = list(dict.fromkeys(f for entry in scenes.values() for f in entry["features"]))
        rows = []
        for name in [name for names in _by_chapter(scenes).values() for name in names]:
            entry = scenes[name]
            row = [_chapter_title(_chapter_of(entry)), html.link(name, "#" + html.anchor_id(name))]
            for feature in features:
                result = entry["features"].get(feature)
                if result is None:
                    row.append("\u2013")
                    continue
                row.append(
                    html.Cell(
                        html.Markup(f"{_badge(result)}<br>{_value_against_threshold(result)}"),
                        passed=result["pass"] if result.get("applicable", True) else None,
                    )
                )
            rows.append(row)
        header = ["chapter", "scene"] + [_section_of(f).title for f in features]
        explain = html.note(
            "Each cell: the verdict, then the feature's value against its threshold. The metric of each feature is "
            "stated in its section below; shares are of the pixels a feature compares."
        )
        items = [
            html.Markup(
                f"<li>{html.link(n, '#' + html.anchor_id(n))} ({html.escape(Path(e.get('file', '')).name)})</li>"
            )
            for n, e in scenes.items()
        ]
        nav = html.Markup(f"<nav><ul>{''.join(items)}</ul></nav>")
        return html.section("Summary", [html.table(header, rows), explain, nav])

    def _scene(self, name: str, entry: dict):
        width, height = entry.get("size", ["?", "?"])
        parts = [
            html.paragraph(
                "Scene file ",
                html.code(entry.get("file", "?")),
                f", rendered at {width} \u00d7 {height} pixels, ",
                f"{entry.get('interval', '?')} interval convention.",
            )
        ]
        for feature, result in entry["features"].items():
            parts.append(self._feature(name, feature, result))
        return html.section(f"Scene {name}", parts, level=3, anchor=html.anchor_id(name))

    def _feature(self, scene: str, feature: str, result: dict):
        section = _section_of(feature)
        title, intro = section.title, section.intro
        parts = [html.paragraph(intro)] if intro else []
        if not result.get("applicable", True):
            parts.append(html.paragraph(html.status(None), " ", result.get("details", {}).get("not_applicable", "")))
            return html.section(html.Markup(f"{html.escape(title)} {html.status(None)}"), parts, level=4)
        parts.append(
            html.paragraph(
                "Metric: ",
                result.get("metric", ""),
                ". Value ",
                _value_against_threshold(result),
                " ",
                html.status(result["pass"]),
                f" (checked in {result.get('seconds', 0):.2f} s).",
            )
        )
        if result.get("requires"):
            parts.append(
                html.paragraph(
                    "Also required: ",
                    html.Markup(
                        ", ".join(
                            f"{html.escape(k.replace('_', ' '))} {html.status(bool(v), 'yes' if v else 'no')}"
                            for k, v in result["requires"].items()
                        )
                    ),
                )
            )
        details = result.get("details", {})
        figures = self._figures(feature, result)
        parts += section.body(self, details, figures) if section.body else self._gallery(figures.values())
        heading = html.Markup(f"{html.escape(title)} {html.status(result['pass'])}")
        return html.section(heading, parts, level=4, anchor=html.anchor_id(f"{scene}-{feature}"))

    def _gallery(self, entries, columns=None, width=None):
        entries = list(entries)
        return [html.gallery([self._figure(e, width) for e in entries], columns)] if entries else []

    # ---- per feature ----

    def _matched(self, details, figures):
        rows = [
            [
                r,
                e["ssim"],
                e["max_abs_difference"],
                html.number(e["mean_abs_difference"], "levels"),
                html.number(100 * e["share_differing"], "%", 3),
                html.number(100 * e["differing_on_silhouettes"], "%", 3),
                html.number(e["render_seconds"], "s", 2),
            ]
            for r, e in details.get("per_recursion_depth", {}).items()
        ]
        header = [
            "r",
            "SSIM",
            "max |\u0394| (levels)",
            "mean |\u0394|",
            "pixels differing",
            "of those on silhouettes",
            "Mitsuba render",
        ]
        legend = html.note("Panels: ", details.get("figure_panels", ""), ".")
        return [html.table(header, rows, compact=True), legend] + self._gallery(figures.values(), columns=2)

    def _shadows(self, details, figures):
        legend = html.note("Masks: ", details.get("figure_colours", ""), "; black: no common hit.")
        return [_light_table(details.get("per_light", {})), legend] + self._gallery(figures.values(), columns=4)

    def _shadow_acne(self, details, figures):
        parts = []
        for convention in ("closed", "open"):
            if convention in details:
                parts.append(html.heading(f"{convention.capitalize()} interval, t_min = 0", 4))
                parts.append(_light_table(details[convention]["per_light"], agreement="disagreement"))
        parts.append(
            html.paragraph(
                "The closed and open acne images differ on ",
                html.number(100 * details.get("image_pixels_differing_open_vs_closed", 0.0), "%", 3),
                " of the pixels.",
            )
        )
        renders = figures.pop("renders_closed_open", None)
        legend = html.note("Masks: ", details.get("figure_colours", ""), "; black: no common hit.")
        return (
            parts + ([self._figure(renders)] if renders else []) + [legend] + self._gallery(figures.values(), columns=4)
        )

    def _plots(self):
        """The two plots, every scene in each: the epsilon sweep and reflection convergence."""
        sweeps = {
            name: e["features"]["epsilon_sweep"]["details"].get("table", [])
            for name, e in self.document["scenes"].items()
            if e["features"].get("epsilon_sweep", {}).get("applicable", False)
        }
        convergence = {
            name: e["features"]["reflections"]["details"].get("convergence", [])
            for name, e in self.document["scenes"].items()
            if e["features"].get("reflections", {}).get("applicable", False)
        }
        parts = []
        if sweeps:
            parts.append(
                self._plot(
                    "epsilon_sweep",
                    lambda fig: _draw_sweep(fig, sweeps),
                    SWEEP_PLOT_CAPTION,
                )
            )
        if convergence:
            parts.append(
                self._plot(
                    "reflections_convergence",
                    lambda fig: _draw_convergence(fig, convergence),
                    CONVERGENCE_PLOT_CAPTION,
                )
            )
        return html.section("Across the scenes", parts, anchor="plots") if parts else html.Markup("")

    def _epsilon_sweep(self, details, figures):
        table = details.get("table", [])
        rows = [
            [
                html.number(row["epsilon"]),
                html.number(100 * row["false_shadow"], "%", 3),
                html.number(100 * row["false_light"], "%", 3),
            ]
            for row in table
        ]
        panels = [figures[k] for k in sorted((k for k in figures if k.startswith("eps")), key=lambda k: int(k[3:]))]
        legend = html.note(
            "Panels: ",
            details.get("figure_panels", ""),
            ". The plot of all scenes is under ",
            html.link("Across the scenes", "#plots"),
            ".",
        )
        table = html.table(["shadow epsilon", "acne (false shadow)", "lost shadow (false light)"], rows, compact=True)
        return [table, legend] + self._gallery(panels, columns=4)

    def _reflections(self, details, figures):
        rows = details.get("convergence", [])
        ssim = details.get("ssim_per_recursion_depth", {})
        ssim_table = html.table(["r"] + list(ssim), [["SSIM(cgfs, matched)"] + list(ssim.values())], compact=True)
        convergence = html.table(
            ["from r", "to r", "mean |\u0394|", "max |\u0394|", "pixels changed", "SSIM"],
            [
                [
                    row["from"],
                    row["to"],
                    html.number(row["mean_abs_difference"], "levels"),
                    html.number(row["max_abs_difference"], "levels"),
                    html.number(100 * row["share_pixels_changed"], "%", 3),
                    row["ssim"],
                ]
                for row in rows
            ],
            caption="Convergence: cgfs's image at r against r + 1 (plotted under Across the scenes).",
            compact=True,
        )
        renders = [figures[k] for k in figures if k.startswith("cgfs_r")]
        changes = [figures[k] for k in figures if k.startswith("change_")]
        legend = html.note("Figures: ", details.get("figure_panels", ""), ".")
        return [ssim_table, convergence, legend] + self._gallery(renders, columns=3) + self._gallery(changes, columns=3)

    def _geometry(self, details, figures):
        rows = [
            ["same sphere hit", html.number(100 * details.get("id_agreement", 0), "%", 5)],
            [
                "same depth where the same sphere is hit",
                html.number(100 * details.get("depth_agreement_where_same_hit", 0), "%", 5),
            ],
            ["largest relative depth error", html.number(details.get("max_relative_depth_error"))],
            [
                "differences lying on silhouettes",
                html.number(100 * details.get("differences_on_silhouettes", 0), "%", 4),
            ],
        ]
        return [html.table(["measure", "value"], rows, compact=True)] + self._gallery(figures.values())

    def _physical(self, details, figures):
        rows = [
            [
                name,
                study["claim"],
                study["metric"],
                html.number(study["value"]),
                study["expected"],
                html.Cell(html.status(study["holds"], "holds" if study["holds"] else "fails"), passed=study["holds"]),
            ]
            for name, study in details.get("differences", {}).items()
        ]
        intro = html.paragraph(
            "SSIM of stock Mitsuba against cgfs: ",
            html.number(details.get("ssim_vs_cgfs")),
            f" (reported, no threshold), path tracing with max_depth {details.get('max_depth', '?')} at "
            f"{details.get('spp', '?')} samples per pixel. Ambient light: {details.get('ambient', '?')}.",
        )
        table = html.table(["difference", "claim", "metric", "value", "expected", "holds"], rows)
        return [intro, table] + self._gallery(figures.values(), columns=2)

    def _flat_colors(self, details, figures):
        rows = [
            ["pixels identical", html.number(100 * details.get("pixels_identical", 0), "%", 5)],
            ["pixels differing", details.get("pixels_differing")],
            ["of those on silhouettes", html.number(100 * details.get("differing_on_silhouettes", 0), "%", 4)],
            ["colours in Mitsuba's image", details.get("mitsuba_colours")],
        ]
        legend = html.note("Panels: ", details.get("figure_panels", ""), ".")
        return [html.table(["measure", "value"], rows, compact=True), legend] + self._gallery(figures.values())

    def _lighting_terms(self, details, figures):
        names = {"diffuse": "without highlights (listing 3-1)", "specular": "highlights alone (listing 3-2)"}
        rows = [
            [names.get(term, term), entry["pixels"], html.number(entry["median"]), html.number(entry["p99"])]
            for term, entry in details.get("terms", {}).items()
        ]
        header = ["term", "pixels compared", "median relative difference", "99th percentile"]
        legend = html.note("Panels: ", details.get("figure_panels", ""), ".")
        return [html.table(header, rows, compact=True), legend] + self._gallery(figures.values(), columns=2)

    def _camera(self, details, figures):
        ssim, differing = details.get("ssim", {}), details.get("pixels_differing", {})
        labels = {"cgfs_vs_framed": "cgfs's turned camera", "sensor_vs_framed": "Mitsuba's sensor with the matrix"}
        rows = [[labels.get(k, k), ssim[k], differing.get(k)] for k in ssim]
        matrix = "; ".join(", ".join(f"{c:g}" for c in row) for row in details.get("rotation", []))
        intro = html.paragraph(
            "Camera at ",
            html.code(", ".join(f"{c:g}" for c in details.get("camera_position", []))),
            ", rotation (rows) ",
            html.code(matrix),
            ", used as written: its rows are off orthonormal by up to ",
            html.number(details.get("deviation_from_orthonormal")),
            "; the sensor Mitsuba built holds it to ",
            html.number(details.get("sensor_matrix_error")),
            ".",
        )
        table = html.table(["turned camera", "SSIM against the turned scene", "pixels differing"], rows, compact=True)
        legend = html.note("Panels: ", details.get("figure_panels", ""), ".")
        return [intro, table, legend] + self._gallery(figures.values(), columns=2)


@dataclass(frozen=True)
class FeatureSection:
    """How one feature is shown: its title, what it shows in a sentence, and the tables of its details."""

    title: str
    intro: str = ""
    #: ``body(builder, details, figures)``: the feature's tables and figures; ``None``: its figures alone
    body: Callable | None = None


#: Every feature the page knows, in one place: title, introduction and body.
SECTIONS = {
    "matched": FeatureSection(
        "Matched reference",
        "The chapter's light model implemented as a Mitsuba integrator, against cgfs.",
        _Builder._matched,
    ),
    "shadows": FeatureSection(
        "Shadows",
        "Per light: which primary hits see it, cgfs's shadow rays against Mitsuba's visibility "
        "queries, at the chapter's epsilon 0.001.",
        _Builder._shadows,
    ),
    "shadow_acne": FeatureSection(
        "Shadow acne",
        "The same masks with cgfs at t_min = 0: acne must show, in both interval conventions.",
        _Builder._shadow_acne,
    ),
    "epsilon_sweep": FeatureSection(
        "Epsilon sweep",
        "cgfs's shadow decisions for each shadow epsilon against exact visibility: "
        "acne at the small end, lost shadows at the large end.",
        _Builder._epsilon_sweep,
    ),
    "reflections": FeatureSection(
        "Reflections",
        "cgfs against the matched reference for recursion limits r = 0 to 5, and how much "
        "each further level changes cgfs's image.",
        _Builder._reflections,
    ),
    "geometry": FeatureSection(
        "Geometry",
        "Which sphere each primary ray hits and at which t: cgfs against Mitsuba's own float32 intersections.",
        _Builder._geometry,
    ),
    "physical": FeatureSection(
        "Physical mode",
        "Stock Mitsuba plugins only: how far the chapter's model is from light transport, "
        "each difference isolated and measured.",
        _Builder._physical,
    ),
    "flat_colors": FeatureSection(
        "Flat colours",
        "Chapter 2's TraceRay returns the colour of the sphere hit: Mitsuba's image against cgfs's, pixel for pixel.",
        _Builder._flat_colors,
    ),
    "lighting_terms": FeatureSection(
        "Lighting terms",
        "Chapter 3's ComputeLighting one term at a time: the light without highlights (listing 3-1) and the "
        "highlights alone (listing 3-2), cgfs against the matched reference.",
        _Builder._lighting_terms,
    ),
    "camera": FeatureSection(
        "Turned camera",
        "Chapter 5's camera (listing 5-1): what it sees against what an unturned camera at the origin sees of the "
        "scene moved and turned the other way.",
        _Builder._camera,
    ),
}


def _section_of(feature: str) -> FeatureSection:
    """The section of ``feature``; one the page does not know is shown by its name, with its figures."""
    return SECTIONS.get(feature) or FeatureSection(feature)


_LINE_STYLES = ("o-", "s--", "^-.", "D:", "v-", "P--")


def _sweep_x(table: list) -> tuple[list, float]:
    """Epsilons on a log axis: 0 is drawn one decade left of the smallest positive epsilon."""
    positive = [row["epsilon"] for row in table if row["epsilon"] > 0]
    zero_at = min(positive) / 10 if positive else 1e-10
    return [row["epsilon"] if row["epsilon"] > 0 else zero_at for row in table], zero_at


def _draw_sweep(fig, sweeps: dict) -> None:
    acne, lost = fig.subplots(1, 2, sharex=True)
    zero_at = None
    for style, (name, table) in zip(_LINE_STYLES * 4, sweeps.items()):
        x, zero_at = _sweep_x(table)
        for ax, key in ((acne, "false_shadow"), (lost, "false_light")):
            y = [100 * row[key] for row in table]
            ax.plot([a for a, b in zip(x, y) if b > 0], [b for b in y if b > 0], style, label=name, markersize=4)
    for ax, title in ((acne, "acne (false shadow)"), (lost, "lost shadows (false light)")):
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.axvline(0.001, color="#777", linestyle=":", linewidth=1)
        ticks = sorted(set(_sweep_x(next(iter(sweeps.values())))[0]))
        ax.set_xticks(ticks, ["0" if t == zero_at else f"{t:g}" for t in ticks], fontsize=8)
        ax.set_xlabel("shadow epsilon")
        ax.set_ylabel("share of hit pixels (%)")
        ax.set_title(title, fontsize=10)
        ax.grid(True, alpha=0.3)
    lost.legend(frameon=False, fontsize=8)


def _draw_convergence(fig, convergence: dict) -> None:
    mean, share = fig.subplots(1, 2, sharex=True)
    for style, (name, rows) in zip(_LINE_STYLES * 4, convergence.items()):
        r = [row["to"] for row in rows]
        values = [row["mean_abs_difference"] for row in rows]
        mean.plot(
            [a for a, v in zip(r, values) if v > 0], [v for v in values if v > 0], style, label=name, markersize=4
        )
        share.plot(r, [100 * row["share_pixels_changed"] for row in rows], style, label=name, markersize=4)
    if any(line.get_ydata().size for line in mean.get_lines()):
        mean.set_yscale("log")
    mean.set_ylabel("mean |\u0394| (8-bit levels)")
    share.set_ylabel("pixels changed (%)")
    for ax in (mean, share):
        ax.set_xticks(sorted({row["to"] for rows in convergence.values() for row in rows}))
        ax.set_xlabel("recursion limit r (change from r \u2212 1)")
        ax.grid(True, alpha=0.3)
    share.legend(frameon=False, fontsize=8)


def _chapter_of(entry: dict) -> int | None:
    """A scene entry's chapter, if it names one of the book's (older documents name none)."""
    chapter = entry.get("chapter")
    return chapter if isinstance(chapter, int) and chapter in CHAPTER_TITLES else None


def _by_chapter(scenes: dict) -> dict:
    """Scene names grouped by chapter (in the book's order; scenes of none last), each group in document order."""
    groups: dict = {}
    for name, entry in scenes.items():
        groups.setdefault(_chapter_of(entry), []).append(name)
    return dict(sorted(groups.items(), key=lambda item: (item[0] is None, item[0] or 0)))


def _chapter_title(chapter: int | None) -> str:
    return f"Chapter {chapter}: {CHAPTER_TITLES[chapter]}" if chapter is not None else "Scenes of no chapter"


def _badge(result: dict):
    if not result.get("applicable", True):
        return html.status(None)
    return html.status(result["pass"])


def _value_against_threshold(result: dict):
    if not result.get("applicable", True):
        return html.Markup("not applicable")
    sign = COMPARISON_SIGNS.get(result.get("comparison"), result.get("comparison", "?"))
    return html.Markup(f"{html.number(result.get('value'))} {html.escape(sign)} {html.number(result.get('threshold'))}")


def _light_table(per_light: dict, agreement: str = "agreement"):
    rows = []
    for j, entry in per_light.items():
        share = (
            entry["agreement"]
            if agreement == "agreement"
            else (1 - entry["agreement"] if entry["agreement"] is not None else None)
        )
        rows.append(
            [
                f"light {j}",
                html.number(100 * share if share is not None else None, "%", 5),
                entry["pixels"],
                entry["cgfs_lit_mitsuba_blocked"],
                entry["cgfs_blocked_mitsuba_lit"],
            ]
        )
    header = ["light", agreement, "pixels compared", "only cgfs sees it", "only Mitsuba sees it"]
    return html.table(header, rows, compact=True)


def default_page_path(json_path: Path) -> Path:
    """Where ``cgfs report`` writes unless told: ``report.html`` beside the JSON."""
    return Path(os.path.dirname(json_path) or ".") / "report.html"
