"""Where the test suite finds the project's files: the shipped scenes come from ``cgfs.chapters``."""

from pathlib import Path

from cgfs.chapters import scenes_dir, shipped_scenes

ROOT = Path(__file__).resolve().parent.parent
GOLDEN_DIR = Path(__file__).resolve().parent / "golden"
SCENES_DIR = scenes_dir()
SHIPPED_SCENES = shipped_scenes()


def scene_path(stem: str) -> Path:
    """The shipped scene file named ``stem`` (e.g. ``"book-online"``)."""
    path = SCENES_DIR / f"{stem}.toml"
    assert path.is_file(), f"no shipped scene {stem!r} in {SCENES_DIR}"
    return path
