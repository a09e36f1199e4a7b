"""``cgfs exercise start``: copy a chapter's starter, READMEs and notebook into a student's folder."""

from __future__ import annotations

from pathlib import Path

from ...errors import CgfsError
from ...files import check_output_folder, write_atomically
from .chapter import Chapter

#: The walkthrough notebook shipped in the exercises folder.
NOTEBOOK_NAME = "walkthrough.ipynb"


def write_starter(chapter: Chapter, folder: Path) -> list[Path]:
    """Write the starter (named as the chapter's ``chapter.toml`` says), the overview and each README into ``folder``.

    Refuses (a one-line :class:`CgfsError`) when ``folder`` already holds a
    starter, so a student's work is never overwritten.  Every file is
    written atomically; ``folder`` is created if its parent exists.
    """
    folder = Path(folder)
    starter = folder / chapter.contract.starter
    if starter.exists():
        raise CgfsError(f"{starter}: already exists; not overwriting your work (choose another folder)")
    check_output_folder(folder)
    files = {
        folder / "README.md": chapter.exercises_dir / "README.md",
        folder / NOTEBOOK_NAME: chapter.exercises_dir / NOTEBOOK_NAME,
    }
    for e in chapter.exercises:
        files[folder / "exercises" / e.folder.name / "README.md"] = e.readme
    missing = next((source for source in [*files.values(), chapter.starter] if not source.is_file()), None)
    if missing is not None:
        raise CgfsError(f"{missing}: part of the exercise material is missing (is the cgfs install complete?)")
    folder.mkdir(exist_ok=True)
    written = []
    for target, source in files.items():
        target.parent.mkdir(parents=True, exist_ok=True)
        written.append(write_atomically(target, source.read_bytes()))
    written.append(write_atomically(starter, chapter.starter.read_bytes()))  # last: its presence means "done"
    return written
