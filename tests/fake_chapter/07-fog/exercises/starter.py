"""The fog chapter: write fog(color, t)."""


def fog(color, t):
    """The colour seen through fog at ray parameter t."""
    raise NotImplementedError
