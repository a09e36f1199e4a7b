"""The cross-check's subcommands: ``cgfs reference``, ``compare``, ``conform`` and ``report``.

:func:`register` adds them to the ``cgfs`` parser.  Importing this module
loads neither Mitsuba nor Dr.Jit; each handler does, when it runs, after
choosing a variant safely (:mod:`cgfs.reference.variants`).  Handlers return
the exit status and raise :class:`~cgfs.errors.CgfsError` for user errors,
which the ``cgfs`` entry point prints as one line (exit status 2).

Exit status of ``cgfs conform``: 0 when every feature passes, 1 when some
feature fails its threshold, 2 for bad input.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from cgfs.cliargs import Limit, add_render_flags, limited, options_from_flags, scene_from_flags, size_at_least
from cgfs.errors import CgfsError
from cgfs.files import check_output, check_output_folder, staged_folder
from cgfs.words import plural

#: Default canvas side of ``cgfs conform`` (square): large enough for SSIM
#: and silhouettes to mean something, small enough for a quick run.
CONFORM_SIDE = 200
#: Smallest canvas side SSIM's 7 x 7 window accepts (``compare.MIN_SSIM_SIDE``;
#: not imported from there, which would load scikit-image for ``--help``).
MIN_CONFORM_SIDE = 7
#: Samples per pixel accepted by ``--spp``: Mitsuba counts them in 32 bits.
SPP = Limit(1, 1 << 20, whole=True)
#: Samples Mitsuba takes in one pass at most (width x height x spp).
MAX_SAMPLES = (1 << 32) - 1

REFERENCE_EPILOG = """\
examples:
  cgfs reference scene.toml -o matched.png
  cgfs reference scene.toml --mode physical --spp 256 -o physical.png
  cgfs reference scene.toml --export-xml scene.xml --size 300x300"""

CONFORM_EPILOG = """\
Writes DIR/conformance.json (see docs/conformance.md), the figures, and
DIR/report.html, the same results as a page to read in a browser.
Exit status 0: every feature passed; 1: some feature failed; 2: bad input.

examples:
  cgfs conform --out results
  cgfs conform chapters/04-shadows-and-reflections/scenes/book-online.toml --out results --size 300x300"""


REPORT_EPILOG = """\
examples:
  cgfs report results/conformance.json
  cgfs report results/conformance.json -o ~/conformance-report.html   # elsewhere: figures embedded"""

#: What ``cgfs reference`` says when asked for an interval convention.
INTERVAL_NOTE = (
    "cgfs reference: note: --interval {interval} cannot change the Mitsuba image: Mitsuba decides in float32 "
    "whether a root on a ray's bound counts (the conventions differ only for roots exactly on t_min or t_max)"
)


