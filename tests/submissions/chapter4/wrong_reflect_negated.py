"""reflect_ray written as R - 2 N <N, R>: the mirror image pointing the wrong way (catalogued)."""


def reflect_ray(R, N):
    k = 2 * (R[0] * N[0] + R[1] * N[1] + R[2] * N[2])
    return (R[0] - k * N[0], R[1] - k * N[1], R[2] - k * N[2])
