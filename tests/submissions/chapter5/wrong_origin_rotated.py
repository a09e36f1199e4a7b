def camera_ray(x, y, scene, options):
    R = scene.camera_rotation
    # turn the whole camera: where it is and where it looks
    O = multiply_mv(R, scene.camera_position)  # noqa: F821
    D = multiply_mv(R, canvas_to_viewport(x, y, scene, options))  # noqa: F821
    return O, D
