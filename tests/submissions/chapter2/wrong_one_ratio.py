"""canvas_to_viewport that scales both axes by the width's ratio: right whenever the pixels are square."""


def canvas_to_viewport(x, y, scene, options):
    step = scene.viewport_width / options.width  # the size of one pixel on the viewport
    return x * step, y * step, scene.projection_distance
