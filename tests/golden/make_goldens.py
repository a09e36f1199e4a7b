"""Make the golden canvases of tests/golden by running the book's official demos in Node.

Usage::

    python tests/golden/make_goldens.py BOOK [--out DIR] [--check]

``BOOK`` is a checkout of the book's repository (github.com/ggambetta/
computer-graphics-from-scratch): a work tree, or a bare git folder, whose
``demos/raytracer-NN.html`` pages hold the demos.  Nothing is fetched.

Each golden is one demo page's own script, run unchanged by Node with
``canvas-harness.js`` standing in for the browser's canvas; where a golden
needs a setting other than the page's default, the script then does what a
reader does with the page's control (calls its ``onClick`` / ``onchange``
handler), and nothing else.  The bytes the page hands to ``putImageData``
are saved as an RGB PNG (every pixel's alpha must be 255).

Two kinds of golden:

``made here``
    chapters 2, 3 and 5: written to ``DIR`` (default: this folder).
``kept``
    chapter 4: committed from the project's shared set (``../shared/golden/``)
    and kept byte for byte.  The script does not overwrite them; it renders
    them again and says whether their pixels are the same.

``--check`` writes nothing and compares every golden with the file in ``DIR``.
Exit status 0 when every comparison made agrees, 1 otherwise, 2 for bad input.
"""

from __future__ import annotations

import argparse
import json
import re
import shutil
import subprocess
import sys
import tempfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
HARNESS = HERE / "canvas-harness.js"


@dataclass(frozen=True)
class Golden:
    """One golden canvas: which demo page, which control (if any), and where the file comes from."""

    name: str  #: the PNG's stem in tests/golden
    chapter: str
    demo: str  #: the page, relative to the book's checkout
    setting: str  #: in words
    interaction: str = ""  #: JavaScript run after the page's script, as a reader's use of its control
    kept: bool = False  #: committed from ../shared/golden/, not written by this script


GOLDENS = (
    Golden("demo-basic", "02-basic-raytracing", "demos/raytracer-01.html", "the page as it loads"),
    Golden("demo-diffuse", "03-light", "demos/raytracer-02.html", "the page as it loads"),
    Golden("demo-specular", "03-light", "demos/raytracer-03.html", "the page as it loads"),
    Golden("demo-shadows-eps0.001", "04-shadows-and-reflections", "demos/raytracer-04.html",
           "the page as it loads (shadow rays start at t = 0.001)", kept=True),
    Golden("demo-shadows-eps0", "04-shadows-and-reflections", "demos/raytracer-04.html",
           "shadow ray start 'Zero' chosen (t = 0: acne)", "SetShadowEpsilon(0);", kept=True),
    Golden("demo-reflections-r0", "04-shadows-and-reflections", "demos/raytracer-05.html",
           "recursion limit set to 0",
           'document.getElementById("rec-limit").value = "0"; updateRecursionLimit();', kept=True),
    Golden("demo-reflections-r3", "04-shadows-and-reflections", "demos/raytracer-05.html",
           "the page as it loads (recursion limit 3)", kept=True),
    Golden("demo-camera", "05-extending-the-raytracer", "demos/raytracer-06.html", "the page as it loads"),
)


class BadInput(Exception):
    """A problem with the command's input, said in one line."""


def read_page(book: Path, page: str) -> str:
    """The text of ``page`` in the book's checkout: a work tree, or a bare git folder (its HEAD)."""
    if (book / page).is_file():
        return (book / page).read_text(encoding="utf-8")
    if (book / "HEAD").is_file() and (book / "objects").is_dir():
        shown = subprocess.run(["git", "--git-dir", str(book), "show", f"HEAD:{page}"], capture_output=True)
        if shown.returncode == 0:
            return shown.stdout.decode("utf-8")
    raise BadInput(f"{book}: no {page} in it (give a checkout of the book's repository)")


def page_parts(html: str, page: str) -> tuple[str, tuple[int, int], dict]:
    """The page's one ``<script>``, its canvas size and the initial values of its inputs."""
    scripts = re.findall(r"<script>(.*?)</script>", html, flags=re.S)
    if len(scripts) != 1:
        raise BadInput(f"{page}: expected one <script> block, found {len(scripts)}")
    canvas = re.search(r'<canvas id="canvas" width=(\d+) height=(\d+)', html)
    if canvas is None:
        raise BadInput(f"{page}: no <canvas id=\"canvas\" width=.. height=..> tag")
    values = dict(re.findall(r'<input[^>]*\bid="([^"]+)"[^>]*\bvalue="([^"]*)"', html))
    return scripts[0], (int(canvas.group(1)), int(canvas.group(2))), values


def run_demo(book: Path, golden: Golden, node: str) -> np.ndarray:
    """The demo's canvas as ``(H, W, 3)`` uint8, as the page's script painted it."""
    script, size, values = page_parts(read_page(book, golden.demo), golden.demo)
    with tempfile.TemporaryDirectory() as folder:
        script_path = Path(folder) / "demo.js"
        script_path.write_text(script, encoding="utf-8")
        command = [node, str(HARNESS), str(script_path)]
        if golden.interaction:
            interaction_path = Path(folder) / "interaction.js"
            interaction_path.write_text(golden.interaction, encoding="utf-8")
            command.append(str(interaction_path))
        env = {"CANVAS_SIZE": json.dumps(size), "ELEMENT_VALUES": json.dumps(values), "PATH": ""}
        done = subprocess.run(command, capture_output=True, env=env, timeout=600)
    if done.returncode != 0:
        raise BadInput(f"{golden.demo}: node failed: {done.stderr.decode(errors='replace').strip().splitlines()[-1:]}")
    header, _, data = done.stdout.partition(b"\n")
    width, height = map(int, header.split())
    rgba = np.frombuffer(data, dtype=np.uint8).reshape(height, width, 4)
    if not (rgba[:, :, 3] == 255).all():
        raise BadInput(f"{golden.demo}: some pixels were never painted (alpha is not 255 everywhere)")
    return rgba[:, :, :3].copy()


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("book", type=Path, help="a checkout of the book's repository (work tree or bare git folder)")
    parser.add_argument("--out", type=Path, default=HERE, help="folder of the golden PNGs (default: this folder)")
    parser.add_argument("--check", action="store_true", help="write nothing; compare every golden with DIR's")
    args = parser.parse_args(argv)

    sys.path.insert(0, str(HERE.parent.parent))
    from cgfs.canvas import read_png, write_png

    node = shutil.which("node")
    if node is None:
        print("make_goldens: error: node is not installed", file=sys.stderr)
        return 2
    if not args.out.is_dir():
        print(f"make_goldens: error: {args.out}: not a folder", file=sys.stderr)
        return 2
    agree = True
    try:
        for golden in GOLDENS:
            pixels = run_demo(args.book, golden, node)
            path = args.out / f"{golden.name}.png"
            made = f"{golden.demo}, {golden.setting}"
            if golden.kept or args.check:
                if not path.is_file():
                    print(f"{path.name}: MISSING (from {made})")
                    agree = False
                    continue
                same = np.array_equal(read_png(path), pixels)
                agree &= same
                origin = "kept from ../shared/golden/" if golden.kept else "made here"
                verdict = "same pixels" if same else "PIXELS DIFFER"
                print(f"{path.name}: {origin}; {verdict} as {made}")
            else:
                write_png(path, pixels)
                print(f"{path.name}: written from {made}")
    except BadInput as exc:
        print(f"make_goldens: error: {exc}", file=sys.stderr)
        return 2
    return 0 if agree else 1


if __name__ == "__main__":
    sys.exit(main())
