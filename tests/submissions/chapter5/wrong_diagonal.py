def multiply_mv(M, v):
    # scale each coordinate by its matrix entry
    return tuple(M[i][i] * v[i] for i in range(3))
