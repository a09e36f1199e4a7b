"""Where the test suite finds the project's files: the shipped scenes come from ``cgfs.chapters``."""

from pathlib import Path

from cgfs.chapters import every_shipped_scene, scenes_dir, shipped_scenes

ROOT = Path(__file__).resolve().parent.parent
GOLDEN_DIR = Path(__file__).resolve().parent / "golden"
SCENES_DIR = scenes_dir()
SHIPPED_SCENES = shipped_scenes()  # chapter 4's
EVERY_SHIPPED_SCENE = every_shipped_scene()  # chapters 2 to 5


def scene_path(stem: str) -> Path:
    """The shipped scene file named ``stem`` (e.g. ``"book-online"``), in whichever chapter's folder it is."""
    found = [path for path in EVERY_SHIPPED_SCENE if path.stem == stem]
    assert len(found) == 1, f"no shipped scene {stem!r} in any chapter's scenes folder"
    return found[0]
