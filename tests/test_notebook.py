"""The walkthrough notebook runs from top to bottom and says what it promises."""

import shutil

import nbformat
from nbclient import NotebookClient

from .teaching import chapter


def _text(cell) -> str:
    parts = []
    for output in cell.get("outputs", []):
        parts.append(output.get("text", ""))
        parts.append(output.get("data", {}).get("text/plain", ""))
        parts.append(output.get("data", {}).get("text/html", ""))
    return "".join(parts)


def test_the_walkthrough_runs_and_finds_then_clears_the_acne_mistake(tmp_path):
    path = tmp_path / "walkthrough.ipynb"
    shutil.copy(chapter().exercises_dir / "walkthrough.ipynb", path)
    notebook = nbformat.read(path, as_version=4)
    NotebookClient(
        notebook, timeout=120, kernel_name="python3", resources={"metadata": {"path": str(tmp_path)}}
    ).execute()
    code = [c for c in notebook.cells if c.cell_type == "code"]
    errors = [o for c in code for o in c.get("outputs", []) if o.get("output_type") == "error"]
    assert errors == []
    text = [_text(c) for c in code]
    assert "of the pixels change at shadow_epsilon = 0" in text[1]
    assert "pixel (" in text[2] and "ClosestIntersection" in text[2]  # the step-through's HTML
    assert "mistakes found: ['cl-shadow-t-min-zero']" in text[4]
    assert "compute_lighting called closest_intersection with t_min = 0" in text[5]
    assert "all passed: True" in text[6]
    assert (tmp_path / "my_lighting.py").is_file()
