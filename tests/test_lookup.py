"""The interval lookup (``skidsteer_env.lookup``) against ``bisect`` and the fraction formula."""

from __future__ import annotations

import math
from bisect import bisect_right

import numpy as np
import pytest

from skidsteer_env.lookup import cell, interp, interval


def expected(a: list[float], x: float) -> tuple[int, float]:
    """The documented contract, stated with the standard library."""
    n = len(a)
    if x <= a[0]:
        return -1, 0.0
    if x >= a[-1]:
        return n - 1, 1.0
    i = bisect_right(a, x) - 1
    return i, (x - a[i]) / (a[i + 1] - a[i])


def breakpoints(rng: np.random.Generator, n: int) -> list[float]:
    return np.cumsum(rng.uniform(0.01, 3.0, n) * rng.choice([1.0, 100.0], n)).tolist()


@pytest.mark.parametrize("n", [2, 3, 7, 40, 129])
def test_interval_matches_bisect_on_whole_arrays_and_slices(n: int) -> None:
    rng = np.random.default_rng(n)
    a = breakpoints(rng, n) if n > 2 else [-1.5, 2.0]
    xs = rng.uniform(a[0] - 10.0, a[-1] + 10.0, 400).tolist()
    mids = [0.5 * (p + q) for p, q in zip(a[:-1], a[1:], strict=True)]
    xs += a + mids + [math.nextafter(v, -math.inf) for v in a] + [-math.inf, math.inf]
    pad = 5
    flat = np.concatenate([np.full(pad, 1e300), a, np.full(pad, -1e300)])  # junk around
    whole = np.asarray(a)
    for x in xs:
        want = expected(a, x)
        got = interval(whole, 0, n, x)
        assert got == want and type(got[1]) is float, (x, got, want)
        assert interval(flat, pad, n, x) == want
        i, t = cell(flat, pad, n, x)
        assert (i, t) == (min(max(want[0], 0), n - 2), want[1])
        assert 0 <= i <= n - 2 and 0.0 <= t <= 1.0


def test_ties_ends_and_nan() -> None:
    a = np.array([0.0, 1.0, 2.0, 4.0])
    assert interval(a, 0, 4, 0.0) == (-1, 0.0)  # the ends are closed: at the first is below
    assert interval(a, 0, 4, 4.0) == (3, 1.0)  # ... at the last is above
    assert interval(a, 0, 4, 1.0) == (1, 0.0)  # an interior tie starts the next interval
    assert interval(a, 0, 4, 3.0) == (2, 0.5)
    assert cell(a, 0, 4, -7.0) == (0, 0.0) and cell(a, 0, 4, 9.0) == (2, 1.0)
    assert interval(a, 1, 2, 1.5) == (0, 0.5)  # the slice [1, 2]
    assert interval(a, 1, 2, 1.0) == (-1, 0.0) and interval(a, 1, 2, 2.0) == (1, 1.0)
    i, t = interval(a, 0, 4, math.nan)
    assert i == 2 and math.isnan(t)
    dup = np.array([0.0, 1.0, 1.0, 2.0])  # repeated breakpoint: the interval after it
    assert interval(dup, 0, 4, 1.0) == (2, 0.0)
    one = np.array([3.0])  # a single breakpoint: every finite x is below or above
    assert interval(one, 0, 1, 2.0) == (-1, 0.0) and interval(one, 0, 1, 3.5) == (0, 1.0)


def test_cell_interpolates_as_np_interp() -> None:
    rng = np.random.default_rng(1)
    x = np.asarray(breakpoints(rng, 30))
    y = rng.normal(0.0, 5.0, 30)
    q = rng.uniform(x[0] - 5.0, x[-1] + 5.0, 1000)
    got = []
    for v in q.tolist():
        i, t = cell(x, 0, 30, v)
        got.append(y[i] + t * (y[i + 1] - y[i]))
    np.testing.assert_allclose(got, np.interp(q, x, y), rtol=1e-12, atol=1e-12)


def bits(x: float) -> bytes:
    return np.float64(x).tobytes()


@pytest.mark.parametrize("n", [2, 5, 200])
def test_interp_is_np_interp_to_the_last_bit(n: int) -> None:
    rng = np.random.default_rng(n)
    xp = np.array(breakpoints(rng, n))
    fp = rng.uniform(-30.0, 30.0, n)
    fp[n // 2 :] = fp[n // 2]  # a flat stretch too
    xs = [*rng.uniform(xp[0] - 5.0, xp[-1] + 5.0, 500), *xp, xp[0], xp[-1], -math.inf, math.inf]
    for x in xs:
        assert bits(interp(xp, fp, float(x))) == bits(np.interp(x, xp, fp)), x
    assert math.isnan(interp(xp, fp, math.nan))
