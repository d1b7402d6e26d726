"""Statistics of the tables: the Wilson score interval of a proportion."""

from __future__ import annotations

import math


def wilson(k: int, n: int, z: float = 1.96) -> tuple[float, float]:
    """95 % Wilson score interval of a proportion k/n."""
    if n == 0:
        return (0.0, 1.0)
    p = k / n
    den = 1 + z * z / n
    centre = (p + z * z / (2 * n)) / den
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / den
    # At k = 0 and k = n the interval's end is 0 or 1 exactly; in floating point centre +- half rounds to
    # either side of it (1 - 1e-16 for 6 of 6), which put the rate outside its own interval
    low = 0.0 if k == 0 else max(0.0, centre - half)
    high = 1.0 if k == n else min(1.0, centre + half)
    return low, high


def figure(x, fmt=".2f") -> str:
    """A number as a table prints it: ``fmt``, or ``-`` for none."""
    return "-" if x is None else format(x, fmt)
