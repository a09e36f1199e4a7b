"""canvas_to_viewport that converts x and y as if they were a screen column and row (chapter 1's formulas)."""


def canvas_to_viewport(x, y, scene, options):
    cx = x - options.width / 2
    cy = options.height / 2 - y
    return (cx * scene.viewport_width / options.width, cy * scene.viewport_height / options.height,
            scene.projection_distance)
