"""The step-through as one file: your images beside the book's, a pixel's two call trees, stepped through.

:func:`view_document` gathers, for one checked submission, everything the
page shows as one JSON value (docs/teaching.md, "The step-through in one
file", has its shape):

- each image of the report (every image check, and the whole pipeline): the
  student's render, the reference's and the difference map, as PNG data, with
  the count of pixels that differ;
- for a bounded set of pixels (:data:`MAX_PIXELS`: the first differing pixel
  of each image, then evenly spaced others of its differing pixels), the
  reference's call tree and the student's, the first divergence, and the
  calls in the order they ran, each with the reference's call at the same
  place in its tree;
- the student's source of each function they wrote, and the reference's with
  its listing number.

The student's trees come from one sandboxed child (trace tasks, the whole
file in force, as ``cgfs trace --submission`` runs it); nothing of the
student's runs in this process.  :func:`view_page` writes the document into
one self-contained HTML page with its one script (allowed by hash in the
page's policy), which works from ``file://`` with no network: it survives
being attached to an LMS comment.
"""

from __future__ import annotations

import ast
import base64
import inspect
import json

import numpy as np

from ... import report as html
from ...child.syntax import parse
from ...safetext import visible
from ..checking.answers import Task
from ..checking.plan import checks_of
from ..checking.report_views import json_safe
from ..checking.results import differing
from ..checking.runner import run_tasks
from ..material.student_file import reference_listings
from .pixel_trace import PixelTrace, first_divergence, node_at, record_pixel
from .ray_pictures import png_data, trace_svg

#: Most pixels whose trees one page carries, and most per image (the first differing one included).
MAX_PIXELS = 24
MAX_PER_IMAGE = 6
#: The document's version: a reader checks it before reading the rest.
VERSION = 1


def _sample(mask: np.ndarray, first, most: int) -> list[tuple[int, int]]:
    """``first`` and then evenly spaced others of the differing pixels (``(column, row)``), at most ``most``."""
    rows, columns = np.nonzero(mask)
    chosen = [tuple(first)] if first is not None else []
    if len(rows) and most > len(chosen):
        for k in np.linspace(0, len(rows) - 1, num=min(len(rows), most), dtype=int):
            pixel = (int(columns[k]), int(rows[k]))
            if pixel not in chosen and len(chosen) < most:
                chosen.append(pixel)
    return chosen


def _steps(student: dict | None, reference: dict) -> list[dict]:
    """The student's calls in the order they ran, each with its path and the reference's call at that path."""
    steps = []

    def walk(node, at):
        for k, call in enumerate(node.get("calls") or []):
            here = [*at, k]
            theirs = node_at(reference, here)
            same = theirs is not None and theirs.get("function") == call.get("function")
            steps.append({"at": here, "function": call.get("function"), "args": call.get("args"),
                          "result": call.get("result"), "error": call.get("error"),
                          "reference": None if not same else {"args": theirs.get("args"),
                                                               "result": theirs.get("result")}})  # fmt: skip
            walk(call, here)

    walk(student if student is not None else reference, [])
    return steps


def _sources(source: str, chapter) -> dict:
    """The student's source of each graded function they wrote; the reference's, with its listing number."""
    try:
        tree = parse(source)
    except (SyntaxError, ValueError, RecursionError, MemoryError):
        tree = None
    lines = source.splitlines()
    theirs = {}
    if tree is not None:
        for node in tree.body:
            if isinstance(node, ast.FunctionDef) and node.name in chapter.functions:
                theirs[node.name] = "\n".join(lines[node.lineno - 1 : node.end_lineno])
    reference = reference_listings(chapter.contract)
    listing = {}
    for e in chapter.exercises:
        for f in e.functions:
            listing.setdefault(f, e.listing)
    books = {}
    for f in chapter.functions:
        try:
            books[f] = {"listing": listing.get(f, ""), "source": inspect.getsource(getattr(reference, f))}
        except (AttributeError, OSError, TypeError):
            continue
    return {"yours": theirs, "book": books}


def image_entry(key: str, title: str, image, options, pixels) -> dict:
    """One image of the document: the three pictures, its size, what differs, the pixels it carries."""
    mask = differing(image.yours, image.reference)
    return {
        "id": key, "title": title, "scene": image.scene, "width": options.width, "height": options.height,
        "recursion_depth": options.recursion_depth, "differing": int(mask.sum()),
        "yours": png_data(image.yours), "reference": png_data(image.reference),
        "difference": png_data(image.difference()),
        "pixels": [list(p) for p in pixels],
    }  # fmt: skip


