"""CanvasToViewport, PutPixel and the main loop's canvas coordinates, by hand."""

import numpy as np
import pytest

import cgfs
from cgfs import RenderOptions, Scene, Sphere
from cgfs.listing import canvas_to_viewport, put_pixel
from cgfs.pixels import new_canvas

EMPTY = Scene(spheres=(), lights=(), viewport_width=2.0, viewport_height=1.0, projection_distance=1.5)


def test_canvas_to_viewport_maps_corners_and_keeps_d():
    opts = RenderOptions(width=600, height=300)
    assert canvas_to_viewport(0, 0, EMPTY, opts) == (0.0, 0.0, 1.5)
    assert canvas_to_viewport(-300, -150, EMPTY, opts) == (-1.0, -0.5, 1.5)
    assert canvas_to_viewport(150, 75, EMPTY, opts) == (0.5, 0.25, 1.5)


def test_put_pixel_puts_y_up_and_the_origin_in_the_middle():
    canvas = new_canvas(4, 2)
    put_pixel(canvas, -2, 0, (1.0, 0.0, 0.0))  # top-left: column 0, row 2/2 - 0 - 1 = 0
    put_pixel(canvas, 1, -1, (0.0, 2.0, 0.0))  # bottom-right: column 3, row 1
    put_pixel(canvas, 2, 0, (9.0, 9.0, 9.0))  # off the canvas: ignored
    assert canvas[0, 0].tolist() == [1.0, 0.0, 0.0]
    assert canvas[1, 3].tolist() == [0.0, 2.0, 0.0]
    assert canvas.sum() == 3.0


@pytest.mark.parametrize("backend", ["listing", "fast", "numpy"])
@pytest.mark.parametrize("size", [(5, 3), (4, 4), (1, 1), (7, 2)])
def test_every_pixel_is_painted_once_even_for_odd_sizes(backend, size):
    scene = Scene(spheres=(), lights=(), background=(10.0, 20.0, 30.0))
    canvas = cgfs.render(scene, RenderOptions(*size), backend=backend).canvas
    assert canvas.shape == (size[1], size[0], 3)
    assert (canvas == np.array([10.0, 20.0, 30.0])).all()


@pytest.mark.parametrize("backend", ["listing", "fast", "numpy"])
def test_image_is_not_mirrored(backend):
    # a sphere to the right (+x) and up (+y) must land in the top-right quadrant
    ball = Sphere(center=(1.0, 1.0, 4.0), radius=0.5, color=(255.0, 255.0, 255.0))
    scene = Scene(spheres=(ball,), lights=(cgfs.AmbientLight(1.0),), background=(0.0, 0.0, 0.0))
    pixels = cgfs.render(scene, RenderOptions(40, 40), backend=backend).pixels.any(axis=2)
    rows, cols = np.nonzero(pixels)
    assert rows.size > 0 and rows.max() < 20 and cols.min() >= 20


# ---- PNG files (cgfs.canvas.encode_png) ----


@pytest.mark.parametrize("size", [(1, 1), (5, 3), (2, 7), (257, 64)])
def test_png_files_read_back_exactly(tmp_path, size):
    rng = np.random.default_rng(sum(size))
    pixels = rng.integers(0, 256, (size[1], size[0], 3), dtype=np.uint8)
    pixels[size[1] // 2 :] = pixels[0]  # flat rows too, where the Up filter gives zeros
    path = cgfs.write_png(tmp_path / "p.png", pixels)
    assert np.array_equal(cgfs.read_png(path), pixels)  # decoded by Pillow


def test_png_of_a_render_is_what_jupyter_shows(tmp_path):
    from PIL import Image

    image = cgfs.render(Scene(spheres=(), lights=(), background=(250.0, 3.0, 128.0)), RenderOptions(6, 4))
    path = image.save(tmp_path / "r.png")
    assert path.read_bytes() == image._repr_png_()
    with Image.open(path) as png:
        assert (png.format, png.mode, png.size) == ("PNG", "RGB", (6, 4))
        assert png.getpixel((5, 3)) == (250, 3, 128)


def test_png_writer_refuses_what_is_not_rgb_bytes(tmp_path):
    with pytest.raises(ValueError, match=r"write_png needs an \(H, W, 3\) uint8 array, got float64"):
        cgfs.write_png(tmp_path / "x.png", np.zeros((2, 2, 3)))
    assert not (tmp_path / "x.png").exists()
