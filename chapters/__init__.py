"""The per-chapter teaching material, shipped inside the package as ``cgfs.chapters``.

In a checkout this is the repository's ``chapters/`` folder; in a wheel it is
installed beside the code, so scene files and exercises are found the same way
wherever cgfs runs.  Each chapter is a folder named ``NN-slug``.
"""

from __future__ import annotations

from pathlib import Path

#: The folder holding every chapter's material.
CHAPTERS_DIR = Path(__file__).resolve().parent
#: The chapter this package implements.
CHAPTER = "04-shadows-and-reflections"


def chapter_dir(chapter: str = CHAPTER) -> Path:
    """The folder of one chapter's material (scenes, exercises, catalogue)."""
    return CHAPTERS_DIR / chapter


def scenes_dir(chapter: str = CHAPTER) -> Path:
    """The folder of a chapter's scene files."""
    return chapter_dir(chapter) / "scenes"


def shipped_scenes(chapter: str = CHAPTER) -> list[Path]:
    """A chapter's scene files, sorted by name."""
    return sorted(scenes_dir(chapter).glob("*.toml"))


def chapter_folders() -> list[str]:
    """The name of every chapter's folder (``NN-slug``), in the book's order."""
    return sorted(p.name for p in CHAPTERS_DIR.iterdir() if p.is_dir() and p.name[:2].isdigit() and p.name[2] == "-")


def every_shipped_scene() -> list[Path]:
    """Every chapter's scene files: chapter by chapter, each sorted by name."""
    return [path for chapter in chapter_folders() for path in shipped_scenes(chapter)]
