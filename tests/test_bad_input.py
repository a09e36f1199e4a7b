"""Bad input as a new user meets it: one short line, exit status 2, nothing written, nothing changed.

Each test reproduces one way in which a command or the API once failed
(a traceback, a hang, a half-written or overwritten file) and checks the
refusal instead.  Tests that could need much memory run in a child process
under an address-space limit, so a regression fails there instead of
allocating gigabytes here.
"""

import os
import resource
import signal
import stat
import struct
import subprocess
import sys
import zlib
from pathlib import Path

import numpy as np
import pytest

import cgfs
from cgfs import CgfsError, SceneError
from cgfs.files import staged_folder

from .paths import ROOT, scene_path
from .teaching import CHAPTER4

#: A right answer of chapter 4, the default chapter.
RIGHT4 = CHAPTER4 / "right_book_style.py"

DEMO = scene_path("official-reflections-demo")
SPHERE = "[[sphere]]\ncenter = [0, 0, 3]\nradius = 1\ncolor = [255, 0, 0]\n"
BIG = "1" + "0" * 400  # a whole number no float can hold


def snapshot(folder: Path) -> dict:
    """Every file under ``folder``: its bytes and mode (to prove nothing was written or changed)."""
    return {
        str(p.relative_to(folder)): (p.read_bytes() if p.is_file() else None, stat.S_IMODE(p.lstat().st_mode))
        for p in sorted(folder.rglob("*"))
    }


def assert_refused(argv, message, cli, folder: Path):
    """Exit 2 with one line containing ``message``; no file under ``folder`` appears or changes."""
    before = snapshot(folder)
    code, out, err = cli(argv)
    assert code == 2, (code, out, err)
    assert message in err, err
    assert err.count("\n") == 1 and "Traceback" not in err, err
    assert err.count("error:") == 1, err  # no doubled prefix
    assert snapshot(folder) == before, "something was written or changed"
    return err


def run_child(argv, *, memory_mb=None, file_bytes=None, env=None, timeout=120):
    """``cgfs ARGV`` in a child process, optionally under RLIMIT_AS / RLIMIT_FSIZE."""

    def limits():
        if memory_mb is not None:
            resource.setrlimit(resource.RLIMIT_AS, (memory_mb << 20, memory_mb << 20))
        if file_bytes is not None:
            signal.signal(signal.SIGXFSZ, signal.SIG_IGN)  # a too-large write fails with EFBIG instead
            resource.setrlimit(resource.RLIMIT_FSIZE, (file_bytes, file_bytes))

    child_env = {**os.environ, "OPENBLAS_NUM_THREADS": "1", "PYTHONWARNINGS": "ignore", **(env or {})}
    return subprocess.run(
        [sys.executable, "-m", "cgfs", *map(str, argv)],
        capture_output=True, text=True, timeout=timeout, preexec_fn=limits, env=child_env,
    )


def assert_child_refused(result, message):
    assert result.returncode == 2, (result.returncode, result.stderr[-2000:])
    assert message in result.stderr, result.stderr[-2000:]
    assert result.stderr.count("\n") == 1 and "Traceback" not in result.stderr, result.stderr[-2000:]


# ---- numbers no float can hold ----


@pytest.mark.parametrize(
    "text, key",
    [
        (SPHERE.replace("radius = 1", f"radius = {BIG}"), "radius"),
        (SPHERE.replace("[0, 0, 3]", f"[0, {BIG}, 3]"), "center"),
        (f'[[light]]\ntype = "ambient"\nintensity = {BIG}\n', "intensity"),
        (f"[render]\nshadow_epsilon = {BIG}\n", "shadow_epsilon"),
        (f"[canvas]\nwidth = {BIG}\n", "width"),
    ],
)
def test_a_whole_number_too_big_for_a_float(text, key, tmp_path, cli):
    scene = tmp_path / "big.toml"
    scene.write_text(text)
    for argv in (
        ["render", scene, "-o", tmp_path / "x.png"],
        ["reference", scene, "-o", tmp_path / "x.png"],
        ["conform", scene, "--out", tmp_path / "report"],
    ):
        err = assert_refused(argv, f"key '{key}'", cli, tmp_path)
        assert "401 digits" in err
    with pytest.raises(SceneError, match=f"key '{key}'"):
        cgfs.loads_scene(text)
    import tomllib

    with pytest.raises(SceneError, match=f"key '{key}'"):
        cgfs.scene_from_dict(tomllib.loads(text))


