"""Chapter 5 with my own helpers: rows as dot products, and the viewport point worked out by hand."""

from cgfs.vector import dot


def row_times(row, vector):
    return dot(row, vector)


def multiply_mv(M, v):
    return tuple(row_times(row, v) for row in M)


def viewport_point(x, y, scene, options):
    return (
        x * scene.viewport_width / options.width,
        y * scene.viewport_height / options.height,
        scene.projection_distance,
    )


def camera_ray(x, y, scene, options):
    origin = tuple(scene.camera_position)
    direction = multiply_mv(scene.camera_rotation, viewport_point(x, y, scene, options))
    return origin, direction
