def multiply_mv(M, v):
    # go through the matrix column by column
    out = []
    for col in range(3):
        total = 0.0
        for k in range(3):
            total += M[k][col] * v[k]
        out.append(total)
    return tuple(out)
