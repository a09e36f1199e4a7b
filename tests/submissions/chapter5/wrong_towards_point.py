from cgfs.vector import subtract


def camera_ray(x, y, scene, options):
    # the ray goes from the camera to the (turned) viewport point
    point = multiply_mv(scene.camera_rotation, canvas_to_viewport(x, y, scene, options))  # noqa: F821
    return scene.camera_position, subtract(point, scene.camera_position)
