"""Chapter 5 written out in full: nine products, no loops, and the rotation applied inline."""


def multiply_mv(M, v):
    (a, b, c), (d, e, f), (g, h, k) = M
    x, y, z = v
    return (a * x + b * y + c * z, d * x + e * y + f * z, g * x + h * y + k * z)


def camera_ray(x, y, scene, options):
    vx = x * scene.viewport_width / options.width
    vy = y * scene.viewport_height / options.height
    vz = scene.projection_distance
    R = scene.camera_rotation
    D = (
        R[0][0] * vx + R[0][1] * vy + R[0][2] * vz,
        R[1][0] * vx + R[1][1] * vy + R[1][2] * vz,
        R[2][0] * vx + R[2][1] * vy + R[2][2] * vz,
    )
    return scene.camera_position, D
