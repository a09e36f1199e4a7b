"""canvas_to_viewport that turns y around, as if canvas y pointed down the screen."""


def canvas_to_viewport(x, y, scene, options):
    vx = x * scene.viewport_width / options.width
    vy = -y * scene.viewport_height / options.height  # rows go down the screen
    return (vx, vy, scene.projection_distance)
