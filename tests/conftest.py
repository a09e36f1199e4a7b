"""Shared paths and small scene builders for the cgfs test suite."""

from pathlib import Path

import pytest


@pytest.fixture
def scene_file(tmp_path):
    """Write TOML text to a scene file in a temporary folder; returns its path."""

    def write(text: str, name: str = "scene.toml") -> Path:
        path = tmp_path / name
        path.write_text(text)
        return path

    return write
