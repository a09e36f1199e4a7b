"""The class summary in a real browser (Playwright driving Debian's Chromium): its table sorts and filters with the
page's one script, under the page's Content-Security-Policy, and reads without it.  Skipped, saying why, where
there is no Chromium or no Playwright (scripts/setup.sh installs both where it can)."""

import shutil

import pytest

from .test_grade import BOOK, grade

pytestmark = pytest.mark.xdist_group("browser-summary")

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
WRONG = BOOK.replace("scale(2 * dot(N, R), N)", "scale(dot(N, R), N)")


@pytest.fixture(scope="module")
def browser():
    if CHROMIUM is None:
        pytest.skip("no Chromium here (Debian's chromium package; scripts/setup.sh installs it as root)")
    sync_api = pytest.importorskip("playwright.sync_api", reason="Playwright for Python is not installed")
    with sync_api.sync_playwright() as playwright:
        launched = playwright.chromium.launch(
            executable_path=CHROMIUM,
            args=["--no-sandbox", "--disable-gpu", "--disable-background-networking", "--disable-component-update",
                  "--disable-sync", "--no-first-run"],  # fmt: skip
        )
        yield launched
        launched.close()


@pytest.fixture(scope="module")
def summary(tmp_path_factory):
    where = tmp_path_factory.mktemp("class")
    export = where / "export"
    export.mkdir()
    for name, text in (("ann.py", BOOK), ("bob.py", WRONG), ("cy.py", BOOK), ("dee.py", WRONG)):
        (export / name).write_text(text)
    (export / "eve.ipynb").write_text("{}")
    done = grade(export, "--out", where / "out", "--exercise", "reflect-ray")
    assert done.returncode == 0, done.stderr
    return where / "out" / "summary.html"


def _names(page):
    return page.eval_on_selector_all("#submissions tbody tr:not([hidden]) td:first-child a",
                                     "links => links.map(a => a.textContent)")  # fmt: skip


def test_the_summary_table_sorts_filters_and_lists_who_needs_help(browser, summary):
    page = browser.new_page()
    errors = []
    page.on("console", lambda message: errors.append(message.text) if message.type == "error" else None)
    page.goto(summary.as_uri())
    assert _names(page) == ["ann.py", "bob.py", "cy.py", "dee.py", "eve.ipynb"]  # as graded
    score = page.locator("#submissions thead th", has_text="score")
    score.get_by_role("button").click()
    assert _names(page)[-2:] == ["ann.py", "cy.py"] and page.get_attribute("#submissions thead th:nth-child(2)",
                                                                           "aria-sort") == "ascending"  # fmt: skip
    score.get_by_role("button").click()
    assert _names(page)[:2] == ["ann.py", "cy.py"]
    page.get_by_label("filter the rows").fill("rr-missing-two")
    assert sorted(_names(page)) == ["bob.py", "dee.py"]
    page.get_by_label("filter the rows").fill("")
    page.get_by_label("needs help only").check()
    assert sorted(_names(page)) == ["bob.py", "dee.py", "eve.ipynb"]  # below half the points, and a rejected one
    help_list = page.locator("section", has=page.locator("h2", has_text="Needs help"))
    assert help_list.locator("tbody tr").count() == 3
    assert errors == []  # the script ran under the page's policy, and nothing was refused


def test_without_its_script_the_summary_still_reads(browser, summary):
    context = browser.new_context(java_script_enabled=False)
    page = context.new_page()
    page.goto(summary.as_uri())
    assert page.locator("#submissions tbody tr").count() == 5
    assert page.locator("input[type=search]").count() == 0  # the tools come with the script
    context.close()
