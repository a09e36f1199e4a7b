"""The step-through in one file (cgfs check --html): opened from file:// in a real browser (Playwright driving
Debian's Chromium), it shows where a wrong function's pixel parts from the book's and steps through the calls;
its size is bounded.  Skipped, saying why, where there is no Chromium or no Playwright."""

import subprocess
import sys

import pytest

from .teaching import CHAPTER4
from .test_pages_in_browser import browser  # noqa: F401 (the fixture)

pytestmark = pytest.mark.xdist_group("browser-view")

WRONG_REFLECT = (CHAPTER4 / "right_book_style.py").read_text().replace("scale(2 * dot(N, R), N)", "scale(dot(N, R), N)")


@pytest.fixture(scope="module")
def page_file(tmp_path_factory):
    where = tmp_path_factory.mktemp("view")
    comment = "    # </script><script>alert(1)</script>\n"
    hostile = WRONG_REFLECT.replace("def reflect_ray(R, N):\n", "def reflect_ray(R, N):\n" + comment)
    assert hostile != WRONG_REFLECT
    (where / "chapter4.py").write_text(hostile)
    done = subprocess.run([sys.executable, "-m", "cgfs", "check", "chapter4.py", "--html", "view.html"], cwd=where,
                          capture_output=True, text=True, timeout=300)  # fmt: skip
    assert done.returncode == 1, done.stderr  # the file is wrong: the check fails, and the page is written
    assert "step-through in one file: view.html" in done.stdout
    return where / "view.html"


def test_the_page_is_one_bounded_file_that_escapes_the_student_s_text(page_file):
    from cgfs.report import is_external, referenced_files

    text = page_file.read_text()
    assert len(text.encode()) < 2_000_000  # at most 24 pixels' trees, and 64 x 64 images
    assert not [a for a in referenced_files(text) if is_external(a)]
    assert "<script>alert(1)" not in text  # the student's "</script>" cannot close the data block
    assert "alert(1)" in text  # and yet their source is in the page, as text


def test_a_differing_pixel_shows_the_divergence_and_the_calls_step_forward_and_back(browser, page_file):  # noqa: F811
    page = browser.new_page()
    errors = []
    page.on("pageerror", lambda e: errors.append(str(e)))
    page.on("console", lambda m: errors.append(m.text) if m.type == "error" else None)
    page.goto(page_file.as_uri())
    panel = page.locator("#pixel")
    assert "first divergence in pixel > trace_ray > compute_lighting > reflect_ray" in panel.text_content()
    assert page.locator("#pixel .step h3").text_content() == "reflect_ray"  # it opens at the divergence
    where = page.locator("#pixel p").nth(1).text_content()
    page.keyboard.press("ArrowRight")
    assert page.locator("#pixel p").nth(1).text_content() != where
    page.keyboard.press("ArrowLeft")
    assert page.locator("#pixel p").nth(1).text_content() == where
    page.get_by_role("button", name="forward").click()
    page.get_by_role("button", name="back").click()
    assert page.locator("#pixel .step h3").text_content() == "reflect_ray"
    assert page.locator("#pixel td.differs").count() >= 1  # the result that differs is marked
    assert "the book's, listing" in panel.text_content() and "your reflect_ray" in panel.text_content()
    call = page.locator("#pixel .trees li > span[role=button]").first  # a call in a tree, from the keyboard
    call.focus()
    page.keyboard.press("Enter")
    assert "step 1 of" in page.locator("#pixel p").nth(1).text_content()
    buttons = page.locator("section button", has_text="(")
    assert buttons.count() >= 2
    buttons.nth(1).click()
    assert panel.locator("h2").text_content().startswith("Pixel (")
    image = page.locator("img[alt*='yours']").first
    image.click(position={"x": 1, "y": 1})  # a pixel that is not in the file: the page says how to trace it
    assert "cgfs trace" in panel.text_content() or "first divergence" in panel.text_content()
    assert errors == []


def test_cgfs_grade_step_through_writes_a_page_per_graded_hand_in_linked_from_its_feedback(tmp_path):
    from .test_grade import grade

    export = tmp_path / "export"
    export.mkdir()
    (export / "bob.py").write_text(WRONG_REFLECT)
    (export / "eve.ipynb").write_text("{}")
    done = grade(export, "--out", tmp_path / "out", "--exercise", "reflect-ray", "--step-through")
    assert done.returncode == 0, done.stderr
    bob = tmp_path / "out" / "submissions" / "bob.py"
    assert 'href="step-through.html"' in (bob / "feedback.html").read_text()
    assert "reflect_ray" in (bob / "step-through.html").read_text()
    assert not (tmp_path / "out" / "submissions" / "eve.ipynb" / "step-through.html").exists()


@pytest.mark.parametrize("width", [390, 1366])
def test_the_page_fits_a_phone_and_a_laptop_without_scrolling_sideways(browser, page_file, width):  # noqa: F811
    page = browser.new_page(viewport={"width": width, "height": 800})
    page.goto(page_file.as_uri())
    page.locator("#pixel .step h3").wait_for()
    assert page.evaluate("document.documentElement.scrollWidth") <= width
