def multiply_mv(M, v):
    result = []
    for i in range(3):
        s = 0
        for j in range(2):
            s += M[i][j] * v[j]
        result.append(s)
    return (result[0], result[1], result[2])
