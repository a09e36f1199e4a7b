"""canvas_to_viewport that returns a unit vector."""
import math


def canvas_to_viewport(x, y, scene, options):
    v = (x * scene.viewport_width / options.width, y * scene.viewport_height / options.height,
         scene.projection_distance)
    n = math.sqrt(v[0] ** 2 + v[1] ** 2 + v[2] ** 2)
    return (v[0] / n, v[1] / n, v[2] / n)
