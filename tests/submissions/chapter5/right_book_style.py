"""Chapter 5 as the book's demo writes it: MultiplyMV with two loops, the main loop's ray of listing 5-1."""


def multiply_mv(M, v):
    result = [0.0, 0.0, 0.0]
    for i in range(3):
        for j in range(3):
            result[i] += v[j] * M[i][j]
    return (result[0], result[1], result[2])


def camera_ray(x, y, scene, options):
    D = multiply_mv(scene.camera_rotation, canvas_to_viewport(x, y, scene, options))  # noqa: F821
    return scene.camera_position, D
