"""The per-chapter teaching material, shipped inside the package as ``cgfs.chapters``.

In a checkout this is the repository's ``chapters/`` folder; in a wheel it is
installed beside the code, so scene files and exercises are found the same way
wherever cgfs runs.  Each chapter is a folder named ``NN-slug`` holding its
``chapter.toml`` (docs/teaching.md, "Adding a chapter").  The package
:mod:`cgfs.chapters.raytracer` holds what the book's raytracer chapters share:
how the step-through tells each listing function's story, and the relations
that describe wrong answers.
"""

from __future__ import annotations

import re
from pathlib import Path

from cgfs.errors import CgfsError

#: The folder holding every chapter's material.
CHAPTERS_DIR = Path(__file__).resolve().parent
#: The chapter the commands use when none is named.
CHAPTER = "04-shadows-and-reflections"
#: A chapter folder's name: two digits, a hyphen, a slug.
_FOLDER = re.compile(r"\d\d-[a-z0-9][a-z0-9-]*")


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
    return sorted(p.name for p in CHAPTERS_DIR.iterdir() if p.is_dir() and _FOLDER.fullmatch(p.name))


def teaching_folders() -> list[str]:
    """The chapters that have teaching material (a ``chapter.toml``), in the book's order."""
    return [name for name in chapter_folders() if (CHAPTERS_DIR / name / "chapter.toml").is_file()]


def every_shipped_scene() -> list[Path]:
    """Every chapter's scene files: chapter by chapter, each sorted by name."""
    return [path for chapter in chapter_folders() for path in shipped_scenes(chapter)]


def find_chapter(given: str | int | Path | None = None) -> Path:
    """The folder of the chapter ``given`` names; the default chapter when ``None``.

    ``given`` is a chapter number (``2``, ``"02"``), a shipped folder's name
    (``"02-basic-raytracing"``), or the path of a chapter folder elsewhere (a
    course's own chapter): a folder holding a ``chapter.toml``.
    """
    if given is None:
        return chapter_dir(CHAPTER)
    text = str(given).strip()
    shipped = teaching_folders()
    if text.isdigit():
        found = [name for name in shipped if int(name[:2]) == int(text)]
        if found:
            return chapter_dir(found[0])
    elif text in shipped:
        return chapter_dir(text)
    path = Path(text)
    if (path / "chapter.toml").is_file():
        return path.resolve()
    known = ", ".join(f"{int(name[:2])} ({name})" for name in shipped)
    if path.exists() or "/" in text or "\\" in text:
        raise CgfsError(f"--chapter {text}: not a chapter folder (it holds no chapter.toml)")
    raise CgfsError(f"--chapter {text}: no such chapter; the chapters are {known}, or a folder with a chapter.toml")
