"""The screenshots of docs/teaching.md's studio walkthrough, taken in Chromium as the browser tests drive it.

A chapter 4 file whose ReflectRay forgets its 2, in ``cgfs studio``: the view at recursion depth 1 after a
click on a differing pixel (the first divergence named, the step at reflect_ray), written to
docs/studio-divergence.png.  Needs Chromium and Playwright (scripts/setup.sh installs them where it can).

    .venv/bin/python scripts/studio_screenshots.py
"""

from __future__ import annotations

import shutil
import sys
import tempfile
import threading
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))


def main() -> int:
    from playwright.sync_api import sync_playwright

    from cgfs.teaching.checking.checker import Checker
    from cgfs.teaching.material.chapter import load_chapter
    from cgfs.teaching.stepthrough.studio import Studio, serve, url_of

    chromium = shutil.which("chromium")
    if chromium is None:
        raise SystemExit("no chromium here (Debian's chromium package)")
    book = (ROOT / "tests" / "submissions" / "chapter4" / "right_book_style.py").read_text()
    with tempfile.TemporaryDirectory() as work:
        path = Path(work) / "chapter4.py"
        path.write_text(book.replace("scale(2 * dot(N, R), N)", "scale(dot(N, R), N)"))
        chapter = load_chapter(4)
        studio = Studio(path, chapter, Checker(chapter))
        server = serve(studio)
        threading.Thread(target=server.serve_forever, daemon=True).start()
        with sync_playwright() as playwright:
            browser = playwright.chromium.launch(executable_path=chromium, args=["--no-sandbox", "--disable-gpu"])
            page = browser.new_page(viewport={"width": 1366, "height": 1000})
            page.goto(url_of(server, studio) + "&scene=official-reflections-demo&recursion_depth=1")
            page.locator("#pixel p", has_text="first divergence").wait_for()
            out = ROOT / "docs" / "studio-divergence.png"
            page.screenshot(path=str(out), full_page=False)
            browser.close()
        server.shutdown()
    print(f"wrote {out.relative_to(ROOT)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
