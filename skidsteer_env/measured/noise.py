"""How noisy a measured channel is, from the channel alone.

White measurement noise of standard deviation sigma on a signal smooth at the sampling scale
shows in the deviation of every sample from the straight line through its two neighbours,
``e_i = y_i - (a y_{i-1} + b y_{i+1})`` with ``a = (t_{i+1} - t_i) / (t_{i+1} - t_{i-1})`` and
``b = 1 - a`` (exact interpolation weights, so uneven sampling and dropouts are handled), whose
variance is ``sigma^2 (1 + a^2 + b^2)``; the signal's own curvature adds ``y'' h_a h_b / 2``,
small where the sampling is fast against the signal's dynamics. The estimate is robust: the
median absolute deviation of the normalised ``e_i`` (1.4826 MAD, unbiased for Gaussian noise),
so the few samples at a step or an impact do not inflate it. The same three-point idea is the
classical difference-based variance estimator (Rice 1984; Gasser, Sroka and Jennen-Steinmetz,
Biometrika 73 (1986) 625).
"""

from __future__ import annotations

import numpy as np

MAD_TO_SIGMA = 1.4826


def noise_sigma(time: np.ndarray, values: np.ndarray) -> float:
    """Standard deviation of the measurement noise of one channel (its unit); NaN samples are
    skipped; 0 with fewer than 3 valid samples."""
    ok = np.isfinite(values)
    t, y = np.asarray(time, dtype=float)[ok], np.asarray(values, dtype=float)[ok]
    if len(y) < 3:
        return 0.0
    span = t[2:] - t[:-2]
    a = (t[2:] - t[1:-1]) / span
    b = 1.0 - a
    e = (y[1:-1] - (a * y[:-2] + b * y[2:])) / np.sqrt(1.0 + a * a + b * b)
    return float(MAD_TO_SIGMA * np.median(np.abs(e - np.median(e))))


def lag_one_autocorrelation(residual: np.ndarray) -> float:
    """Lag-1 autocorrelation of a residual sequence (NaN skipped), in [-1, 1]."""
    r = residual[np.isfinite(residual)]
    if len(r) < 3:
        return 0.0
    r = r - r.mean()
    denom = float(np.dot(r, r))
    if denom <= 0.0:
        return 0.0
    return float(np.clip(np.dot(r[1:], r[:-1]) / denom, -1.0, 1.0))


def effective_samples(residual: np.ndarray) -> float:
    """Independent samples an autocorrelated residual is worth: n (1 - rho) / (1 + rho) for a
    lag-1 autocorrelation rho (AR(1) residuals; Bayley and Hammersley 1946), at least 1."""
    n = int(np.isfinite(residual).sum())
    rho = max(lag_one_autocorrelation(residual), 0.0)
    return max(1.0, n * (1.0 - rho) / (1.0 + rho))


def runs_z(residual: np.ndarray) -> float:
    """Wald-Wolfowitz runs test on the signs of a residual sequence (NaN and zeros skipped):
    (runs - expected) / sd (Wald and Wolfowitz, Ann. Math. Statist. 11 (1940) 147). About
    N(0, 1) for white residuals; strongly negative (few, long runs) for a residual that keeps
    structure, a model error; 0 with fewer than 2 of either sign."""
    r = residual[np.isfinite(residual) & (residual != 0.0)]
    pos = r > 0.0
    n1, n2 = int(pos.sum()), int((~pos).sum())
    n = n1 + n2
    if n1 < 2 or n2 < 2:
        return 0.0
    runs = 1 + int(np.count_nonzero(pos[1:] != pos[:-1]))
    mean = 2.0 * n1 * n2 / n + 1.0
    var = 2.0 * n1 * n2 * (2.0 * n1 * n2 - n) / (n * n * (n - 1.0))
    return float((runs - mean) / np.sqrt(var)) if var > 0.0 else 0.0
