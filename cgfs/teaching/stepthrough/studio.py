"""``cgfs studio``: the step-through of one submission, live in the browser.

A small server on 127.0.0.1 (the standard library's ``http.server``; it
serves one student on their own machine, so a framework would add a
dependency and nothing it needs).  Every request must carry the random token
of the URL it prints; it serves its own page and three JSON answers, and no
file:

- ``/`` the page (:func:`cgfs.teaching.stepthrough.view.view_page` with the
  live part of :data:`~cgfs.teaching.stepthrough.view.VIEW_SCRIPT`);
- ``/api/view?scene=&recursion_depth=&shadow_epsilon=&reflection_epsilon=&lighting=&shadows=&camera=``
  the document of one render of the chapter's scene with those options:
  the student's image beside the reference's, the difference, the trees of
  its first differing pixel (the shape of ``cgfs check --html``'s);
- ``/api/pixel?image=&x=&y=`` (and the same options) one pixel's entry: both
  trees, the first divergence, the steps;
- ``/api/checks`` the chapter's checks of the file as it is (computed once per change), each failing
  image check with the view and pixel it is about;
- ``/api/status`` when the file last changed, for the page's "check again".

The student's code runs only in the sandbox, one child per answer, as ``cgfs
check`` runs it; the reference runs here.  A bad parameter is a 400 with one
line; anything else is a 404.
"""

from __future__ import annotations

import http.server
import json
import os
import secrets
import threading
import time
from dataclasses import replace
from pathlib import Path
from urllib.parse import parse_qs, urlsplit

from ...canvas import quantize
from ...errors import CgfsError
from ...options import resolve_options
from ...safetext import visible
from ..checking.answers import Task
from ..checking.report_views import json_safe
from ..checking.results import compare_images, differing
from ..checking.runner import run_tasks
from ..material.student_file import imported_modules, modules_beside, read_source
from .view import _sample, _sources, image_entry, trace_pixels, view_page

#: The size of the studio's renders (the checks' own), and the bounds of what a request may ask for.
SIZE = 64
OPTION_BOUNDS = {"recursion_depth": (0, 10), "shadow_epsilon": (0.0, 1.0), "reflection_epsilon": (0.0, 1.0)}


class BadRequest(CgfsError):
    """A request's parameter is not one the studio takes (answered 400 with this line)."""


