from cgfs.vector import dot


def multiply_mv(M, v):
    rows = [dot(row, v) for row in M]
    rows.reverse()
    return tuple(rows)
