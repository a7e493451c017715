"""On-road force-slip curves (paper Fig. 7) in the TMeasy form of Rill, with combined slip.

A curve is described by five features: zero force at zero slip with initial slope dF0, the peak
(s_m, F_m) and sliding (s_s, F_s). Rill (Road Vehicle Dynamics, 2011; TMeasy) gives
  s <= s_m:        f = dF0 s_m sigma / (1 + sigma (sigma + dF0 s_m / F_m - 2)),  sigma = s / s_m
  s_m < s < s_s:   f = F_m - (F_m - F_s) lam^2 (3 - 2 lam),  lam = (s - s_m) / (s_s - s_m)
  s >= s_s:        f = F_s
Load dependence (TMeasy): every force feature given as a coefficient of the load at p_n and at
2 p_n; the coefficient is interpolated linearly in Fz / p_n (force quadratic in load, through the
origin, p_n and 2 p_n), slips linearly; extrapolation is clamped to [0.5, 1.5] x the given
range. Combined slip (PHYSICS.md section 3): resultant slip s = hypot(s_x, s_y), each feature
combined as hypot(p_x cos a, p_y sin a); the model returns the secant stiffness k = f(s)/s, so
that F_x = k s_x and F_y = k s_y.

The scalar kernel :func:`secant_coefficient` is compiled with numba; it runs inside the tire
kernel every substep.
"""

from __future__ import annotations

import math

import numpy as np

from skidsteer_env.config.vehicle import CurveFeatures, ForceSlipConfig
from skidsteer_env.kernel import kernel

FEATURES = ("initial_slope", "slip_at_peak", "peak", "slip_at_sliding", "sliding")


def feature_table(nominal: CurveFeatures, double: CurveFeatures) -> np.ndarray:
    """Features at p_n (column 0) and 2 p_n (column 1), shape (5, 2)."""
    return np.array([[getattr(nominal, f), getattr(double, f)] for f in FEATURES], dtype=float)


@kernel
def _feature(table: np.ndarray, i: int, z: float) -> float:
    lo, hi = table[i, 0], table[i, 1]
    v = lo + (hi - lo) * (z - 1.0)
    return min(max(v, 0.5 * min(lo, hi)), 1.5 * max(lo, hi))


@kernel
def _combined(lon: np.ndarray, lat: np.ndarray, i: int, z: float, ca2: float, sa2: float) -> float:
    """Feature ``i`` of the combined curve, hypot(p_x cos a, p_y sin a) (no array: this runs
    per wheel and substep)."""
    px = _feature(lon, i, z)
    py = _feature(lat, i, z)
    return math.sqrt(px * px * ca2 + py * py * sa2)


@kernel
def secant_coefficient(
    lon: np.ndarray, lat: np.ndarray, z: float, sx: float, sy: float, friction: float
) -> float:
    """f(s)/s per unit load for normalised load ``z = Fz/p_n`` and slips ``sx``, ``sy``.

    Finite at s = 0 (the combined initial slope). ``friction`` scales peak and sliding forces.
    """
    s = math.hypot(sx, sy)
    ca2 = (sx / s) ** 2 if s > 1e-12 else 1.0
    sa2 = 1.0 - ca2
    df0 = _combined(lon, lat, 0, z, ca2, sa2)
    s_m = _combined(lon, lat, 1, z, ca2, sa2)
    f_m = _combined(lon, lat, 2, z, ca2, sa2) * friction
    s_s = _combined(lon, lat, 3, z, ca2, sa2)
    f_s = _combined(lon, lat, 4, z, ca2, sa2) * friction
    if s <= s_m:
        sigma = s / s_m
        p = df0 * s_m / f_m - 2.0
        return df0 / (1.0 + sigma * (sigma + p))
    lam = min((s - s_m) / (s_s - s_m), 1.0)
    return (f_m - (f_m - f_s) * lam * lam * (3.0 - 2.0 * lam)) / s


class ForceSlipModel:
    """Load-interpolated combined-slip curves of one tire (steady state)."""

    def __init__(self, cfg: ForceSlipConfig) -> None:
        self.nominal_load = cfg.nominal_load
        self.lon = feature_table(cfg.longitudinal.nominal, cfg.longitudinal.double)
        self.lat = feature_table(cfg.lateral.nominal, cfg.lateral.double)

    def force(
        self, fz: np.ndarray, sx: np.ndarray, sy: np.ndarray, friction: float = 1.0
    ) -> tuple[np.ndarray, np.ndarray]:
        """Steady-state (F_x, F_y) in N for loads ``fz`` (N) and slips (arrays of one shape)."""
        fz, sx, sy = np.broadcast_arrays(*(np.asarray(a, dtype=float) for a in (fz, sx, sy)))
        k = np.array(
            [
                f * secant_coefficient(self.lon, self.lat, f / self.nominal_load, x, y, friction)
                for f, x, y in zip(fz.ravel(), sx.ravel(), sy.ravel(), strict=True)
            ]
        ).reshape(fz.shape)
        return k * sx, k * sy
