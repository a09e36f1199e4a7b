"""canvas_to_viewport that takes Cw and Ch from the scene file."""


def canvas_to_viewport(x, y, scene, options):
    Cw = scene.canvas_width
    Ch = scene.canvas_height
    return (x * scene.viewport_width / Cw, y * scene.viewport_height / Ch, scene.projection_distance)
