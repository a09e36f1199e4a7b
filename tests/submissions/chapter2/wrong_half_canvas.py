"""canvas_to_viewport that maps half the canvas onto the whole viewport."""


def canvas_to_viewport(x, y, scene, options):
    return (
        x * scene.viewport_width / (options.width / 2),
        y * scene.viewport_height / (options.height / 2),
        scene.projection_distance,
    )
