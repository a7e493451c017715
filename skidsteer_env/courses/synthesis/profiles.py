"""Profiles along a synthesised path: the grade signal and elevation profile under a design
grade (reduced in tight turns), undulations, soil segments and the curve- and feature-limited
speed profile."""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from scipy.interpolate import PchipInterpolator
from scipy.ndimage import gaussian_filter1d, maximum_filter1d

from skidsteer_env.courses.synthesis.geometry import (
    SPACING_M,
    _r,
    arc_lengths,
    curvature,
)

PROFILE_STEP_M = 5.0  # spacing of the stored elevation profile


A_LAT = 1.5  # m/s^2, lateral acceleration allowed in curves (assumption, skid steering)


A_LONG = 0.5  # m/s^2, speed changes along the speed profile (assumption)


MIN_PROFILE_SPEED = 2.0  # m/s, floor of the curve speed limit


TIGHT_RADIUS_M = 30.0  # turns tighter than this get the reduced turn grade


# ============================================================================ profiles
def _tight_mask(
    s_fine: np.ndarray, s_pts: np.ndarray, kappa: np.ndarray, total: float, closed: bool
) -> np.ndarray:
    """Smooth weight (0..1) of being in a tight turn at arc lengths ``s_fine`` (a ~1 m grid):
    1 from ~20 m before a tight arc to ~20 m after it, easing off over ~20 m more."""
    tight = (np.abs(kappa) > 1.0 / TIGHT_RADIUS_M).astype(float)
    t = np.interp(s_fine, s_pts, tight, period=total if closed else None)
    t = maximum_filter1d(t, 41, mode="wrap" if closed else "nearest")
    return gaussian_filter1d(t, 8.0, mode="wrap" if closed else "nearest")


def grade_signal(
    rng: np.random.Generator,
    s: np.ndarray,
    total: float,
    closed: bool,
    wavelengths: tuple[float, float],
    n_waves: int = 5,
    saturation: float = 1.5,
) -> np.ndarray:
    """Smooth random grade shape in [-1, 1] on arc lengths ``s`` (a 1 m grid): a sum of
    sinusoids with wavelengths in the range (whole periods over a loop), saturated by tanh so
    that long stretches hold near-constant grades."""
    lo, hi = wavelengths
    if closed:
        k = np.arange(max(1, math.ceil(total / hi)), max(2, math.floor(total / lo)) + 1)
        lam = total / rng.choice(k, size=min(n_waves, k.size), replace=False)
    else:
        lam = np.exp(rng.uniform(math.log(lo), math.log(hi), n_waves))
    amp = rng.uniform(0.4, 1.0, lam.size)
    phase = rng.uniform(0.0, 2.0 * math.pi, lam.size)
    g = (amp * np.sin(2.0 * math.pi * s[:, None] / lam + phase)).sum(axis=1)
    g /= np.max(np.abs(g))
    return np.tanh(saturation * g) / math.tanh(saturation)


def elevation_profile(
    rng: np.random.Generator,
    points: np.ndarray,
    closed: bool,
    max_grade: float,
    wavelengths: tuple[float, float],
    turn_grade: float | None = None,
    n_waves: int = 5,
    saturation: float = 1.5,
    smooth_m: float = 8.0,
    step: float = PROFILE_STEP_M,
) -> tuple[list[float], list[float]]:
    """(distance_m, height_m) of a smooth random profile whose largest grade (as the course
    interpolates it, PCHIP) is ``max_grade``; ``turn_grade`` caps it in tight turns."""
    s_pts, total = arc_lengths(points, closed)
    n = max(8, math.ceil(total))
    s = np.linspace(0.0, total, n + 1)  # ~1 m grid including both ends
    ds = total / n
    g = grade_signal(rng, s, total, closed, wavelengths, n_waves, saturation)
    env = np.ones_like(s)
    if turn_grade is not None and turn_grade < max_grade:
        kappa = curvature(points, closed)
        env -= (1.0 - turn_grade / max_grade) * _tight_mask(s, s_pts, kappa, total, closed)
    if closed:
        g, env = g[:-1], env[:-1]  # periodic samples
        g = gaussian_filter1d(g * env, smooth_m / ds, mode="wrap")
        c = g.mean() / env.mean()  # zero mean grade: the loop returns to its start height
        g = (g - c * env) / (1.0 + abs(c))
        g = np.append(g, g[0])
    else:
        g = gaussian_filter1d(g * env, smooth_m / ds, mode="nearest")
    h = np.concatenate([[0.0], np.cumsum(0.5 * ds * (g[1:] + g[:-1]))])
    d = np.linspace(0.0, total, max(2, math.ceil(total / step)) + 1)
    hd = np.interp(d, s, h)
    if closed:
        hd[-1] = hd[0]
    return _scaled_profile(d, hd - hd[0], max_grade)