# ---- files that are not small regular text files ----


@pytest.mark.parametrize("opening, closing", [("[", "]"), ("{a = ", "}")], ids=["arrays", "inline tables"])
def test_deeply_nested_values(opening, closing, tmp_path, cli):
    scene = tmp_path / "deep.toml"
    scene.write_text("background = " + opening * 500 + "1" + closing * 500 + "\n")
    assert scene.stat().st_size < 4000
    assert_refused(["render", scene, "-o", tmp_path / "x.png"], "nested too deeply", cli, tmp_path)


@pytest.mark.parametrize("device", ["/dev/zero", "/dev/urandom"])
def test_a_device_is_not_read(device, tmp_path):
    result = run_child(["render", device, "-o", tmp_path / "x.png"], memory_mb=1024, timeout=60)  # endless bytes
    assert_child_refused(result, f"{device}: is a device, not a scene file")
    assert list(tmp_path.iterdir()) == []


def test_a_fifo_does_not_block(tmp_path):
    fifo = tmp_path / "scene.toml"
    os.mkfifo(fifo)
    result = run_child(["render", fifo, "-o", tmp_path / "x.png"], timeout=60)  # reading it would block forever
    assert_child_refused(result, "is a FIFO (named pipe), not a scene file")


def test_a_huge_file_is_refused_before_it_is_read(tmp_path, cli):
    from cgfs.scenefile import MAX_SCENE_BYTES

    scene = tmp_path / "huge.toml"
    with scene.open("wb") as f:  # sparse: no disk space used
        f.truncate(MAX_SCENE_BYTES + 1)
    assert_refused(["render", scene, "-o", tmp_path / "x.png"], "a scene file may have at most", cli, tmp_path)


def test_a_byte_order_mark_is_accepted(tmp_path):
    scene = tmp_path / "bom.toml"
    scene.write_bytes(b"\xef\xbb\xbf" + SPHERE.encode())
    assert cgfs.load_scene(scene).spheres[0].radius == 1.0
    assert cgfs.loads_scene("\ufeff" + SPHERE).spheres[0].radius == 1.0


# ---- spheres too small for float64 ----


@pytest.mark.parametrize(
    "center, radius", [("[0, 0, 3]", "1e-300"), ("[0, 0, 1e6]", "1e-12")], ids=["underflow", "below ulp"]
)
def test_a_vanishing_radius_is_refused(center, radius, tmp_path, cli):
    scene = tmp_path / "tiny.toml"
    scene.write_text(SPHERE.replace("[0, 0, 3]", center).replace("radius = 1", f"radius = {radius}"))
    for backend in cgfs.BACKENDS:
        argv = ["render", scene, "--backend", backend, "--size", "9x9", "-o", tmp_path / "x.png"]
        assert_refused(argv, "key 'radius'", cli, tmp_path)


@pytest.mark.parametrize("backend", cgfs.BACKENDS)
def test_a_hand_built_scene_is_checked_by_the_same_rules(backend):
    ball = cgfs.Sphere(center=(0.0, 0.0, 3.0), radius=0.0, color=(255.0, 0.0, 0.0))
    scene = cgfs.Scene(spheres=(ball,), lights=(cgfs.AmbientLight(1.0),))
    with pytest.raises(SceneError, match=r"^<Scene>: \[\[sphere\]\] 1, key 'radius': must be > 0, got 0$"):
        cgfs.render(scene, width=9, height=9, backend=backend)


# ---- memory ----


