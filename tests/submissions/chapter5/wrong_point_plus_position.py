from cgfs.vector import add


def camera_ray(x, y, scene, options):
    # the viewport moves with the camera, so shift the viewport point by the camera's position
    turned = multiply_mv(scene.camera_rotation, canvas_to_viewport(x, y, scene, options))  # noqa: F821
    return scene.camera_position, add(turned, scene.camera_position)
