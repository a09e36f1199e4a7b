"""Fixtures shared by the cgfs test suite, and the ``mitsuba`` marker.

Paths to the project's files are in :mod:`tests.paths`.  Every test in a
``test_reference_*.py`` module is marked ``mitsuba`` (it runs Mitsuba 3), so
``pytest -m "not mitsuba"`` runs the core tests alone.
"""

from pathlib import Path

import pytest


def pytest_collection_modifyitems(config, items):
    for item in items:
        if item.path.name.startswith("test_reference_"):
            item.add_marker(pytest.mark.mitsuba)


@pytest.fixture
def scene_file(tmp_path):
    """Write TOML text to a scene file in a temporary folder; returns its path."""

    def write(text: str, name: str = "scene.toml") -> Path:
        path = tmp_path / name
        path.write_text(text)
        return path

    return write


@pytest.fixture
def cli(capsys):
    """Run ``cgfs ARGV`` in this process: returns ``(exit status, stdout, stderr)``."""
    from cgfs.cli import main

    def run(argv):
        try:
            code = main([str(a) for a in argv])
        except SystemExit as exit_:  # argparse's errors and --help exit
            code = exit_.code
        out, err = capsys.readouterr()
        return code, out, err

    return run
