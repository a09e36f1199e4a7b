"""cgfs studio: the live step-through.  The server without a browser (the token, only its own answers, no file
path), the command's first line, and a wrong submission stepped through in Chromium with Playwright: a clicked
pixel names the wrong function, steps go forward and back, a scene option changes the view, a deep link opens a
pixel, and a save offers a re-check.  The browser tests skip, saying why, without Chromium or Playwright."""

import json
import subprocess
import sys
import threading
import urllib.error
import urllib.request
from functools import cache

import pytest

from .teaching import CHAPTER4
from .test_pages_in_browser import browser  # noqa: F401 (the fixture)

pytestmark = pytest.mark.xdist_group("browser-studio")

WRONG_REFLECT = (CHAPTER4 / "right_book_style.py").read_text().replace("scale(2 * dot(N, R), N)", "scale(dot(N, R), N)")
SCENE = "official-reflections-demo"


@cache
def _checker():
    from cgfs.teaching.checking.checker import Checker
    from cgfs.teaching.material.chapter import load_chapter

    return Checker(load_chapter(4))


@pytest.fixture
def studio(tmp_path):
    from cgfs.teaching.stepthrough.studio import Studio, serve, url_of

    path = tmp_path / "chapter4.py"
    path.write_text(WRONG_REFLECT)
    checker = _checker()
    running = Studio(path, checker.chapter, checker)
    server = serve(running)
    thread = threading.Thread(target=server.serve_forever, daemon=True)
    thread.start()
    yield running, url_of(server, running), path
    server.shutdown()
    server.server_close()


def _get(url: str):
    try:
        with urllib.request.urlopen(url, timeout=60) as r:
            return r.status, r.read()
    except urllib.error.HTTPError as e:
        return e.code, e.read()


def test_the_server_answers_only_with_its_token_only_its_own_paths_and_never_a_file(studio):
    running, url, _ = studio
    base, token = url.split("/?token=")
    assert base.startswith("http://127.0.0.1:")
    for path in ("/", "/api/view", "/api/pixel", "/api/status"):
        code, body = _get(base + path)
        assert code == 403 and "token" in json.loads(body)["error"]
        code, _ = _get(f"{base}{path}?token=not-{token}")
        assert code == 403
    for path in ("/etc/passwd", "/../chapter4.py", "/chapter4.py", "/api/../../etc/passwd", "/favicon.ico"):
        code, body = _get(f"{base}{path}?token={token}")
        assert code == 404, path
    code, body = _get(f"{base}/api/view?token={token}&scene=../../chapter4")
    assert code == 400 and "is not one of this chapter's" in json.loads(body)["error"]
    code, body = _get(f"{base}/api/pixel?token={token}&scene={SCENE}&x=999&y=1")
    assert code == 400 and "outside" in json.loads(body)["error"]
    for bad, words in (("lighting=bright", "lighting must be"), ("camera=1,2", "camera must be X,Y,Z"),
                       ("shadows=maybe", "shadows must be"), ("recursion_depth=1.5", "recursion_depth must be")):
        code, body = _get(f"{base}/api/view?token={token}&scene={SCENE}&{bad}")
        assert code == 400 and words in json.loads(body)["error"], bad
    code, body = _get(f"{base}/?token={token}")
    assert code == 200 and b"connect-src 'self'" in body and b"<script>" in body


def test_lighting_shadows_and_the_camera_change_the_view(studio):
    _, url, _ = studio
    base, token = url.split("/?token=")
    seen = {}
    for options in ("recursion_depth=0", "recursion_depth=0&lighting=none", "recursion_depth=0&shadows=off",
                    "recursion_depth=0&camera=0.5,0.5,-1"):  # fmt: skip
        code, body = _get(f"{base}/api/view?token={token}&scene={SCENE}&{options}")
        assert code == 200, body
        seen[options] = json.loads(body)["images"][0]["reference"]
    assert len(set(seen.values())) == 4  # each option renders another reference image