def register(subparsers) -> None:
    """Add ``reference``, ``compare``, ``conform`` and ``report`` to an ``add_subparsers()`` result."""
    p = subparsers.add_parser(
        "reference",
        help="render a scene with Mitsuba 3 (matched or physical mode)",
        description="Render a scene file with Mitsuba 3: 'matched' reproduces the chapter's light model, "
        "'physical' uses stock plugins only.",
        epilog=REFERENCE_EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("scene", metavar="SCENE", type=Path, help="scene file (.toml)")
    p.add_argument("-o", "--output", metavar="OUT.png", type=Path, help="where to write (default: <scene>-<mode>.png)")
    p.add_argument("--mode", choices=("matched", "physical"), default="matched", help="default: matched")
    add_render_flags(p, interval_help="accepted as by 'cgfs render', but Mitsuba's queries cannot honour it "
                     "(a note says so)")
    p.add_argument("--spp", metavar="N", type=limited(SPP), help="samples per pixel (physical mode; default 64)")
    p.add_argument("--export-xml", metavar="OUT.xml", type=Path, help="also write the Mitsuba scene as XML")
    p.set_defaults(func=run_reference)

    p = subparsers.add_parser(
        "compare",
        help="SSIM and a difference heatmap of two PNG images",
        description="Compare two images of the same size: SSIM (scikit-image, channel_axis=2, data_range=255) "
        "and difference statistics; optionally write a heatmap of |A - B|.",
    )
    p.add_argument("first", metavar="A.png", type=Path)
    p.add_argument("second", metavar="B.png", type=Path)
    p.add_argument("--heatmap", metavar="OUT.png", type=Path, help="write the per-pixel difference as a heat image")
    p.set_defaults(func=run_compare)

    p = subparsers.add_parser(
        "conform",
        help="per-feature conformance of cgfs against Mitsuba 3",
        description="Check cgfs against Mitsuba 3 feature by feature (matched SSIM, shadows, acne, "
        "epsilon sweep, reflections, geometry, physical differences, and each chapter's own: flat colours, "
        "lighting terms, the turned camera).",
        epilog=CONFORM_EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument(
        "scenes", metavar="SCENE", type=Path, nargs="*", help="scene files (default: every chapter's shipped scenes)"
    )
    p.add_argument("--out", metavar="DIR", type=Path, required=True, help="folder for conformance.json and figures")
    p.add_argument(
        "--size",
        metavar="WxH",
        type=size_at_least(MIN_CONFORM_SIDE),
        help=f"canvas size (default {CONFORM_SIDE}x{CONFORM_SIDE}; each side at least {MIN_CONFORM_SIDE})",
    )
    p.set_defaults(func=run_conform)

    p = subparsers.add_parser(
        "report",
        help="rebuild the HTML page of a conformance run",
        description="Build report.html from the conformance.json that 'cgfs conform' wrote: summary table, "
        "figures with captions, plots.",
        epilog=REPORT_EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("document", metavar="conformance.json", type=Path)
    p.add_argument("-o", "--output", metavar="OUT.html", type=Path, help="default: report.html beside the JSON")
    p.set_defaults(func=run_report)


# ---- handlers ----


def require(*modules: str) -> None:
    """A one-line error when the cross-check's optional packages are not installed."""
    import importlib.util

    missing = [m for m in modules if importlib.util.find_spec(m) is None]
    if missing:
        raise CgfsError(f"the Mitsuba cross-check needs {', '.join(missing)}, which this install lacks: "
                        "pip install 'cgfs[reference]'")


def run_reference(args) -> int:
    """``cgfs reference``: render with Mitsuba, write the PNG (and the XML)."""
    require("mitsuba", "drjit")
    from cgfs.memory import check_render_memory
    from cgfs.model import describe
    from cgfs.scenefile import load_scene

    scene = scene_from_flags(load_scene(args.scene), args)
    options = options_from_flags(scene, args)
    output = args.output if args.output is not None else Path(f"{scene.name}-{args.mode}.png")
    check_output(output, ".png", inputs=[args.scene])
    if args.export_xml is not None:
        check_output(args.export_xml, ".xml", inputs=[args.scene, output])
    if args.spp is not None and args.mode != "physical":
        raise CgfsError("--spp applies to --mode physical only (the matched mode traces one ray per pixel)")
    if args.mode == "physical" and (args.lighting is not None or args.shadows is not None):
        raise CgfsError("--lighting and --shadows apply to --mode matched only (stock Mitsuba lights, and shadows, "
                        "as physics does)")
    from .physical import DEFAULT_SPP  # no Mitsuba import yet

    _check_samples(options.width, options.height, (args.spp or DEFAULT_SPP) if args.mode == "physical" else 1)
    check_render_memory(options.width, options.height, len(scene.spheres), args.mode)  # the canvas, at least
    from . import translate
    from .variants import activate

    variant = activate()
    if args.interval is not None:
        print(INTERVAL_NOTE.format(interval=args.interval), file=sys.stderr)
    if args.mode == "matched":
        from .matched import integrator_dict, render_matched

        rendering = render_matched(scene, options)
        mitsuba_dict = translate.scene_dict(scene, options, integrator_dict(scene, options))
        spp = 1
    else:
        from .physical import DEFAULT_SPP, physical_scene_dict, render_physical

        spp = args.spp or DEFAULT_SPP
        rendering = render_physical(scene, options, spp=spp)
        mitsuba_dict = physical_scene_dict(scene, options, spp=spp)
    path = rendering.save(output)
    if args.export_xml is not None:
        translate.export_xml(mitsuba_dict, args.export_xml)
    xml_note = f", scene XML {args.export_xml}" if args.export_xml is not None else ""
    model = describe(scene, options) if args.mode == "matched" else f"r={options.recursion_depth}"
    print(
        f"wrote {path} ({options.width}x{options.height}, {args.mode} mode, {variant}, "
        f"{model}, {spp} spp, {rendering.seconds:.2f} s{xml_note})"
    )
    return 0


def _check_samples(width: int, height: int, spp: int) -> None:
    """Refuse up front a render Mitsuba cannot take in one pass."""
    if width * height * spp > MAX_SAMPLES:
        raise CgfsError(
            f"{width}x{height} at {spp} spp is {width * height * spp:,} samples, more than Mitsuba's "
            f"{MAX_SAMPLES:,} in one pass; lower --spp or --size"
        )


def run_compare(args) -> int:
    """``cgfs compare``: SSIM and difference statistics; optional heatmap."""
    require("skimage")
    from cgfs.canvas import write_png

    from . import compare

    if args.heatmap is not None:
        check_output(args.heatmap, ".png", inputs=[args.first, args.second])
    first, second = compare.read_image(args.first), compare.read_image(args.second)
    result = compare.compare_images(first, second, (str(args.first), str(args.second)))
    if args.heatmap is not None:
        write_png(args.heatmap, compare.difference_heatmap(first, second))
    print(
        f"SSIM {result.ssim:.6f}; max |A-B| {result.max_abs_difference}, mean {result.mean_abs_difference:.4f}, "
        f"{100 * result.share_differing:.3f}% of pixels differ"
        + (f"; heatmap {args.heatmap}" if args.heatmap is not None else "")
    )
    return 0


def run_conform(args) -> int:
    """``cgfs conform``: every feature of every scene; 0 all pass, 1 some fail."""
    require("mitsuba", "drjit", "skimage")
    from cgfs.chapters import CHAPTERS_DIR, every_shipped_scene
    from cgfs.options import resolve_options
    from cgfs.scenefile import load_scene

    paths = list(args.scenes) or every_shipped_scene()
    if not paths:
        raise CgfsError(f"no scenes given and none found in {CHAPTERS_DIR} (is the cgfs install complete?)")
    scenes = [(str(path), load_scene(path)) for path in paths]  # all validated before anything is written
    names = [scene.name for _, scene in scenes]
    duplicate = next((n for n in names if names.count(n) > 1), None)
    if duplicate:
        raise CgfsError(f"two scenes are named {duplicate!r}; their figures would overwrite each other")
    width, height = args.size if args.size else (CONFORM_SIDE, CONFORM_SIDE)

    def options_for(scene):
        return resolve_options(scene, width=width, height=height)

    out = check_output_folder(args.out)

    from .variants import activate

    activate()
    from .conformance import run_conformance

    with staged_folder(out, last="conformance.json") as staging:  # an interruption leaves the old report whole
        document = run_conformance(scenes, options_for, staging)
    failed = [
        f"{scene}/{feature}"
        for scene, entry in document["scenes"].items()
        for feature, result in entry["features"].items()
        if not result["pass"]
    ]
    verdict = "all features pass" if not failed else f"{len(failed)} failed: {', '.join(failed)}"
    print(
        f"wrote {out / 'conformance.json'} and {out / 'report.html'} "
        f"({plural(len(scenes), 'scene')}, {document['variant']}, {document['seconds']:.1f} s): {verdict}"
    )
    return 0 if not failed else 1


def run_report(args) -> int:
    """``cgfs report``: the HTML page of a conformance run, from its JSON."""
    from .report import default_page_path, write_report
    from .schema import load_document

    output = check_output(args.output if args.output is not None else default_page_path(args.document), ".html")
    document = load_document(args.document)
    path = write_report(document, output, figures_dir=args.document.parent)
    print(f"wrote {path}")
    return 0