def _many_spheres(path: Path, count: int, side: int) -> Path:
    """A mirror ball around the camera (every ray hits and reflects) and ``count - 1`` small spheres."""
    rng = np.random.default_rng(4)
    parts = [f"[canvas]\nwidth = {side}\nheight = {side}\n",
             "[[sphere]]\ncenter = [0, 0, 0]\nradius = 50\ncolor = [200, 200, 200]\nreflective = 0.5\nspecular = 10\n"]
    for x, y, z in zip(rng.uniform(-4, 4, count - 1), rng.uniform(-4, 4, count - 1), rng.uniform(5, 15, count - 1)):
        parts.append(f"[[sphere]]\ncenter = [{x:.3f}, {y:.3f}, {z:.3f}]\nradius = 0.2\ncolor = [255, 0, 0]\n")
    parts.append('[[light]]\ntype = "ambient"\nintensity = 0.2\n[[light]]\ntype = "point"\nintensity = 0.6\n'
                 "position = [2, 1, 0]\n")
    path.write_text("".join(parts))
    return path


def test_many_spheres_are_traced_in_smaller_chunks_within_the_budget(tmp_path):
    # Unchunked, 160 x 160 rays among 1,000 spheres hold about 1.6 GB of per-sphere arrays.
    scene = _many_spheres(tmp_path / "many.toml", 1000, 160)
    result = run_child(["render", scene, "-o", tmp_path / "many.png", "-q"], memory_mb=1024,
                       env={"CGFS_MEMORY_BUDGET": "400M"}, timeout=300)
    assert result.returncode == 0, result.stderr[-2000:]
    assert cgfs.read_png(tmp_path / "many.png").shape == (160, 160, 3)


def test_chunking_by_sphere_count_changes_no_bit(tmp_path, monkeypatch):
    from cgfs import fast, memory

    scene = cgfs.load_scene(_many_spheres(tmp_path / "some.toml", 40, 24))
    options = cgfs.resolve_options(scene)
    whole = fast.render(scene, options)
    budget = memory.PIXEL_BYTES * 24 * 24 + memory.workers() * 7 * memory.chunk_ray_bytes(40)
    monkeypatch.setenv(memory.BUDGET_VARIABLE, str(budget))
    assert memory.rays_per_chunk(40, 24 * 24, fast.CHUNK_RAYS) == 7
    assert np.array_equal(fast.render(scene, options), whole)
    assert np.array_equal(cgfs.render(scene, options, backend="listing").canvas, whole)


@pytest.mark.parametrize("backend", cgfs.BACKENDS)
def test_a_canvas_beyond_the_budget_is_refused_before_allocating(backend, tmp_path):
    result = run_child(["render", DEMO, "--size", "16384x16384", "--backend", backend, "-o", tmp_path / "x.png"],
                       memory_mb=1024)
    assert_child_refused(result, "rendering 16384x16384 with 4 spheres needs about 28.0 GiB of memory")
    assert list(tmp_path.iterdir()) == []


def test_too_many_spheres_for_the_budget_are_refused(tmp_path, cli, monkeypatch):
    monkeypatch.setenv("CGFS_MEMORY_BUDGET", "2M")
    scene = _many_spheres(tmp_path / "many.toml", 1000, 8)
    assert_refused(["render", scene, "-o", tmp_path / "x.png"], "with 1,000 spheres needs about 4.5 MiB", cli,
                   tmp_path)
    monkeypatch.setenv("CGFS_MEMORY_BUDGET", "lots")
    assert_refused(["render", scene, "-o", tmp_path / "x.png"], "CGFS_MEMORY_BUDGET: must be a size", cli,
                   tmp_path)


# ---- images to compare ----