def _rays(scene, options, pixel, reference, student, divergence, contract) -> str:
    """The pixel's rays from the camera and from above, the student's dashed over the reference's, as SVG data."""
    trace = PixelTrace(scene, options, pixel, reference, contract, submission_tree=student, divergence=divergence)
    try:
        svg = trace_svg(trace)
    except Exception:  # a tree the pictures cannot read (a crash midway): the trees still show it
        return ""
    return "data:image/svg+xml;base64," + base64.b64encode(svg.encode("utf-8")).decode("ascii")


def trace_pixels(checker, source: str, wanted: list, *, file: str, modules: dict | None = None) -> dict:
    """The document's entries of ``wanted`` pixels (``(image id, scene, options, (column, row))``), keyed
    ``"<image id>:<x>,<y>"``: the student's trees from one sandboxed child, the reference's from this process."""
    chapter = checker.chapter
    tasks = [Task(f"trace:{k}", "trace", scene, options, pixel=p) for k, (_, scene, options, p) in enumerate(wanted)]
    answers = {}
    if tasks:
        answers = run_tasks(source, tasks, checker.limits, chapter=chapter.contract, source_name=file,
                            modules=modules).answers  # fmt: skip
    pixels = {}
    for k, (key, scene, options, (column, row)) in enumerate(wanted):
        reference = record_pixel(reference_listings(chapter.contract), scene, options, column, row, chapter.contract)
        answer = answers.get(f"trace:{k}")
        student = answer.value if answer is not None and answer.ok else None
        divergence = first_divergence(reference, student, chapter.contract.kinds) if student is not None else None
        pixels[f"{key}:{column},{row}"] = {
            "image": key, "pixel": [column, row], "reference": reference, "student": student,
            "error": None if student is not None else visible(answer.error if answer else "not traced", 300),
            "divergence": divergence, "steps": _steps(student, reference),
            "rays": _rays(scene, options, (column, row), reference, student, divergence, chapter.contract),
        }  # fmt: skip
    return pixels


def view_document(checker, report, source: str, exercises, *, file: str, modules: dict | None = None) -> dict:
    """The page's data for a checked submission (see the module docstring)."""
    chapter = checker.chapter
    specs = checks_of(exercises)
    images, wanted = [], []
    shown = [(r, spec) for r, spec in zip(report.results, specs) if r.image is not None]
    setups = [(f"{r.exercise}-{r.function}-{r.name}", r.title, r.image, *checker.plan.image_setup(spec.image))
              for r, spec in shown]  # fmt: skip
    if report.integrated is not None and chapter.contract.integrated is not None:
        setups.insert(0, ("whole-pipeline", "your whole pipeline (all your functions together)", report.integrated,
                          *checker.plan.image_setup(chapter.contract.integrated)))  # fmt: skip
    for key, title, image, scene, options in setups:
        mask = differing(image.yours, image.reference)
        room = max(0, min(MAX_PER_IMAGE, MAX_PIXELS - len(wanted)))
        pixels = _sample(mask, image.first, room) if mask.any() else []
        wanted += [(key, scene, options, p) for p in pixels]
        images.append(image_entry(key, title, image, options, pixels))
    return {
        "version": VERSION,
        "file": visible(file, 200, newlines=False),
        "chapter": {"number": chapter.number, "title": chapter.title},
        "summary": visible(f"score {report.score:g}/{report.max_score:g}", 200),
        "images": images,
        "pixels": trace_pixels(checker, source, wanted, file=file, modules=modules),
        "sources": _sources(source, chapter),
    }


def view_page(document: dict, connect: bool = False) -> str:
    """The single-file page of a :func:`view_document` (every string is shown as text by the script)."""
    data = json.dumps(json_safe(document), allow_nan=False, default=str)
    # no < > & in the data block at all (each only ever in a JSON string): nothing in it can end or restart a script
    data = data.replace("<", "\\u003c").replace(">", "\\u003e").replace("&", "\\u0026")
    how = ("Choose a scene and its options, then click any pixel of an image" if document.get("live") else
           f"{document['file']}: {document['summary']}. Click a marked pixel of an image (or choose it from its "
           "list)")  # fmt: skip
    parts = [
        html.paragraph(f"{how} to see the two call trees, then step through the calls with the buttons or the "
                       "arrow keys."),  # fmt: skip
        html.Markup('<div id="view"><p>This page needs JavaScript to show the trees; the images and the '
                    "commands below work without it.</p></div>"),
        html.Markup(f'<script type="application/json" id="view-data">{data}</script>'),
    ]
    title = f"Chapter {document['chapter']['number']} step-through: {document['file']}"
    return html.page(title, parts, "your images beside the book's, and where a pixel's calls part",
                     script=VIEW_SCRIPT, style=VIEW_STYLE, connect=connect)  # fmt: skip


