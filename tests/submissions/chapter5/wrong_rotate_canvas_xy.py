def camera_ray(x, y, scene, options):
    # turn the canvas point, then find where it lands on the viewport
    p = multiply_mv(scene.camera_rotation, (x, y, scene.projection_distance))  # noqa: F821
    return scene.camera_position, canvas_to_viewport(p[0], p[1], scene, options)  # noqa: F821