def _png(path: Path, width: int, height: int, bit_depth: int = 8, colour_type: int = 2, rows=None) -> Path:
    """A PNG written chunk by chunk, without holding its pixels: a blank image of any size in a few KB."""
    channels = {0: 1, 2: 3, 4: 2, 6: 4}[colour_type]
    row_bytes = (width * channels * bit_depth + 7) // 8
    compressor = zlib.compressobj(9)
    data = []
    for y in range(height):
        row = rows(y) if rows else bytes(row_bytes)
        data.append(compressor.compress(b"\0" + row))
    data.append(compressor.flush())

    def chunk(kind: bytes, body: bytes) -> bytes:
        return struct.pack(">I", len(body)) + kind + body + struct.pack(">I", zlib.crc32(kind + body))

    header = struct.pack(">IIBBBBB", width, height, bit_depth, colour_type, 0, 0, 0)
    path.write_bytes(b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", header) + chunk(b"IDAT", b"".join(data))
                     + chunk(b"IEND", b""))
    return path


@pytest.mark.parametrize("side, message", [(20000, "too many pixels to read safely"),
                                           (8000, "8000 x 8000 pixels is more than")])
def test_compare_refuses_images_too_large_to_compare(side, message, tmp_path):
    big = _png(tmp_path / "big.png", side, side, bit_depth=1, colour_type=0)
    assert big.stat().st_size < 100_000
    result = run_child(["compare", big, big], memory_mb=1536, timeout=300)
    assert_child_refused(result, message)


def test_compare_reads_no_fifo_or_device(tmp_path):
    os.mkfifo(tmp_path / "a.png")
    result = run_child(["compare", tmp_path / "a.png", "/dev/zero"], memory_mb=1024, timeout=60)
    assert_child_refused(result, "a.png: not a regular file")


def test_compare_scales_16_bit_grey_instead_of_clipping(tmp_path, cli):
    from PIL import Image

    grey = np.random.default_rng(1).integers(0, 256, (40, 50), dtype=np.uint16)
    Image.fromarray((grey * 257).astype(np.uint16)).save(tmp_path / "deep.png")
    Image.fromarray(grey.astype(np.uint8)).save(tmp_path / "flat.png")
    assert Image.open(tmp_path / "deep.png").mode.startswith("I;16")
    code, out, err = cli(["compare", tmp_path / "deep.png", tmp_path / "flat.png"])
    assert code == 0, err
    assert out.startswith("SSIM 1.000000; max |A-B| 0,")


def test_compare_refuses_transparency_and_keeps_opaque_alpha(tmp_path, cli):
    from PIL import Image

    rgba = np.full((20, 20, 4), 255, dtype=np.uint8)
    Image.fromarray(rgba).save(tmp_path / "opaque.png")
    Image.fromarray(rgba[:, :, :3].copy()).save(tmp_path / "rgb.png")
    code, out, _ = cli(["compare", tmp_path / "opaque.png", tmp_path / "rgb.png"])
    assert code == 0 and out.startswith("SSIM 1.000000")
    rgba[:5, :, 3] = 0
    Image.fromarray(rgba).save(tmp_path / "holes.png")
    assert_refused(["compare", tmp_path / "holes.png", tmp_path / "rgb.png"], "100 pixels are not opaque", cli,
                   tmp_path)


# ---- samples per pixel ----


@pytest.mark.parametrize("spp, message", [("4294967296", "must be a whole number from 1 to 1048576"),
                                          ("1e25", "must be a whole number from 1 to 1048576, got '1e25'")])
def test_spp_beyond_mitsuba_is_refused(spp, message, tmp_path, cli):
    assert_refused(["reference", DEMO, "--mode", "physical", "--spp", spp, "-o", tmp_path / "x.png"], message, cli,
                   tmp_path)


def test_samples_beyond_one_mitsuba_pass_are_refused(tmp_path, cli):
    argv = ["reference", DEMO, "--mode", "physical", "--spp", "65536", "--size", "600x600", "-o", tmp_path / "x.png"]
    assert_refused(argv, "is 23,592,960,000 samples, more than Mitsuba's", cli, tmp_path)


# ---- outputs ----


def test_export_xml_at_a_folder_is_refused_before_the_png(tmp_path, cli):
    (tmp_path / "scene.xml").mkdir()
    argv = ["reference", DEMO, "-o", tmp_path / "x.png", "--export-xml", tmp_path / "scene.xml"]
    assert_refused(argv, "scene.xml: is a folder", cli, tmp_path)


