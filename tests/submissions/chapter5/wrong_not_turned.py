def camera_ray(x, y, scene, options):
    # moving the camera is enough: start the ray there
    direction = canvas_to_viewport(x, y, scene, options)  # noqa: F821
    return scene.camera_position, direction
