import math


def camera_ray(x, y, scene, options):
    D = multiply_mv(scene.camera_rotation, canvas_to_viewport(x, y, scene, options))  # noqa: F821
    size = math.sqrt(D[0] ** 2 + D[1] ** 2 + D[2] ** 2)
    return scene.camera_position, (D[0] / size, D[1] / size, D[2] / size)