VIEW_STYLE = """
.images { display: flex; flex-wrap: wrap; gap: 12px; }
.images figure { margin: 0; }
.images img { width: 192px; height: auto; image-rendering: pixelated; cursor: crosshair; }
.trees { display: grid; grid-template-columns: repeat(auto-fit, minmax(min(300px, 100%), 1fr)); gap: 12px; }
.step table { display: block; overflow-x: auto; max-width: 100%; }
.step td { word-break: break-all; }
.trees ol { overflow-x: auto; }
#view { max-width: 100%; }
img.rays { max-width: 100%; height: auto; }
.trees li > span { cursor: pointer; }
.trees ol { padding-left: 1.2rem; font-family: ui-monospace, monospace; font-size: .82rem; }
.trees li.current > span { background: #ffe08a; }
.trees li.diverges > span { outline: 2px solid #b3261e; }
.differs { background: #f9d0cc; }
pre.code { font-size: .8rem; overflow-x: auto; max-width: 100%; background: #f6f6f6; padding: .4rem; }
button { font: inherit; }
"""

VIEW_SCRIPT = """
let doc = JSON.parse(document.getElementById("view-data").textContent);
const root = document.getElementById("view");
const el = (tag, text, cls) => { const e = document.createElement(tag); if (text !== undefined) e.textContent = text;
  if (cls) e.className = cls; return e; };
const show = (v) => JSON.stringify(v, (k, x) => typeof x === "number" ? Math.round(x * 1e4) / 1e4 : x);
let current = null, step = 0, panel = null;
const live = doc.live || null;
const api = (path, params) => {
  const query = new URLSearchParams({...params, token: live.token});
  return fetch(path + "?" + query).then((r) => r.json().then((body) => {
    if (!r.ok) throw new Error(body.error || r.statusText); return body; }));
};
function render() {
  root.textContent = "";
  if (live) root.append(liveTools());
  if (live) root.append(el("p", doc.file + ": " + doc.summary + "."));
  const matching = doc.images.filter((i) => !i.differing);
  for (const image of doc.images.filter((i) => i.differing || live)) {
    const section = el("section"); section.append(el("h2", image.title + " (" + image.scene + ")"));
    section.append(el("p", image.differing + " pixels differ"));
    const row = el("div", undefined, "images");
    for (const [side, label] of [["yours", "yours"], ["reference", "the reference"], ["difference", "difference"]]) {
      const figure = el("figure"); const img = el("img"); img.src = image[side];
      img.alt = image.title + ": " + label + ", " + image.width + " by " + image.height + " pixels";
      img.addEventListener("click", (event) => {
        const x = Math.floor(event.offsetX / img.clientWidth * image.width);
        const y = Math.floor(event.offsetY / img.clientHeight * image.height);
        choose(image.id, x, y);
      });
      figure.append(img, el("figcaption", label)); row.append(figure);
    }
    section.append(row);
    const list = el("p", "pixels with their trees here: ");
    for (const [x, y] of image.pixels) {
      const b = el("button", "(" + x + ", " + y + ")"); b.type = "button";
      b.addEventListener("click", () => choose(image.id, x, y)); list.append(b, " ");
    }
    if (!image.pixels.length) list.append(live ? "click any pixel" : "none");
    section.append(list); root.append(section);
  }
  if (matching.length && !live) {
    root.append(el("p", "Your images that match the reference: " + matching.map((i) => i.title).join("; ") + "."));
  }
  panel = el("section"); panel.id = "pixel"; root.append(panel);
}
function choose(id, x, y) {
  const key = id + ":" + x + "," + y;
  if (doc.pixels[key]) return open(doc.pixels[key]);
  if (!live) {
    panel.textContent = "";
    panel.append(el("p", "Pixel (" + x + ", " + y + ") has no trees in this file; trace it with cgfs trace " +
      "--pixel " + x + "," + y + " --submission " + doc.file));
    return;
  }
  panel.textContent = ""; panel.append(el("p", "tracing pixel (" + x + ", " + y + ")..."));
  api("/api/pixel", {...live.params, image: id, x, y}).then((entry) => { doc.pixels[key] = entry; open(entry); })
    .catch((e) => { panel.textContent = ""; panel.append(el("p", "could not trace it: " + e.message)); });
}
function open(entry) {
  current = entry; step = 0;
  const d = current.divergence;
  if (d) { const k = current.steps.findIndex((s) => s.at.join() === d.at.join()); if (k >= 0) step = k; }
  draw();
}
function tree(node, at) {
  const list = el("ol");
  (node.calls || []).forEach((call, k) => {
    const here = [...at, k];
    const item = el("li"); const words = el("span", call.function + " -> " + show(call.result));
    item.append(words); item.dataset.at = here.join();
    words.tabIndex = 0; words.setAttribute("role", "button");  // reachable and chosen from the keyboard too
    words.addEventListener("click", () => {
      const j = current.steps.findIndex((s) => s.at.join() === here.join());
      if (j >= 0) { step = j; draw(); }
    });
    words.addEventListener("keydown", (e) => { if (e.key === "Enter" || e.key === " ") { e.preventDefault();
      words.click(); } });
    if (call.calls && call.calls.length) item.append(tree(call, here));
    list.append(item);
  });
  return list;
}
function draw() {
  panel.textContent = "";
  const d = current.divergence;
  panel.append(el("h2", "Pixel (" + current.pixel[0] + ", " + current.pixel[1] + ")"));
  panel.append(el("p", d ? "first divergence in " + d.path + ": " + d.message :
    (current.error ? "your file could not be traced here: " + current.error : "your calls follow the reference here")));
  const s = current.steps[step];
  const controls = el("p");
  const back = el("button", "\\u2190 back"); back.type = "button"; back.onclick = () => move(-1);
  const next = el("button", "forward \\u2192"); next.type = "button"; next.onclick = () => move(1);
  controls.append(back, " ", next, " step " + (current.steps.length ? step + 1 : 0) + " of " + current.steps.length);
  panel.append(controls);
  if (s) {
    const detail = el("div", undefined, "step");
    detail.append(el("h3", s.function));
    const table = el("table");
    const head = el("tr"); head.append(el("th", ""), el("th", "yours"), el("th", "the reference")); table.append(head);
    for (const [label, mine, theirs] of [["arguments", s.args, s.reference && s.reference.args],
                                         ["result", s.error || s.result, s.reference && s.reference.result]]) {
      const tr = el("tr"); tr.append(el("th", label));
      const a = el("td", show(mine));
      const b = el("td", s.reference ? show(theirs) : "(no such call in the reference)");
      if (show(mine) !== show(theirs)) { a.className = "differs"; }
      tr.append(a, b); table.append(tr);
    }
    detail.append(table);
    const mine = doc.sources.yours[s.function], book = doc.sources.book[s.function];
    if (mine) { detail.append(el("h4", "your " + s.function)); detail.append(el("pre", mine, "code")); }
    if (book) { detail.append(el("h4", "the book's, listing " + book.listing));
      detail.append(el("pre", book.source, "code")); }
    panel.append(detail);
  }
  const trees = el("div", undefined, "trees");
  for (const [label, t] of [["yours", current.student], ["the reference", current.reference]]) {
    const box = el("div"); box.append(el("h3", label));
    if (t) box.append(tree(t, [])); else box.append(el("p", "no tree"));
    trees.append(box);
  }
  panel.append(trees);
  if (current.rays) {
    const figure = el("figure"); const img = el("img"); img.src = current.rays; img.className = "rays";
    img.alt = "the rays of pixel (" + current.pixel[0] + ", " + current.pixel[1] + ") from the camera and from " +
      "above: the reference's, and yours dashed";
    figure.append(img, el("figcaption", "the rays, from the camera and from above: the reference's, yours dashed"));
    panel.append(figure);
  }
  for (const item of panel.querySelectorAll(".trees li")) {
    if (s && item.dataset.at === s.at.join()) item.classList.add("current");
    if (d && item.dataset.at === d.at.join()) item.classList.add("diverges");
  }
}
function move(by) {
  if (!current) return;
  step = Math.max(0, Math.min(current.steps.length - 1, step + by)); draw();
}
document.addEventListener("keydown", (e) => {
  if (e.target && ["INPUT", "SELECT"].includes(e.target.tagName)) return;
  if (e.key === "ArrowRight") move(1);
  if (e.key === "ArrowLeft") move(-1);
});
function firstPixel() {
  const wanted = live && live.pixel;
  if (wanted && doc.images.length) return choose(doc.images[0].id, wanted[0], wanted[1]);
  const first = doc.images.find((i) => i.pixels.length);
  if (first) choose(first.id, first.pixels[0][0], first.pixels[0][1]);
}
function liveTools() {
  const form = el("form"); form.className = "tools";
  const field = (label, name, value, choices) => {
    const l = el("label", label + " "); const input = el(choices ? "select" : "input");
    input.name = name;
    if (choices) for (const n of choices) { const o = el("option", n || "(the scene's)"); o.value = n;
      if (n === (value ?? "")) o.selected = true; input.append(o); }
    else { input.type = name === "camera" ? "text" : "number"; input.step = "any"; input.value = value ?? "";
      if (name === "camera") input.placeholder = "X,Y,Z"; }
    l.append(input); form.append(l, " "); return input;
  };
  const p = live.params;
  field("scene", "scene", p.scene, live.scenes);
  field("recursion depth", "recursion_depth", p.recursion_depth);
  field("shadow epsilon", "shadow_epsilon", p.shadow_epsilon);
  field("reflection epsilon", "reflection_epsilon", p.reflection_epsilon);
  field("lighting", "lighting", p.lighting, ["", "none", "diffuse", "specular"]);
  field("shadows", "shadows", p.shadows, ["", "on", "off"]);
  field("camera at", "camera", p.camera);
  const go = el("button", "show"); go.type = "submit"; form.append(go);
  const banner = el("p", "", "changed"); banner.id = "changed"; form.append(banner);
  form.addEventListener("submit", (event) => {
    event.preventDefault();
    const params = {};
    for (const [k, v] of new FormData(form)) if (v !== "") params[k] = v;
    load(params, null);
  });
  return form;
}
function load(params, pixel) {
  live.params = params; live.pixel = pixel;
  history.replaceState(null, "", "?" + new URLSearchParams({...params, token: live.token,
    ...(pixel ? {pixel: pixel.join(",")} : {})}));
  return api("/api/view", params).then((body) => { doc = {...body, live}; render(); firstPixel(); checks(); })
    .catch((e) => { root.textContent = ""; root.append(el("p", "could not show it: " + e.message)); });
}
function checks() {
  const box = el("section"); box.id = "checks"; box.append(el("h2", "The checks"));
  box.append(el("p", "checking your file...")); root.prepend(box);
  api("/api/checks", {}).then((body) => {
    box.textContent = ""; box.append(el("h2", "The checks: " + body.summary));
    const list = el("ul");
    for (const c of body.checks) {
      const item = el("li", (c.passed ? "\u2713 " : "\u2717 ") + c.title + " (" + c.points + "/" + c.max_points + ")");
      if (c.message) item.append(el("div", c.message, "message"));
      if (c.view) {
        const go = el("button", "show pixel (" + c.pixel[0] + ", " + c.pixel[1] + ")"); go.type = "button";
        const view = {}; for (const [k, v] of Object.entries(c.view)) if (v !== null) view[k] = String(v);
        go.onclick = () => load(view, c.pixel); item.append(" ", go);
      }
      list.append(item);
    }
    box.append(list);
  }).catch((e) => { box.textContent = ""; box.append(el("p", "the checks could not run: " + e.message)); });
}
if (live) {
  const query = new URLSearchParams(location.search);
  const params = {};
  for (const k of ["scene", "recursion_depth", "shadow_epsilon", "reflection_epsilon", "lighting", "shadows",
                   "camera"]) {
    if (query.get(k)) params[k] = query.get(k);
  }
  const pixel = query.get("pixel") ? query.get("pixel").split(",").map(Number) : null;
  load(params, pixel);
  let seen = null;
  const watch = () => api("/api/status", {}).then((status) => {
    if (seen === null) { seen = status.modified; document.body.dataset.watching = "1"; return; }
    if (status.modified !== seen) {
      const banner = document.getElementById("changed"); banner.textContent = "";
      const again = el("button", "your file changed: check again"); again.type = "button";
      again.onclick = () => { seen = status.modified; banner.textContent = ""; load(live.params, live.pixel); };
      banner.append(again);
      return;
    }
  }).catch(() => {});
  watch();
  setInterval(watch, 1500);
} else {
  render(); firstPixel();
}
"""


__all__ = ["MAX_PER_IMAGE", "MAX_PIXELS", "VERSION", "image_entry", "trace_pixels", "view_document", "view_page"]
