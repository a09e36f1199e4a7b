"""canvas_to_viewport with floor division."""


def canvas_to_viewport(x, y, scene, options):
    return (
        x * scene.viewport_width // options.width,
        y * scene.viewport_height // options.height,
        scene.projection_distance,
    )