def test_a_scene_named_png_is_not_overwritten(tmp_path, cli, monkeypatch):
    monkeypatch.chdir(tmp_path)
    Path("scene.png").write_text(SPHERE)
    assert_refused(["render", "scene.png"], "scene.png: is also an input of this command", cli, tmp_path)


def test_compare_does_not_write_its_heatmap_over_an_input(tmp_path, cli):
    cgfs.write_png(tmp_path / "a.png", np.zeros((10, 10, 3), np.uint8))
    cgfs.write_png(tmp_path / "b.png", np.full((10, 10, 3), 9, np.uint8))
    argv = ["compare", tmp_path / "a.png", tmp_path / "b.png", "--heatmap", tmp_path / "a.png"]
    assert_refused(argv, "a.png: is also an input", cli, tmp_path)


def test_overwriting_keeps_the_file_mode(tmp_path, cli):
    private = tmp_path / "private.png"
    private.write_bytes(b"old")
    private.chmod(0o600)
    assert cli(["render", DEMO, "--size", "8x8", "-q", "-o", private])[0] == 0
    assert stat.S_IMODE(private.stat().st_mode) == 0o600
    assert private.read_bytes().startswith(b"\x89PNG")


def test_an_unwritable_folder_is_found_before_rendering(tmp_path):
    # /sys refuses new files even to root.  The listing backend would take minutes at this size.
    result = run_child(["render", DEMO, "--backend", "listing", "--size", "3000x3000", "-o", "/sys/x.png"], timeout=60)
    assert_child_refused(result, "/sys/x.png: cannot write in folder '/sys': Permission denied")


def test_a_failed_write_names_the_users_file_and_leaves_the_old_one(tmp_path):
    # RLIMIT_FSIZE stands in for a full disk: the write fails part way, as with ENOSPC.
    target = tmp_path / "keep.png"
    target.write_bytes(b"old")
    result = run_child(["render", DEMO, "--size", "64x64", "-q", "-o", target], file_bytes=1000)
    assert_child_refused(result, f"{target}: cannot write: File too large")
    assert ".tmp" not in result.stderr
    assert target.read_bytes() == b"old" and [p.name for p in tmp_path.iterdir()] == ["keep.png"]


#: Every command that fills a folder of results, with ``{out}`` for that folder.
FOLDER_COMMANDS = {
    "check": ["check", RIGHT4, "--out", "{out}"],
    "grade": ["grade", RIGHT4, "--out", "{out}"],
    "exercise start": ["exercise", "start", "{out}"],
    "conform": ["conform", DEMO, "--out", "{out}", "--size", "7x7"],
}


@pytest.mark.parametrize("command", sorted(FOLDER_COMMANDS))
@pytest.mark.parametrize("where, message", [("a-file", "exists and is not a folder"),
                                            ("missing/out", "its parent folder does not exist")])
def test_a_results_folder_that_cannot_be_is_refused_before_any_work(command, where, message, tmp_path, cli):
    (tmp_path / "a-file").write_text("not a folder")
    argv = [str(a).replace("{out}", str(tmp_path / where)) for a in FOLDER_COMMANDS[command]]
    assert_refused(argv, f"{tmp_path / where}: {message}", cli, tmp_path)


def test_conform_too_small_a_size_is_refused_before_any_folder(tmp_path, cli):
    err = assert_refused(
        ["conform", DEMO, "--out", tmp_path / "report", "--size", "5x5"], "each side must be at least 7", cli, tmp_path
    )
    assert "cgfs: error: cgfs" not in err


