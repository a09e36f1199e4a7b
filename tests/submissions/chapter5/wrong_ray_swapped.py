"""camera_ray that returns the direction first: (D, O) instead of (O, D)."""


def camera_ray(x, y, scene, options):
    D = multiply_mv(scene.camera_rotation, canvas_to_viewport(x, y, scene, options))
    return D, scene.camera_position
