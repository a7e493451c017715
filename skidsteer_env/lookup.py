"""Interval lookup on sorted breakpoints: the one search behind every table of the kernels.

A table (a 1-D curve, one axis of a bilinear or trilinear grid, the arc-length axis of a path)
interpolates between breakpoints ``a[lo] <= a[lo + 1] <= ... <= a[lo + n - 1]``, a whole array
(``lo = 0``, ``n = len(a)``) or a slice of a flat parameter array given by offset and length.
:func:`interval` finds where ``x`` lies among them by bisection (O(log n)); what a table does at
and beyond its ends (hold the end value, extrapolate the last interval, use a padded cell) is its
own rule, so :func:`interval` reports the side exactly instead of clamping silently:

* ``x <= a[lo]`` (at or below the first breakpoint): ``(-1, 0.0)``;
* ``x >= a[lo + n - 1]`` (at or above the last): ``(n - 1, 1.0)``;
* otherwise ``(i, t)`` with ``a[lo + i] <= x < a[lo + i + 1]``, ``0 <= i <= n - 2``: the last
  breakpoint not above ``x`` (a tie with an interior breakpoint goes to the interval that starts
  there, as ``bisect.bisect_right(a, x) - 1``), and ``t = (x - a[lo + i]) / (a[lo + i + 1] -
  a[lo + i])`` in [0, 1];
* NaN: ``(n - 2, nan)``, so that a NaN input propagates and nothing is read out of bounds.

In every case ``(min(max(i, 0), n - 2), t)`` is the clamped coordinate of ``x`` on the table
(``(0, 0.0)`` below, ``(n - 2, 1.0)`` above); :func:`cell` returns it for the tables that hold
their end values beyond their ends. ``n >= 2`` (a curve of one breakpoint may call
:func:`interval` for a finite ``x``: it is then below or above).

The fraction is the one floating-point operation sequence above; the tables' results depend on it
to the last bit (the simulator's trajectories are pinned). :func:`interp` is numpy's
``np.interp`` of one point on the same search, to the last bit (numpy's own sequence: a speed
profile read every control step keeps the value it had).
"""

from __future__ import annotations

import math

import numpy as np

from skidsteer_env.kernel import kernel


@kernel
def interval(a: np.ndarray, lo: int, n: int, x: float) -> tuple[int, float]:
    """Interval index and fraction of ``x`` on the breakpoints ``a[lo:lo + n]`` (module docs):
    ``(-1, 0.0)`` at or below the first, ``(n - 1, 1.0)`` at or above the last, else
    ``(i, t)`` with ``a[lo + i] <= x < a[lo + i + 1]``."""
    if x <= a[lo]:
        return -1, 0.0
    if x >= a[lo + n - 1]:
        return n - 1, 1.0
    # a[lo] < x < a[lo + n - 1]: the insertion point (bisect_right) is in [1, n - 1]
    i, j = 1, n - 1
    while i < j:
        mid = (i + j) // 2
        if x < a[lo + mid]:
            j = mid
        else:
            i = mid + 1
    i -= 1
    return i, (x - a[lo + i]) / (a[lo + i + 1] - a[lo + i])


@kernel
def cell(a: np.ndarray, lo: int, n: int, x: float) -> tuple[int, float]:
    """:func:`interval` clamped to the table: ``(i, t)`` with ``0 <= i <= n - 2``, ``(0, 0.0)``
    at or below the first breakpoint and ``(n - 2, 1.0)`` at or above the last."""
    i, t = interval(a, lo, n, x)
    return min(max(i, 0), n - 2), t


@kernel
def interp(xp: np.ndarray, fp: np.ndarray, x: float) -> float:
    """``np.interp(x, xp, fp)`` of one ``x`` on strictly increasing breakpoints ``xp`` (n >= 2),
    to the last bit: numpy's operation sequence (``slope * (x - xp[j]) + fp[j]``, the other end
    if that is NaN; ``fp[j]`` at a breakpoint; the end values beyond the ends; NaN for NaN),
    callable from compiled code and, past numba's dispatch, for a fraction of np.interp's
    ~2 us."""
    if math.isnan(x):
        return x
    j, _ = interval(xp, 0, xp.shape[0], x)
    if j < 0:
        return fp[0]
    if j >= xp.shape[0] - 1 or xp[j] == x:
        return fp[j]
    slope = (fp[j + 1] - fp[j]) / (xp[j + 1] - xp[j])
    value = slope * (x - xp[j]) + fp[j]
    if math.isnan(value):  # (numpy's fallback: from the other end of the interval)
        value = slope * (x - xp[j + 1]) + fp[j + 1]
        if math.isnan(value) and fp[j] == fp[j + 1]:
            value = fp[j]
    return value