class Studio:
    """One submission's live step-through: its chapter's checker, the file, and what was computed for it."""

    def __init__(self, path: Path, chapter, checker):
        self.path, self.chapter, self.checker = Path(path), chapter, checker
        self.lock = threading.Lock()  # one sandboxed child at a time: a student's machine, a student's file
        self.scenes = sorted(p.stem for p in chapter.scenes_dir.glob("*.toml"))
        self.token = secrets.token_urlsafe(24)
        self._checked: tuple = (None, None)  #: (the file's modification time, the checks of it then)

    # ---- what the page asks ----

    def _source(self) -> tuple[str, dict]:
        source = read_source(self.path)
        return source, imported_modules(source, modules_beside(self.path))

    def _setup(self, query: dict):
        name = query.get("scene") or self._default_scene()
        if name not in self.scenes:
            raise BadRequest(f"scene {name!r} is not one of this chapter's ({', '.join(self.scenes)})")
        scene = self.checker.trusted.scene(name)
        overrides = {}
        for key, (low, high) in OPTION_BOUNDS.items():
            if query.get(key) in (None, ""):
                continue
            try:
                value = type(low)(float(query[key])) if isinstance(low, int) else float(query[key])
            except ValueError:
                raise BadRequest(f"{key} must be a number, got {query[key]!r}") from None
            if not low <= value <= high or (isinstance(low, int) and float(query[key]) != value):
                raise BadRequest(f"{key} must be from {low} to {high}, got {query[key]!r}")
            overrides[key] = value
        if query.get("lighting") not in (None, ""):
            if query["lighting"] not in ("none", "diffuse", "specular"):
                raise BadRequest(f"lighting must be none, diffuse or specular, got {query['lighting']!r}")
            overrides["lighting"] = query["lighting"]
        if query.get("shadows") not in (None, ""):
            if query["shadows"] not in ("on", "off"):
                raise BadRequest(f"shadows must be on or off, got {query['shadows']!r}")
            overrides["shadows"] = query["shadows"] == "on"
        if query.get("camera") not in (None, ""):
            try:
                position = tuple(float(v) for v in query["camera"].split(","))
            except ValueError:
                position = ()
            if len(position) != 3 or not all(abs(v) <= 1e4 for v in position):
                raise BadRequest(f"camera must be X,Y,Z (three numbers), got {query['camera']!r}")
            scene = replace(scene, camera_position=position)
        return scene, resolve_options(scene, width=SIZE, height=SIZE, **overrides)

    def _default_scene(self) -> str:
        integrated = self.chapter.contract.integrated
        return integrated.scene if integrated is not None else self.scenes[0]

    def _image(self, source, modules, scene, options):
        task = Task(f"studio:{scene.name}:{scene.camera_position}", "render", scene, options, target=None)
        answer = run_tasks(source, [task], self.checker.limits, chapter=self.chapter.contract,
                           source_name=self.path.name, modules=modules).answers[task.id]  # fmt: skip
        references = self.checker.trusted.reference_images(task)
        if not answer.ok:  # shown black, with why: a click on a pixel still traces it (and shows where it fails)
            return compare_images(references[0] * 0, references, scene.name), visible(answer.error, 300)
        return compare_images(quantize(answer.value), references, scene.name), ""

    def view(self, query: dict) -> dict:
        scene, options = self._setup(query)
        with self.lock:
            source, modules = self._source()
            image, failed = self._image(source, modules, scene, options)
            key = f"studio-{scene.name}"
            mask = differing(image.yours, image.reference)
            pixels = _sample(mask, image.first, 1) if mask.any() and not failed else []
            entries = trace_pixels(self.checker, source, [(key, scene, options, p) for p in pixels],
                                   file=self.path.name, modules=modules)  # fmt: skip
        title = f"your program's render, depth {options.recursion_depth}"
        return {
            "version": 1,
            "file": visible(self.path.name, 200, newlines=False),
            "chapter": {"number": self.chapter.number, "title": self.chapter.title},
            "summary": (f"your file could not render {scene.name} ({failed}); click a pixel to see where"
                        if failed else f"{int(mask.sum())} of {mask.size} pixels differ from the reference's"),
            "images": [image_entry(key, title, image, options, pixels)],
            "pixels": entries,
            "sources": _sources(source, self.chapter),
        }

    def pixel(self, query: dict) -> dict:
        scene, options = self._setup(query)
        try:
            column, row = int(query.get("x", "")), int(query.get("y", ""))
        except ValueError:
            raise BadRequest("x and y must be whole numbers") from None
        if not (0 <= column < options.width and 0 <= row < options.height):
            raise BadRequest(f"pixel ({column}, {row}) is outside the {options.width} x {options.height} image")
        key = query.get("image") or f"studio-{scene.name}"
        with self.lock:
            source, modules = self._source()
            entries = trace_pixels(self.checker, source, [(key, scene, options, (column, row))],
                                   file=self.path.name, modules=modules)  # fmt: skip
        return next(iter(entries.values()))

    def checks(self, query: dict) -> dict:
        """The chapter's checks of the file as it is now (kept until it changes), each failing image check with
        the view and pixel it is about, as the page's links."""
        from ..checking.plan import checks_of

        modified = self.status()["modified"]
        with self.lock:
            if self._checked[0] != modified:
                source, modules = self._source()
                exercises = list(self.chapter.exercises)
                report = self.checker.check(source, exercises, name=self.path.name, file=self.path.name,
                                            integrated=False, modules=modules)  # fmt: skip
                rows = []
                for r, spec in zip(report.results, checks_of(exercises)):
                    row = {"title": r.title, "passed": r.passed, "points": r.points, "max_points": r.max_points,
                           "message": "" if r.passed else visible(r.message, 600)}  # fmt: skip
                    if r.image is not None and not r.passed and r.image.first is not None:
                        _, options = self.checker.plan.image_setup(spec.image)
                        row["view"] = {"scene": spec.image.scene, "recursion_depth": options.recursion_depth,
                                       "shadow_epsilon": options.shadow_epsilon,
                                       "reflection_epsilon": options.reflection_epsilon}  # fmt: skip
                        row["pixel"] = list(r.image.first)
                    rows.append(row)
                summary = f"score {report.score:g}/{report.max_score:g}"
                self._checked = (modified, {"summary": summary, "checks": rows})
            return self._checked[1]

    def status(self) -> dict:
        try:
            return {"modified": str(os.stat(self.path).st_mtime_ns)}  # a string: JavaScript numbers round it
        except OSError:
            return {"modified": None}

    def page(self) -> str:
        live = {"token": self.token, "scenes": self.scenes, "params": {"scene": self._default_scene()}}
        document = {"live": live, "file": visible(self.path.name, 200, newlines=False), "images": [], "pixels": {},
                    "sources": {"yours": {}, "book": {}}, "chapter": {"number": self.chapter.number},
                    "summary": ""}  # fmt: skip
        return view_page(document, connect=True)


