"""Without the `reference` extra (Mitsuba, Dr.Jit, scikit-image): cgfs checks and grades, and says what is missing."""

import subprocess
import sys

from .teaching import CHAPTER4

# A child in which the three optional packages cannot be imported, as in an install without the extra.
_BLOCK = """
import importlib.abc, sys
class Block(importlib.abc.MetaPathFinder):
    def find_spec(self, name, path=None, target=None):
        if name.split(".")[0] in ("mitsuba", "drjit", "skimage"):
            raise ModuleNotFoundError(name)
sys.meta_path.insert(0, Block())
import importlib.util
_find = importlib.util.find_spec
def find_spec(name, package=None):
    if name.split(".")[0] in ("mitsuba", "drjit", "skimage"):
        return None
    return _find(name, package)
importlib.util.find_spec = find_spec
from cgfs.cli import main
sys.exit(main(sys.argv[1:]))
"""


def run(*args, cwd):
    return subprocess.run(
        [sys.executable, "-c", _BLOCK, *map(str, args)], capture_output=True, text=True, cwd=cwd, timeout=120
    )


def test_without_the_reference_extra_grading_works_and_the_cross_check_says_what_is_missing(tmp_path):
    check = run("check", CHAPTER4 / "right_book_style.py", "--exercise", "reflect-ray", "--out", "img", cwd=tmp_path)
    assert check.returncode == 0, check.stderr
    grade = run("grade", CHAPTER4 / "right_book_style.py", "--out", "grades", "--exercise", "4.3", cwd=tmp_path)
    assert grade.returncode == 0, grade.stderr
    assert "mitsuba" not in grade.stderr.lower()
    for command in (
        ["conform", "--out", "report"],
        ["reference", "official-shadows-demo.toml"],
        ["compare", "a.png", "b.png"],
    ):
        result = run(*command, cwd=tmp_path)
        assert result.returncode == 2, command
        assert "pip install 'cgfs[reference]'" in result.stderr and "Traceback" not in result.stderr
    assert not (tmp_path / "report").exists()
