def camera_ray(x, y, scene, options):
    vx = x * scene.viewport_width / options.width
    vy = y * scene.viewport_height / options.height
    return scene.camera_position, multiply_mv(scene.camera_rotation, (vx, vy, 1.0))  # noqa: F821