def test_the_view_and_a_pixel_come_back_as_the_documented_json(studio):
    _, url, _ = studio
    base, token = url.split("/?token=")
    code, body = _get(f"{base}/api/view?token={token}&scene={SCENE}&recursion_depth=1")
    assert code == 200
    view = json.loads(body)
    (image,) = view["images"]
    assert image["differing"] > 0 and image["yours"].startswith("data:image/png;base64,")
    (key,) = view["pixels"]
    assert view["pixels"][key]["divergence"]["function"] == "reflect_ray"
    x, y = view["pixels"][key]["pixel"]
    code, body = _get(f"{base}/api/pixel?token={token}&scene={SCENE}&recursion_depth=1&x={x}&y={y}")
    entry = json.loads(body)
    assert code == 200 and entry["divergence"]["function"] == "reflect_ray" and entry["steps"]


def test_the_command_prints_its_url_first(tmp_path):
    (tmp_path / "chapter4.py").write_text(WRONG_REFLECT)
    process = subprocess.Popen([sys.executable, "-m", "cgfs", "studio", "chapter4.py", "--no-browser"],
                               cwd=tmp_path, stdout=subprocess.PIPE, text=True)  # fmt: skip
    try:
        first = process.stdout.readline()
        assert first.startswith("http://127.0.0.1:") and "/?token=" in first
        base, token = first.strip().split("/?token=")
        assert _get(f"{base}/api/status?token={token}")[0] == 200
    finally:
        process.terminate()
        process.wait(timeout=30)


def test_a_student_clicks_a_pixel_steps_changes_an_option_follows_a_link_and_rechecks(browser, studio):  # noqa: F811
    import time

    running, url, path = studio
    page = browser.new_page()
    errors = []
    page.on("pageerror", lambda e: errors.append(str(e)))
    page.goto(url + f"&scene={SCENE}&recursion_depth=1&pixel=10,20")  # a deep link: that view, that pixel
    panel = page.locator("#pixel")
    panel.locator("h2", has_text="Pixel (10, 20)").wait_for()
    page.locator("select[name=scene]").wait_for()
    assert page.locator("input[name=recursion_depth]").input_value() == "1"
    image = page.locator("img[alt*='yours']").first
    box = image.bounding_box()
    key = json.loads(_get(url.replace("/?", "/api/view?") + f"&scene={SCENE}&recursion_depth=1")[1])["pixels"]
    (differing,) = [entry["pixel"] for entry in key.values()]
    column, row = differing
    image.click(position={"x": (column + 0.5) * box["width"] / 64, "y": (row + 0.5) * box["height"] / 64})
    panel.locator("p", has_text="first divergence").wait_for()
    assert "reflect_ray" in panel.locator("p").first.text_content()
    assert page.locator("#pixel .step h3").text_content() == "reflect_ray"
    where = page.locator("#pixel p").nth(1).text_content()
    page.keyboard.press("ArrowRight")
    assert page.locator("#pixel p").nth(1).text_content() != where
    page.get_by_role("button", name="back").click()
    assert page.locator("#pixel p").nth(1).text_content() == where
    page.locator("#checks h2", has_text="score").wait_for(timeout=60_000)  # the checks' panel, once they ran
    link = page.get_by_role("button", name="show pixel")
    assert link.count() >= 1  # a failing image check links the pixel it is about
    link.first.click()
    panel.locator("h2", has_text="Pixel (").wait_for()
    page.locator("input[name=recursion_depth]").fill("0")  # a scene option: the view is rendered again
    page.get_by_role("button", name="show", exact=True).click()
    page.wait_for_function("() => new URLSearchParams(location.search).get('recursion_depth') === '0'")
    page.locator("#view h2").first.wait_for()
    page.wait_for_function("() => document.body.dataset.watching === '1'")  # the page knows the file's time
    time.sleep(0.05)  # a later modification time than the one the page has seen
    path.write_text(WRONG_REFLECT + "\n# saved again\n")  # the student saves: the page offers a re-check
    again = page.get_by_role("button", name="your file changed: check again")
    again.wait_for(timeout=10_000)
    again.click()
    page.locator("#view h2").first.wait_for()
    assert errors == []