def test_an_interrupted_report_leaves_the_old_one_whole(tmp_path):
    report = tmp_path / "report"
    (report / "demo").mkdir(parents=True)
    (report / "conformance.json").write_text('{"old": true}\n')
    (report / "demo" / "shadows_mask.png").write_bytes(b"old figure")
    before = snapshot(tmp_path)
    with pytest.raises(KeyboardInterrupt):
        with staged_folder(report, last="conformance.json") as staging:
            (staging / "demo").mkdir()
            (staging / "demo" / "shadows_mask.png").write_bytes(b"new figure")
            raise KeyboardInterrupt
    assert snapshot(tmp_path) == before

    with staged_folder(report, last="conformance.json") as staging:
        (staging / "demo").mkdir()
        (staging / "demo" / "shadows_mask.png").write_bytes(b"new figure")
        (staging / "conformance.json").write_text('{"new": true}\n')
    assert (report / "conformance.json").read_text() == '{"new": true}\n'
    assert (report / "demo" / "shadows_mask.png").read_bytes() == b"new figure"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["report"]


@pytest.mark.parametrize(
    "argv, message",
    [
        (["render", DEMO, "--size", "-5x5"], "argument --size: width must be a whole number from 1 to 16384, got -5"),
        (["render", DEMO, "--recursion-depth", "-3"], "argument --recursion-depth: must be a whole number from 0"),
        (["render", DEMO, "--shadow-epsilon", "-.5"], "argument --shadow-epsilon: must be a finite number >= 0"),
        (["render", DEMO, "-o", "afile/x.png"], "afile/x.png: 'afile' is a file, not a folder"),
        (["render", DEMO, "-o", "afile/deeper/x.png"], "'afile' is a file, not a folder"),
    ],
)
def test_flag_values_get_their_own_message(argv, message, tmp_path, cli, monkeypatch):
    monkeypatch.chdir(tmp_path)
    Path("afile").write_text("not a folder")
    assert_refused(argv, message, cli, tmp_path)


# ---- the Python API ----


def test_api_type_errors_are_cgfs_errors():
    with pytest.raises(SceneError, match="a scene must be a table .*, got the string 'str'"):
        cgfs.scene_from_dict("str")
    with pytest.raises(SceneError, match="loads_scene needs TOML text"):
        cgfs.loads_scene(None)
    with pytest.raises(SceneError, match="got None"):
        cgfs.render(None)
    with pytest.raises(SceneError, match=r"read a scene file with cgfs.load_scene\('path.toml'\)"):
        cgfs.render("path.toml")
    with pytest.raises(CgfsError, match="resolve_options needs a cgfs Scene"):
        cgfs.resolve_options(None)
    assert cgfs.loads_scene(SPHERE.encode()).spheres[0].radius == 1.0


def test_numpy_numbers_are_numbers():
    scene = cgfs.scene_from_dict(
        {
            "canvas": {"width": np.int64(32), "height": np.int32(24)},
            "render": {"recursion_depth": np.int16(2), "shadow_epsilon": np.float32(0.5)},
            "sphere": [{"center": np.array([0.0, 0.0, 3.0]), "radius": np.float64(1), "color": (255, np.uint8(9), 0)}],
        }
    )
    assert (scene.canvas_width, scene.canvas_height, scene.render.recursion_depth) == (32, 24, 2)
    assert type(scene.canvas_width) is int and type(scene.spheres[0].center[2]) is float
    assert scene.spheres[0].color == (255.0, 9.0, 0.0)
    options = cgfs.RenderOptions(width=np.int64(8), height=np.int64(8), shadow_epsilon=np.float32(0.25))
    assert cgfs.render(scene, options).pixels.shape == (8, 8, 3)


# ---- an incomplete install ----


def test_the_commands_do_not_import_each_other():
    code = "import sys, cgfs.reference.cli; assert 'cgfs.cli' not in sys.modules, 'import loop'"
    subprocess.run([sys.executable, "-c", code], check=True, cwd=ROOT)


def test_an_incomplete_install_fails_loudly(tmp_path):
    code = (
        "import sys; sys.modules['cgfs.reference.cli'] = None\n"  # as if the cross-check were not installed
        "from cgfs.cli import main; sys.exit(main(sys.argv[1:]))"
    )
    result = subprocess.run(
        [sys.executable, "-c", code, "render", str(DEMO), "-o", str(tmp_path / "x.png")], capture_output=True, text=True
    )
    assert result.returncode == 2
    assert result.stderr.startswith(
        "cgfs: error: the install is incomplete: cannot load the commands of cgfs.reference.cli"
    )
    assert result.stderr.count("\n") == 1
    assert list(tmp_path.iterdir()) == []


