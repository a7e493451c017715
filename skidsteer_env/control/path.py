"""A waypoint path: arc-length parameterised polyline with projection and look-ahead.

The path is the discretised waypoint approximation of the desired trajectory (paper Fig. 8).
Projection of the vehicle position searches a window of segments around the previous match,
so tracking is O(window) per call and never jumps to a far part of a path that crosses itself.
Lateral error is body-fixed in the sense of the paper: positive when the vehicle is to the left
of the path (y left).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from skidsteer_env.kernel import Direct, fma, kernel
from skidsteer_env.lookup import cell, interp

SEARCH_BACK_M = 10.0
SEARCH_AHEAD_M = 40.0


class Projection(NamedTuple):
    """Where a point lies relative to the path (a named tuple: made every control step)."""

    s: float  # arc length of the closest point, m
    lateral: float  # signed distance, + left of the path, m
    heading: float  # path tangent direction at s, rad
    index: int  # segment index


class Path:
    """Polyline through ``waypoints`` (N, 2) with optional per-waypoint ``speeds`` (N,) m/s."""

    def __init__(self, waypoints: np.ndarray, speeds: np.ndarray | None = None) -> None:
        pts = np.asarray(waypoints, dtype=float)
        if pts.ndim != 2 or pts.shape[1] != 2 or len(pts) < 2:
            raise ValueError("waypoints must be an (N, 2) array with N >= 2")
        if not np.all(np.isfinite(pts)):
            raise ValueError("waypoints must be finite")
        seg = np.diff(pts, axis=0)
        length = np.hypot(seg[:, 0], seg[:, 1])
        keep = np.concatenate(([True], length > 1e-9))
        self.points = np.ascontiguousarray(pts[keep])  # (the kernels' array types)
        seg = np.diff(self.points, axis=0)
        self.seg_len = np.hypot(seg[:, 0], seg[:, 1])
        self.seg_dir = seg / self.seg_len[:, None]
        self.s = np.concatenate(([0.0], np.cumsum(self.seg_len)))
        self.length = float(self.s[-1])
        self.seg_heading = np.arctan2(self.seg_dir[:, 1], self.seg_dir[:, 0])
        if speeds is not None:
            sp = np.asarray(speeds, dtype=float)[keep]
            if sp.shape != (len(self.points),) or np.any(sp < 0) or not np.all(np.isfinite(sp)):
                raise ValueError("speeds must be one finite value >= 0 per waypoint")
            self.speeds: np.ndarray | None = sp
        else:
            self.speeds = None
        self._ahead: np.ndarray | None = None  # a look-ahead array checked for _IN_FRAME
        # the tangent at each segment's middle, unwrapped: smooth_heading_at's breakpoints
        self.seg_mid = 0.5 * (self.s[:-1] + self.s[1:])
        self.seg_heading_unwrapped = np.unwrap(self.seg_heading)

    def points_at(self, s: np.ndarray) -> np.ndarray:
        """Positions (N, 2) at arc lengths ``s`` (N,) (clamped to the path)."""
        s = np.asarray(s, dtype=float)
        out = np.empty((s.shape[0], 2))
        _points_at(self.points, self.seg_dir, self.s, s, out)
        return out

    def points_in_frame(self, s: float, ahead: np.ndarray, x: float, y: float,
                        yaw: float) -> np.ndarray:  # fmt: skip
        """The positions at arc lengths ``s + ahead`` (m, ``ahead`` (N,); clamped to the path)
        in the frame at (``x``, ``y``) m turned by ``yaw`` rad (x along the heading, y to its
        left): (2 N,), x and y of each point, m."""
        out = np.empty(2 * ahead.shape[0])
        args = (self.points, self.seg_dir, self.s, s, ahead, x, y, math.cos(yaw), math.sin(yaw),
                out)  # fmt: skip
        if ahead is not self._ahead and _vector(ahead):
            self._ahead = ahead
        if ahead is self._ahead and _floats(s, x, y):
            _IN_FRAME.call(*args)
        else:
            _points_in_frame(*args)
        return out

    def point_at(self, s: float) -> np.ndarray:
        """Position (2,) at arc length ``s`` (clamped to the path)."""
        return self.points_at(np.array([s], dtype=float))[0]

    def heading_at(self, s: float) -> float:
        """Tangent direction (rad) at arc length ``s``."""
        i = min(max(int(np.searchsorted(self.s, s, side="right")) - 1, 0), len(self.seg_len) - 1)
        return float(self.seg_heading[i])

    def smooth_heading_at(self, s: float) -> float:
        """Tangent direction (rad) at arc length ``s``, linear in ``s`` between the middles of
        the segments (continuous, where :meth:`heading_at` steps at every waypoint), wrapped
        to (-pi, pi]."""
        return wrap_angle(float(np.interp(s, self.seg_mid, self.seg_heading_unwrapped)))

    def speed_at(self, s: float, default: float) -> float:
        """The speed profile at ``s`` (linear between waypoints), or ``default`` if none."""
        if self.speeds is None:
            return default
        if type(s) is float:
            return _INTERP.call(self.s, self.speeds, s)
        return float(np.interp(s, self.s, self.speeds))

    def speeds_at(self, s: np.ndarray, default: float) -> np.ndarray:
        """:meth:`speed_at` at each arc length of ``s`` (N,) m: (N,) m/s."""
        if self.speeds is None:
            return np.full(s.shape[0], float(default))
        return np.interp(s, self.s, self.speeds)

    def project(self, x: float, y: float, s_hint: float | None = None) -> Projection:
        """Closest point of the path to (x, y), searched near ``s_hint`` when given."""
        if s_hint is None:
            found = _closest_segment(
                self.points, self.seg_dir, self.seg_len, 0, len(self.seg_len), x, y
            )
        else:
            args = (self.points, self.seg_dir, self.seg_len, self.s, s_hint, x, y)
            found = _NEAR.call(*args) if _floats(s_hint, x, y) else _closest_near(*args)
        i, t, lateral = found
        return Projection(float(self.s[i] + t), lateral, float(self.seg_heading[i]), i)

    def curvature(self) -> np.ndarray:
        """Curvature (1/m) at each interior waypoint from the heading change over the arc."""
        dh = np.angle(np.exp(1j * np.diff(self.seg_heading)))
        ds = 0.5 * (self.seg_len[1:] + self.seg_len[:-1])
        return np.concatenate(([0.0], dh / ds, [0.0]))


def _floats(a: object, b: object, c: object) -> bool:
    """All three Python floats (the scalar types of the :data:`_NEAR` and :data:`_IN_FRAME`
    calls)."""
    return type(a) is float and type(b) is float and type(c) is float


def _vector(a: np.ndarray) -> bool:
    """``a`` a contiguous float64 vector (the look-ahead type of the :data:`_IN_FRAME` calls)."""
    return (
        isinstance(a, np.ndarray) and a.dtype == np.float64 and a.ndim == 1 and a.flags.c_contiguous
    )


def wrap_angle(a: float) -> float:
    """Angle wrapped to (-pi, pi]."""
    return math.atan2(math.sin(a), math.cos(a))


@kernel
def _closest_segment(
    points: np.ndarray,
    seg_dir: np.ndarray,
    seg_len: np.ndarray,
    lo: int,
    hi: int,
    x: float,
    y: float,
) -> tuple[int, float, float]:
    """Segment i in [lo, hi) closest to (x, y), the distance t along it (m) of the closest point
    and the signed lateral distance (m, + left); the first segment wins ties."""
    best, best_i, best_t, best_cross = np.inf, lo, 0.0, 0.0
    for i in range(lo, hi):
        rx, ry = x - points[i, 0], y - points[i, 1]
        dx, dy = seg_dir[i, 0], seg_dir[i, 1]
        t = min(max(rx * dx + ry * dy, 0.0), seg_len[i])
        ex, ey = rx - dx * t, ry - dy * t
        dist2 = ex * ex + ey * ey
        if dist2 < best:
            best, best_i, best_t, best_cross = dist2, i, t, dx * ry - dy * rx
    return best_i, best_t, math.copysign(math.sqrt(best), best_cross)


@kernel
def _closest_near(
    points: np.ndarray,
    seg_dir: np.ndarray,
    seg_len: np.ndarray,
    s_axis: np.ndarray,
    s_hint: float,
    x: float,
    y: float,
) -> tuple[int, float, float]:
    """:func:`_closest_segment` over the segments from :data:`SEARCH_BACK_M` behind arc length
    ``s_hint`` (m) to :data:`SEARCH_AHEAD_M` ahead of it (one more segment at each end)."""
    n_seg = seg_len.shape[0]
    lo = max(np.searchsorted(s_axis, s_hint - SEARCH_BACK_M) - 1, 0)
    hi = min(np.searchsorted(s_axis, s_hint + SEARCH_AHEAD_M) + 1, n_seg)
    return _closest_segment(points, seg_dir, seg_len, lo, hi, x, y)


@kernel
def _points_at(points: np.ndarray, seg_dir: np.ndarray, s_axis: np.ndarray, s: np.ndarray,
               out: np.ndarray) -> None:  # fmt: skip
    """``out[k]``: the point at arc length ``s[k]``, clamped to [0, length] (see point_at)."""
    for k in range(s.shape[0]):
        out[k, 0], out[k, 1] = _point(points, seg_dir, s_axis, s[k])


@kernel
def _points_in_frame(points: np.ndarray, seg_dir: np.ndarray, s_axis: np.ndarray, s: float,
                     ahead: np.ndarray, x: float, y: float, cos: float, sin: float,
                     out: np.ndarray) -> None:  # fmt: skip
    """``out[2 k], out[2 k + 1]``: the point at arc length ``s + ahead[k]`` less (x, y), in the
    frame turned by the angle of (``cos``, ``sin``): the row vector times [[cos, -sin], [sin,
    cos]], each entry summed as numpy's product of the two summed it through OpenBLAS (a fused
    multiply-add onto the first product plus 0.0)."""
    for k in range(ahead.shape[0]):
        px, py = _point(points, seg_dir, s_axis, s + ahead[k])
        dx, dy = px - x, py - y
        out[2 * k] = fma(dy, sin, dx * cos + 0.0)
        out[2 * k + 1] = fma(dy, cos, dx * -sin + 0.0)


@kernel
def _point(points: np.ndarray, seg_dir: np.ndarray, s_axis: np.ndarray,
           s: float) -> tuple[float, float]:  # fmt: skip
    """The point (x, y) m at arc length ``s`` m, clamped to [0, length]."""
    sk = min(max(s, 0.0), s_axis[-1])
    i, _ = cell(s_axis, 0, seg_dir.shape[0] + 1, sk)
    t = sk - s_axis[i]  # distance along segment i (m)
    return points[i, 0] + seg_dir[i, 0] * t, points[i, 1] + seg_dir[i, 1] * t


# The kernels of every control step's tracking past numba's dispatch (~1 us a call): a Path's
# own arrays always have one type (float64, C order), and the calls that come here have float
# scalars and, for the look-ahead, a contiguous float64 vector (checked above); a speed profile
# is float64 in C order as well.
_NEAR = Direct(_closest_near)
_IN_FRAME = Direct(_points_in_frame)
_INTERP = Direct(interp)
