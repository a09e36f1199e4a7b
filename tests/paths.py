"""Where the test suite finds the repository's files."""

from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
SCENES_DIR = ROOT / "chapters" / "04-shadows-and-reflections" / "scenes"
GOLDEN_DIR = Path(__file__).resolve().parent / "golden"
SHIPPED_SCENES = sorted(SCENES_DIR.glob("*.toml"))