@pytest.mark.mitsuba
def test_conform_interrupted_over_an_old_report_leaves_it_whole(tmp_path):
    import time

    report = tmp_path / "report"
    report.mkdir()
    (report / "conformance.json").write_text('{"old": true}\n')
    before = snapshot(tmp_path)
    child = subprocess.Popen([sys.executable, "-m", "cgfs", "conform", "--out", str(report), "--size", "64x64"],
                             stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 120
    while not list(tmp_path.glob(".report.*.partial/*/*.png")):  # the first new figure, in the staging folder
        assert child.poll() is None and time.monotonic() < deadline, "conform ended before writing a figure"
        time.sleep(0.01)
    child.send_signal(signal.SIGINT)
    _, err = child.communicate(timeout=60)
    assert child.returncode == 130 and err.strip().endswith("cgfs: interrupted"), err
    assert snapshot(tmp_path) == before


@pytest.mark.parametrize(
    "setting, words",
    [
        ({"CGFS_SANDBOX": "nonsense"}, "CGFS_SANDBOX=nonsense: unknown sandbox level"),
        ({"CGFS_CHILD_PYTHON": "/no/such/python"}, "CGFS_CHILD_PYTHON=/no/such/python: not an executable file"),
        ({"CGFS_SANDBOX_UID_BASE": "abc"}, "CGFS_SANDBOX_UID_BASE=abc: not a whole number"),
        ({"CGFS_SANDBOX_LOCKS": "{open}"}, "lock folder must be owned by uid"),
    ],
)
def test_a_bad_sandbox_setting_is_one_line_before_any_thread_starts(setting, words, tmp_path):
    if ("CGFS_SANDBOX_UID_BASE" in setting or "CGFS_SANDBOX_LOCKS" in setting) and os.geteuid() != 0:
        pytest.skip("the uid pool is used as root only")
    shared = tmp_path / "locks"
    shared.mkdir(mode=0o755)
    shared.chmod(0o755)
    env = {**os.environ, **{k: v.format(open=shared) for k, v in setting.items()}}
    command = [sys.executable, "-m", "cgfs", "check", str(RIGHT4)]
    for _ in range(3):  # a thread left running once printed a traceback at shutdown, now and then
        done = subprocess.run(command, capture_output=True, text=True, env=env, timeout=120)
        assert done.returncode == 2, done.stderr
        assert done.stderr.count("\n") == 1 and words in done.stderr and done.stdout == "", done.stderr


def test_a_class_folder_others_can_read_is_refused_where_a_child_could_read_it(tmp_path, cli, monkeypatch):
    """At a level with neither a mount namespace nor Landlock, a world-readable export is not graded: one line."""
    from cgfs.teaching.isolation import landlock, sandbox

    from .teaching import rlimits_level_env

    env = rlimits_level_env()
    if env is None:
        pytest.skip("rlimits+uid with the system's Python does not work here")
    for name, value in env.items():
        monkeypatch.setenv(name, value)
    export = tmp_path / "export"
    export.mkdir()
    (export / "alice.py").write_text((RIGHT4).read_text())
    for path in (tmp_path, export):
        path.chmod(0o755)
    out = tmp_path / "grades"
    monkeypatch.setattr(landlock, "abi", lambda: 0)
    code, stdout, err = cli(["grade", export, "--out", out, "--exercise", "4.4", "-q"])
    assert code == 2 and err.count("\n") == 1 and "can be read by other users" in err, err
    assert "chmod -R go-rwx" in err and not (out / "grades.csv").exists()
    export.chmod(0o700)  # made private, as the message says: graded
    code, stdout, err = cli(["grade", export, "--out", out, "--exercise", "4.4", "-q"])
    assert code == 0 and (out / "grades.csv").exists(), err
    assert sandbox.probe() == "rlimits+uid"
