"""How live cgfs studio feels: the first view, a pixel's two trees, a re-check after a save, beside cgfs check.

On chapter 4, a whole-chapter file with one slip (ReflectRay without its 2), at the checks' image size (64 x 64):

- the first view: from starting the studio (its checker made) to the first /api/view answer, at the default
  scene's recursion depth and at depth 1 (targets: within 2 s);
- a pixel's trees: /api/pixel for 8 pixels, the median (target: within 300 ms);
- a re-check: /api/view after the file is saved again, beside the wall time of ``cgfs check`` on the same file
  (target: within the time of cgfs check).

    .venv/bin/python benchmarks/bench_studio.py
"""

from __future__ import annotations

import json
import statistics
import subprocess
import sys
import tempfile
import threading
import time
import urllib.request
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))


def main() -> int:
    book = (ROOT / "tests" / "submissions" / "chapter4" / "right_book_style.py").read_text()
    wrong = book.replace("scale(2 * dot(N, R), N)", "scale(dot(N, R), N)")
    with tempfile.TemporaryDirectory() as work:
        path = Path(work) / "chapter4.py"
        path.write_text(wrong)
        started = time.perf_counter()
        from cgfs.teaching.checking.checker import Checker
        from cgfs.teaching.material.chapter import load_chapter
        from cgfs.teaching.stepthrough.studio import Studio, serve, url_of

        chapter = load_chapter(4)
        studio = Studio(path, chapter, Checker(chapter))
        server = serve(studio)
        threading.Thread(target=server.serve_forever, daemon=True).start()
        base, token = url_of(server, studio).split("/?token=")

        def get(path_and_query: str) -> dict:
            with urllib.request.urlopen(f"{base}{path_and_query}&token={token}", timeout=120) as r:
                return json.loads(r.read())

        first = get("/api/view?scene=official-reflections-demo")
        first_s = time.perf_counter() - started
        t = time.perf_counter()
        get("/api/view?scene=official-reflections-demo&recursion_depth=1")
        depth1_s = time.perf_counter() - t
        pixels = []
        for k in range(8):
            t = time.perf_counter()
            get(f"/api/pixel?scene=official-reflections-demo&recursion_depth=1&x={4 + 7 * k}&y={10 + 6 * k}")
            pixels.append(time.perf_counter() - t)
        path.write_text(wrong + "\n# saved again\n")
        t = time.perf_counter()
        get("/api/view?scene=official-reflections-demo&recursion_depth=1")
        recheck_s = time.perf_counter() - t
        t = time.perf_counter()
        subprocess.run([sys.executable, "-m", "cgfs", "check", str(path)], capture_output=True, cwd=work)
        check_s = time.perf_counter() - t
        server.shutdown()
    print(f"first view (start to first answer, default depth {first['images'][0]['recursion_depth']}): {first_s:.2f} s")
    print(f"a view at depth 1: {depth1_s:.2f} s")
    print(f"a pixel's two trees: median {statistics.median(pixels) * 1000:.0f} ms, most {max(pixels) * 1000:.0f} ms")
    print(f"a re-check after a save: {recheck_s:.2f} s; cgfs check of the same file: {check_s:.2f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
