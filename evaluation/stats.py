"""Success rates with 95 % Wilson score intervals.

:func:`wilson_interval` is the score interval of Wilson (1927) for a binomial
proportion: for k successes in n trials, p = k / n and

    centre = (p + z^2 / 2n) / (1 + z^2 / n)
    half   = z / (1 + z^2 / n) * sqrt(p (1 - p) / n + z^2 / 4n^2)

Unlike the normal ("Wald") interval it stays inside [0, 1] and is not empty
at k = 0 or k = n, which matters for the dozen-scene suites of the
dissertation. z = 1.959963984540054 is the 0.975 quantile of the standard
normal: a two-sided 95 % interval.

n == 0 gives (0.0, 1.0): no trial says nothing, so every rate is possible.
(NaN would say the same but is not valid JSON.)
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from analogy.errors import BadValueError

#: The 0.975 quantile of the standard normal distribution: two-sided 95 %.
Z95 = 1.959963984540054


def _check_counts(k, n) -> tuple[int, int]:
    """(k, n) as ints; ValueError unless 0 <= k <= n are whole numbers."""
    if isinstance(k, bool) or isinstance(n, bool) or int(k) != k or int(n) != n:
        raise BadValueError(f"expected whole numbers of successes and trials, got k={k!r}, n={n!r}")
    k, n = int(k), int(n)
    if n < 0 or not 0 <= k <= n:
        raise BadValueError(f"expected 0 <= k <= n, got k={k}, n={n}")
    return k, n


def wilson_interval(k, n, z: float = Z95) -> tuple[float, float]:
    """(lo, hi) Wilson score interval of k successes in n trials; (0.0, 1.0) when n == 0.

    The bounds are exactly 0.0 for k == 0 and 1.0 for k == n, and clipped into
    [0, 1] against rounding otherwise. Raises ValueError for counts with
    k < 0, k > n or fractions, or z <= 0.
    """
    k, n = _check_counts(k, n)
    if not z > 0:
        raise BadValueError(f"expected z > 0, got {z!r}")
    if n == 0:
        return 0.0, 1.0
    p = k / n
    z2 = z * z
    denominator = 1.0 + z2 / n
    centre = (p + z2 / (2 * n)) / denominator
    half = z / denominator * math.sqrt(p * (1.0 - p) / n + z2 / (4 * n * n))
    lo = 0.0 if k == 0 else max(0.0, centre - half)
    hi = 1.0 if k == n else min(1.0, centre + half)
    return lo, hi


@dataclass(frozen=True)
class Rate:
    """k successes of n, with the Wilson interval (lo, hi) at ``z``."""

    k: int
    n: int
    lo: float
    hi: float

    @property
    def rate(self) -> float | None:
        """k / n, or None when n == 0."""
        return self.k / self.n if self.n else None

    def as_list(self) -> list:
        """[k, n, lo, hi]: the JSON shape."""
        return [self.k, self.n, self.lo, self.hi]


def success_rate(outcomes, z: float = Z95) -> Rate:
    """The Rate of an iterable of booleans (True = success)."""
    values = [bool(v) for v in outcomes]
    k, n = sum(values), len(values)
    return Rate(k, n, *wilson_interval(k, n, z))


def rate_of(k, n, z: float = Z95) -> Rate:
    """The Rate of k successes in n trials."""
    k, n = _check_counts(k, n)
    return Rate(k, n, *wilson_interval(k, n, z))
