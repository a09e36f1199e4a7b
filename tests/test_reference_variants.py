"""Choosing the Mitsuba variant: the LLVM probe runs in a child and the fallback is safe."""

import os
import subprocess
import sys

import pytest

from cgfs.reference import variants

from .paths import SCENES_DIR

LIBLLVM_15 = "/usr/lib/x86_64-linux-gnu/libLLVM-15.so.1"
SCENE = SCENES_DIR / "official-shadows-demo.toml"


@pytest.mark.parametrize(
    "name, major",
    [
        ("libLLVM-15.so.1", 15),
        ("libLLVM.so.19.1", 19),
        ("libLLVM-14.0.6.so.1", 14),
        ("/usr/lib/libLLVM-17.so", 17),
        ("libLLVM.dylib", None),
        ("libLLVMSupport.a", None),
    ],
)
def test_llvm_major_is_read_from_the_file_name(name, major):
    assert variants.llvm_major(name) == major


def test_find_libllvm_ignores_versions_below_16(tmp_path):
    for name in ("libLLVM-14.so.1", "libLLVM-15.so.1", "libLLVM.so.18.1", "libLLVM-16.so"):
        (tmp_path / name).write_bytes(b"")
    found = variants.find_libllvm(dirs=[str(tmp_path)])
    assert found is not None and variants.llvm_major(found) == 18
    only_old = tmp_path / "old"
    only_old.mkdir()
    (only_old / "libLLVM-15.so.1").write_bytes(b"")
    assert variants.find_libllvm(dirs=[str(only_old)]) is None


@pytest.mark.skipif(not os.path.exists(LIBLLVM_15), reason="libLLVM 15 not installed here")
def test_probe_survives_the_libllvm_15_abort(monkeypatch):
    monkeypatch.delenv("CGFS_PROBE_FAIL", raising=False)
    works, reason = variants.probe_variant("llvm_ad_rgb", LIBLLVM_15)
    assert not works
    assert "signal" in reason or "LLVM" in reason


def test_forced_probe_failure_falls_back_to_scalar_with_one_notice(monkeypatch):
    monkeypatch.setenv("CGFS_PROBE_FAIL", "1")
    choice = variants.choose_variant()
    assert choice.variant == "scalar_rgb"
    assert choice.notice is not None and "\n" not in choice.notice
    assert "scalar_rgb" in choice.notice


def test_old_libllvm_in_the_environment_is_refused_before_probing(monkeypatch):
    monkeypatch.setenv("DRJIT_LIBLLVM_PATH", LIBLLVM_15)
    monkeypatch.setenv("CGFS_MITSUBA_VARIANT", "llvm_ad_rgb")
    choice = variants.choose_variant()
    assert choice.variant == "scalar_rgb"
    assert "older than LLVM 16" in choice.notice


def test_reference_command_runs_on_the_fallback(tmp_path):
    """The whole command, in a fresh process, with LLVM made to fail: a PNG and one notice line."""
    env = dict(os.environ, CGFS_PROBE_FAIL="1")
    out = tmp_path / "scalar.png"
    done = subprocess.run(
        [
            sys.executable,
            "-m",
            "cgfs",
            "reference",
            str(SCENE),
            "-o",
            str(out),
            "--size",
            "24x24",
            "--recursion-depth",
            "0",
        ],
        env=env,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert done.returncode == 0, done.stderr
    assert out.is_file()
    notice = [line for line in done.stderr.splitlines() if line.strip()]
    assert len(notice) == 1 and "falling back to scalar_rgb" in notice[0]
    assert "scalar_rgb" in done.stdout


@pytest.mark.skipif(not os.path.exists(LIBLLVM_15), reason="libLLVM 15 not installed here")
def test_the_libllvm_the_probe_approved_is_the_one_loaded(tmp_path):
    """Dr.Jit reads DRJIT_LIBLLVM_PATH at import: activate() must set it before importing Mitsuba."""
    program = (
        "import sys\n"
        "from cgfs.reference.variants import activate\n"
        "variant = activate()\n"
        "import drjit as dr, mitsuba as mi\n"
        "if variant.startswith('llvm'):\n"
        "    dr.eval(dr.arange(mi.Float, 4) * 2)\n"
        "loaded = [line.split()[-1] for line in open('/proc/self/maps') if 'libLLVM' in line]\n"
        "print(variant, loaded[0] if loaded else '-')\n"
    )
    env = {k: v for k, v in os.environ.items() if k not in ("DRJIT_LIBLLVM_PATH", "CGFS_PROBE_FAIL")}
    done = subprocess.run([sys.executable, "-c", program], env=env, capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    variant, library = done.stdout.split()
    if variant.startswith("llvm"):
        assert variants.llvm_major(library) >= variants.MIN_LLVM_MAJOR
