"""The run: every feature of every scene, into one folder (``conformance.json``, the figures, ``report.html``)."""

from __future__ import annotations

import json
import math
import time
from pathlib import Path

import numpy as np

from cgfs import model
from cgfs.files import write_atomically
from cgfs.scene import Scene

from ..schema import SCHEMA
from .features import FEATURES, check
from .framework import Renders, variant


def run_conformance(scenes: list[tuple[str, Scene]], options_for, out_dir: Path, features=None) -> dict:
    """Run ``features`` (default all) on each ``(source, scene)`` and write the results.

    ``options_for(scene)`` gives each scene's options.  Figures go to
    ``out_dir/<scene>/<feature>_<name>.png``; ``conformance.json`` is
    written after them, atomically, and ``report.html`` (with its plots)
    last.  Returns the JSON document.
    """
    import mitsuba as mi

    from cgfs.canvas import write_png

    from ..report import write_report

    features = list(features or FEATURES)
    document = {
        "schema": SCHEMA,
        "created_utc": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
        "mitsuba_version": mi.__version__,
        "variant": variant(),
        "passed": True,
        "seconds": 0.0,
        "scenes": {},
    }
    run_start = time.perf_counter()
    for source, scene in scenes:
        options = options_for(scene)
        renders = Renders(scene, options)
        scene_dir = out_dir / scene.name
        scene_dir.mkdir(parents=True, exist_ok=True)
        entry = {
            "file": source,
            "chapter": model.model_chapter(scene, options),
            "size": [options.width, options.height],
            "interval": options.interval.value,
            "features": {},
        }
        for name in features:
            result = check(name, scene, options, renders)
            figures = []
            for stem, figure in result.figures.items():
                path = scene_dir / f"{name}_{stem}.png"
                write_png(path, figure.image)
                figures.append({"path": path.relative_to(out_dir).as_posix(), "caption": figure.caption})
            entry["features"][name] = {
                "metric": result.metric,
                "value": _json_number(result.value),
                "threshold": result.threshold,
                "comparison": result.comparison,
                "requires": {k: bool(v) for k, v in result.requires.items()},
                "applicable": result.applicable,
                "pass": result.passed,
                "seconds": round(result.seconds, 4),
                "variant": result.variant,
                "images": [figure["path"] for figure in figures],
                "figures": figures,
                "details": _json_ready(result.details),
            }
            document["passed"] = document["passed"] and result.passed
        document["scenes"][scene.name] = entry
    document["seconds"] = round(time.perf_counter() - run_start, 3)
    _write_json(out_dir / "conformance.json", document)
    write_report(document, out_dir / "report.html")
    return document


def _json_number(value: float):
    return value if math.isfinite(value) else None


def _json_ready(value):
    if isinstance(value, dict):
        return {str(k): _json_ready(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_json_ready(v) for v in value]
    if isinstance(value, (np.bool_, bool)):
        return bool(value)
    if isinstance(value, (np.integer,)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        return _json_number(float(value))
    return value


def _write_json(path: Path, document: dict) -> None:
    write_atomically(path, (json.dumps(document, indent=2) + "\n").encode("utf-8"))
