"""The conformance report page from a conformance.json, without Mitsuba: text stays text, files stay local."""

import json
import re

import numpy as np

import cgfs
from cgfs import report
from cgfs.cli import main
from cgfs.reference.schema import SCHEMA

HOSTILE = '<img src=x onerror="alert(1)">'


def _document(tmp_path, name=HOSTILE):
    """A small conformance.json as run_conformance writes it, with one figure, and text that tries to be markup."""
    folder = tmp_path / "scene"
    folder.mkdir()
    cgfs.write_png(folder / "geometry_differences.png", np.zeros((8, 8, 3), dtype=np.uint8))
    figure = {"path": "scene/geometry_differences.png", "caption": f"caption {HOSTILE}"}
    geometry = {
        "metric": f"metric {HOSTILE}",
        "value": 0.9995,
        "threshold": 0.999,
        "comparison": ">=",
        "requires": {"differences_only_on_silhouettes": True},
        "applicable": True,
        "pass": True,
        "seconds": 0.01,
        "variant": "llvm_ad_rgb",
        "images": [figure["path"]],
        "figures": [figure],
        "details": {
            "id_agreement": 0.9995,
            "depth_agreement_where_same_hit": 1.0,
            "max_relative_depth_error": 1e-4,
            "differences_on_silhouettes": 1.0,
        },
    }
    failing = dict(geometry, **{"pass": False, "value": 0.5, "metric": "something new", "details": {}})
    document = {
        "schema": SCHEMA,
        "created_utc": "2026-12-14T00:00:00Z",
        "mitsuba_version": HOSTILE,
        "variant": HOSTILE,
        "passed": False,
        "seconds": 1.5,
        "scenes": {
            name: {
                "file": f"{HOSTILE}.toml",
                "size": [8, 8],
                "interval": "closed",
                "features": {"geometry": geometry, HOSTILE: failing},
            }
        },
    }
    path = tmp_path / "conformance.json"
    path.write_text(json.dumps(document))
    return path


def test_no_text_of_the_document_becomes_markup(tmp_path):
    assert main(["report", str(_document(tmp_path))]) == 0
    page = (tmp_path / "report.html").read_text(encoding="utf-8")
    assert "onerror=" not in page.replace("onerror=&quot;", "")
    assert len(re.findall(r"<img", page)) == 2  # the figure, twice (the failing feature shows the same image)
    assert page.count(report.escape(HOSTILE)) >= 6
    assert 'class="badge fail"' in page and 'class="badge pass"' in page


def test_every_referenced_file_exists_and_nothing_loads_from_elsewhere(tmp_path):
    assert main(["report", str(_document(tmp_path, name="plain"))]) == 0
    page = (tmp_path / "report.html").read_text(encoding="utf-8")
    addresses = report.referenced_files(page)
    assert 'src="scene/geometry_differences.png"' in page
    for address in addresses:
        assert not report.is_external(address), address
        if not address.startswith(("data:", "#")):
            assert (tmp_path / address).is_file(), address
    assert "#plain" in addresses  # the summary links to the scene's section


def test_the_page_groups_scenes_by_chapter_and_tolerates_any_chapter_value(tmp_path):
    path = _document(tmp_path, name="plain")
    document = json.loads(path.read_text())
    entry = document["scenes"].pop("plain")
    for name, chapter in (("late", 5), ("early", 2), ("odd", [HOSTILE]), ("older", None)):
        document["scenes"][name] = dict(entry, chapter=chapter) if chapter is not None else dict(entry)
    path.write_text(json.dumps(document))
    assert main(["report", str(path)]) == 0
    page = (tmp_path / "report.html").read_text(encoding="utf-8")
    order = [page.index(f'id="{anchor}"') for anchor in ("chapter-2", "early", "chapter-5", "late", "odd", "older")]
    assert order == sorted(order)
    assert "Chapter 2: Basic Raytracing" in page and "Scenes of no chapter" in page
    assert "onerror=" not in page.replace("onerror=&quot;", "")


def test_a_study_s_verdict_and_its_words_come_from_one_bound():
    import math

    from cgfs.reference.conformance import Bound, DifferenceStudy

    below, around = Bound(below=1e-3), Bound(around=1.0, tolerance=1e-3)
    assert below.holds(2e-4) and not below.holds(2e-3) and not below.holds(math.nan)
    assert around.holds(1.0004) and not around.holds(0.318) and not around.holds(math.nan)
    assert (below.text(), around.text(), Bound(above=0.01).text()) == ("< 0.001", "1 +- 0.001", "> 0.01")
    image = np.zeros((2, 2, 3))
    study = DifferenceStudy("s", "a claim", "a metric", 0.1, Bound(below=0.7), image, image,
                            also=(("its 99th percentile", 1.2, Bound(below=1.1)),), note="(why)")
    assert study.record() == {"claim": "a claim", "metric": "a metric", "value": 0.1,
                              "expected": "< 0.7; its 99th percentile 1.200 < 1.1 (why)", "holds": False}