def handler_for(studio: Studio):
    """The request handler of ``studio``'s server: the token first, then the four paths, nothing else."""

    class Handler(http.server.BaseHTTPRequestHandler):
        server_version = "cgfs-studio"

        def log_message(self, *args):  # the terminal is the student's: quiet
            pass

        def _send(self, code: int, body: bytes, kind: str) -> None:
            self.send_response(code)
            self.send_header("Content-Type", kind)
            self.send_header("Content-Length", str(len(body)))
            self.send_header("Cache-Control", "no-store")
            self.send_header("X-Content-Type-Options", "nosniff")
            self.end_headers()
            self.wfile.write(body)

        def _json(self, code: int, value) -> None:
            self._send(code, json.dumps(json_safe(value)).encode(), "application/json; charset=utf-8")

        def do_GET(self):  # noqa: N802 (the standard library's name)
            url = urlsplit(self.path)
            query = {k: v[-1] for k, v in parse_qs(url.query, max_num_fields=20).items()}
            if not secrets.compare_digest(query.get("token", ""), studio.token):
                return self._json(403, {"error": "the token of the studio's URL is missing or wrong"})
            routes = {"/": None, "/api/view": studio.view, "/api/pixel": studio.pixel, "/api/checks": studio.checks,
                      "/api/status": None}  # fmt: skip
            if url.path not in routes:
                return self._json(404, {"error": "no such page"})
            try:
                if url.path == "/":
                    return self._send(200, studio.page().encode(), "text/html; charset=utf-8")
                if url.path == "/api/status":
                    return self._json(200, studio.status())
                return self._json(200, routes[url.path](query))
            except (BadRequest, CgfsError) as exc:
                return self._json(400, {"error": str(exc)})

    return Handler


def serve(studio: Studio, port: int = 0) -> http.server.ThreadingHTTPServer:
    """A server for ``studio`` on 127.0.0.1 (``port`` 0: a free one); call ``serve_forever`` on it."""
    server = http.server.ThreadingHTTPServer(("127.0.0.1", port), handler_for(studio))
    server.daemon_threads = True
    return server


def url_of(server, studio: Studio) -> str:
    host, port = server.server_address[:2]
    return f"http://{host}:{port}/?token={studio.token}"


def run(path: Path, chapter, *, port: int = 0, browser: bool = True) -> int:
    """``cgfs studio``: serve until Ctrl-C; the URL is the first line printed."""
    from ..checking.checker import Checker

    read_source(path)  # a file that cannot be read is one line now, not an error page later
    studio = Studio(path, chapter, Checker(chapter))
    try:
        server = serve(studio, port)
    except OSError as exc:
        raise CgfsError(f"--port {port}: cannot listen there ({exc.strerror or exc})") from None
    url = url_of(server, studio)
    print(url, flush=True)
    print(f"the step-through of {visible(path)}: open the URL above; Ctrl-C stops it", flush=True)
    if browser:
        import webbrowser

        threading.Thread(target=webbrowser.open, args=(url,), daemon=True).start()
    started = time.monotonic()
    try:
        server.serve_forever()
    except KeyboardInterrupt:
        print(f"\ncgfs studio: stopped after {time.monotonic() - started:.0f} s")
    finally:
        server.server_close()
    return 0


__all__ = ["Studio", "run", "serve", "url_of"]
