"""canvas_to_viewport that puts the viewport at z = 1 whatever d is."""


def canvas_to_viewport(x, y, scene, options):
    Vw, Vh = scene.viewport_width, scene.viewport_height
    Cw, Ch = options.width, options.height
    return (x * Vw / Cw, y * Vh / Ch, 1)
