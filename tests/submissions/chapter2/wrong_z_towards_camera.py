"""canvas_to_viewport that puts the viewport behind the camera: z = -d, as in a right-handed camera."""


def canvas_to_viewport(x, y, scene, options):
    return (x * scene.viewport_width / options.width, y * scene.viewport_height / options.height,
            -scene.projection_distance)
