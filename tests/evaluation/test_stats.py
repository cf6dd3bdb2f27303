"""evaluation.stats: Wilson score intervals against textbook values, scipy, and their properties."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest

from evaluation.stats import Z95, Rate, rate_of, success_rate, wilson_interval

# Wilson 95 % intervals as printed in the textbooks (Newcombe 1998, Table I; Agresti & Coull 1998).
TEXTBOOK = [
    (0, 10, 0.0, 0.2775),
    (10, 10, 0.7225, 1.0),
    (5, 10, 0.2366, 0.7634),
    (1, 10, 0.0179, 0.4042),
    (81, 263, 0.2553, 0.3662),
    (15, 148, 0.0624, 0.1605),
]


@pytest.mark.parametrize("k, n, lo, hi", TEXTBOOK)
def test_textbook_values(k, n, lo, hi):
    got = wilson_interval(k, n)
    assert got[0] == pytest.approx(lo, abs=1e-4)
    assert got[1] == pytest.approx(hi, abs=1e-4)


def test_bounds_are_exact_at_none_and_all():
    for n in (1, 2, 7, 12, 200):
        assert wilson_interval(0, n)[0] == 0.0
        assert wilson_interval(n, n)[1] == 1.0


def test_no_trials_means_every_rate_is_possible():
    assert wilson_interval(0, 0) == (0.0, 1.0)
    assert rate_of(0, 0).rate is None


def test_agrees_with_scipy():
    binomtest = pytest.importorskip("scipy.stats").binomtest
    rng = np.random.default_rng(7)
    for _ in range(200):
        n = int(rng.integers(1, 300))
        k = int(rng.integers(0, n + 1))
        ci = binomtest(k, n).proportion_ci(confidence_level=0.95, method="wilson")
        lo, hi = wilson_interval(k, n)
        assert lo == pytest.approx(ci.low, abs=1e-9)
        assert hi == pytest.approx(ci.high, abs=1e-9)


def test_properties_seeded():
    rng = np.random.default_rng(11)
    for _ in range(500):
        n = int(rng.integers(1, 1000))
        k = int(rng.integers(0, n + 1))
        lo, hi = wilson_interval(k, n)
        assert 0.0 <= lo <= k / n <= hi <= 1.0
        mirror = wilson_interval(n - k, n)  # failures' interval is the mirror image
        assert lo == pytest.approx(1.0 - mirror[1], abs=1e-12)
        assert hi == pytest.approx(1.0 - mirror[0], abs=1e-12)
        wider = wilson_interval(k, n, z=2.5758)  # 99 % contains 95 %
        assert wider[0] <= lo and hi <= wider[1]


def test_more_trials_narrow_the_interval():
    widths = [np.subtract(*wilson_interval(3 * m, 10 * m)[::-1]) for m in (1, 2, 4, 8, 16)]
    assert all(a > b for a, b in itertools.pairwise(widths))


def test_z_is_the_975_quantile():
    assert 0.5 * math.erfc(-Z95 / math.sqrt(2)) == pytest.approx(0.975, abs=1e-12)


@pytest.mark.parametrize("k, n", [(-1, 5), (6, 5), (1.5, 5), (1, -1), (True, 3)])
def test_bad_counts_raise(k, n):
    with pytest.raises(ValueError, match="expected"):
        wilson_interval(k, n)


def test_bad_z_raises():
    with pytest.raises(ValueError, match="z > 0"):
        wilson_interval(1, 2, z=0.0)


def test_success_rate_of_booleans():
    rate = success_rate([True, False, True, True])
    assert isinstance(rate, Rate)
    assert (rate.k, rate.n, rate.rate) == (3, 4, 0.75)
    assert rate.as_list() == [3, 4, *wilson_interval(3, 4)]
    assert success_rate([]).as_list() == [0, 0, 0.0, 1.0]
