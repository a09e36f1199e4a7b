"""Which ray parameters ``t`` count as lying between ``t_min`` and ``t_max``.

The chapter's listing writes the test as a closed interval, ``t in [t_min,
t_max]``; the official online demos compare strictly, ``t_min < t < t_max``.
The two differ only for roots that land exactly on a bound, which is rare at
``t_min = 0.001`` but common at ``t_min = 0``, where a surface point finds
itself at ``t = 0``.  This module is the one place that question is answered;
everything else asks :meth:`Interval.contains`.
"""

from enum import Enum


class Interval(str, Enum):
    """The interval convention of every ray-parameter test."""

    CLOSED = "closed"  #: ``t_min <= t <= t_max``, as the listing writes it
    OPEN = "open"  #: ``t_min < t < t_max``, as the official demos compare

    def contains(self, t, t_min, t_max):
        """Whether ``t`` lies in the interval from ``t_min`` to ``t_max``.

        Works on Python floats and, elementwise, on numpy arrays (the
        comparisons are combined with ``&`` for that reason).
        """
        if self is Interval.CLOSED:
            return (t_min <= t) & (t <= t_max)
        return (t_min < t) & (t < t_max)