def _scaled_profile(d: np.ndarray, h: np.ndarray, max_grade: float) -> tuple[list, list]:
    """Scale heights so that the PCHIP interpolant's largest |grade| is ``max_grade``."""
    fine = np.linspace(d[0], d[-1], 20 * len(d))
    grade = np.abs(PchipInterpolator(d, h).derivative()(fine)).max()
    if grade > 0.0:
        h = h * (max_grade / grade)
    h = np.round(h, 3)
    # rounding to mm can add ~1e-4 of grade: scale down a hair if it did
    grade = np.abs(PchipInterpolator(d, h).derivative()(fine)).max()
    if grade > max_grade:
        h = np.round(h * (max_grade / grade) * 0.999, 3)
    return _r(d), [float(x) for x in h]


def undulations(
    rng: np.random.Generator,
    s: np.ndarray,
    wavelengths: tuple[float, float],
    n_waves: int,
    total: float,
    closed: bool,
) -> np.ndarray:
    """Random undulations of varying wavelength and amplitude at arc lengths ``s``: sinusoids
    with amplitudes proportional to their wavelength (equal grades), each under a slow random
    envelope (5-15 wavelengths long). Whole periods over a loop when ``closed``."""
    lam = np.exp(rng.uniform(math.log(wavelengths[0]), math.log(wavelengths[1]), n_waves))
    env_lam = lam * rng.uniform(5.0, 15.0, n_waves)
    if closed:
        lam = total / np.round(total / lam)
        env_lam = total / np.maximum(1.0, np.round(total / env_lam))
    phase = rng.uniform(0.0, 2.0 * math.pi, n_waves)
    env_ph = rng.uniform(0.0, 2.0 * math.pi, n_waves)
    arg = 2.0 * math.pi * s[:, None]
    env = (0.5 * (1.0 + np.sin(arg / env_lam + env_ph))) ** 2
    return (lam * env * np.sin(arg / lam + phase)).sum(axis=1)


# ============================================================================ soils, speeds
def soil_segments(
    rng: np.random.Generator,
    total: float,
    soils: Sequence[str],
    weights: Sequence[float],
    lengths: tuple[float, float],
) -> list[dict]:
    """Random soil segments ``[{from_m, soil}]`` along the path, never the same soil twice in a
    row, segment lengths uniform in ``lengths`` (m); the last one runs to the end."""
    w = np.asarray(weights, dtype=float)
    out, pos, last = [], 0.0, None
    while pos < total - lengths[0]:
        p = w.copy()
        if last is not None and len(soils) > 1:
            p[soils.index(last)] = 0.0
        if p.sum() <= 0.0:
            p = w.copy()
        name = str(rng.choice(list(soils), p=p / p.sum()))
        out.append({"from_m": round(pos, 1), "soil": name})
        pos += float(rng.uniform(*lengths))
        last = name
    return out or [{"from_m": 0.0, "soil": soils[int(np.argmax(w))]}]


def speed_profile(
    points: np.ndarray,
    closed: bool,
    cruise: float,
    caps: Sequence[tuple[float, float, float]] = (),
) -> list[float]:
    """Speed (m/s) per waypoint: ``cruise`` limited by sqrt(A_LAT R) in curves and by ``caps``
    ``(from_m, to_m, speed)`` over sections, then by A_LONG accelerations between limits."""
    s, total = arc_lengths(points, closed)
    kappa = np.abs(curvature(points, closed))
    # the largest curvature within +-10 m: the limit holds a little before and after each arc
    kappa = maximum_filter1d(
        kappa, 2 * round(10.0 / SPACING_M) + 1, mode="wrap" if closed else "nearest"
    )
    v = np.minimum(cruise, np.sqrt(A_LAT / np.maximum(kappa, 1e-9)))
    v = np.maximum(v, min(cruise, MIN_PROFILE_SPEED))
    for a, b, cap in caps:
        v[(s >= a - 10.0) & (s <= b)] = np.minimum(v[(s >= a - 10.0) & (s <= b)], cap)
    ds = np.diff(np.append(s, total) if closed else s)
    for _ in range(2 if closed else 1):
        for i in range(1, len(v)):  # acceleration limit, forward
            v[i] = min(v[i], math.sqrt(v[i - 1] ** 2 + 2.0 * A_LONG * ds[i - 1]))
        if closed:
            v[0] = min(v[0], math.sqrt(v[-1] ** 2 + 2.0 * A_LONG * ds[-1]))
        for i in range(len(v) - 2, -1, -1):  # braking limit, backward
            v[i] = min(v[i], math.sqrt(v[i + 1] ** 2 + 2.0 * A_LONG * ds[i]))
        if closed:
            v[-1] = min(v[-1], math.sqrt(v[0] ** 2 + 2.0 * A_LONG * ds[-1]))
    return [round(float(x), 2) for x in v]
