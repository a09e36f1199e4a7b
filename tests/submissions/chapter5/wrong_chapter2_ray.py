def camera_ray(x, y, scene, options):
    # the main loop of chapter 2, unchanged
    O = (0.0, 0.0, 0.0)
    D = canvas_to_viewport(x, y, scene, options)  # noqa: F821
    return O, D
