"""Path geometry of the synthesised courses: straight segments joined by tangent circular arcs, arc
chains, random closed loops searched under a clearance rule, curvature and arc length."""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
from scipy.spatial import cKDTree

SPACING_M = 2.0  # waypoint spacing


CLEARANCE_M = 40.0  # separate stretches of path stay this far apart


CLEARANCE_RATIO = 4.0  # ... unless the arc length between them is below this times the distance


MIN_RADIUS_M = 10.0  # smallest turn radius a synthesised path may use


STRAIGHT_KAPPA = 1.0 / 1000.0  # 1/m: flatter counts as straight (above mm rounding noise)


# ============================================================================ geometry
def _unit(v: np.ndarray) -> np.ndarray:
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def _turn(d_in: np.ndarray, d_out: np.ndarray) -> float:
    """Signed turn angle (rad, + left) from direction d_in to d_out."""
    return math.atan2(d_in[0] * d_out[1] - d_in[1] * d_out[0], float(d_in @ d_out))


def _sample_line(p: np.ndarray, q: np.ndarray, spacing: float) -> np.ndarray:
    """Points from p towards q (q excluded), evenly spaced at <= spacing."""
    n = max(1, math.ceil(float(np.linalg.norm(q - p)) / spacing))
    t = np.arange(n)[:, None] / n
    return p + t * (q - p)


def _sample_arc(
    centre: np.ndarray, radius: float, a0: float, sweep: float, spacing: float
) -> np.ndarray:
    """Points on a circular arc from angle a0 over ``sweep`` (rad), end excluded."""
    n = max(1, math.ceil(abs(sweep) * radius / spacing))
    a = a0 + sweep * np.arange(n) / n
    return centre + radius * np.stack([np.cos(a), np.sin(a)], axis=1)


@dataclass(frozen=True)
class Corner:
    """A filleted corner: tangent points, centre, radius and signed turn angle."""

    t_in: np.ndarray
    t_out: np.ndarray
    centre: np.ndarray
    radius: float
    turn: float


def _corner(prev: np.ndarray, v: np.ndarray, nxt: np.ndarray, radius: float) -> Corner:
    d_in, d_out = _unit(v - prev), _unit(nxt - v)
    phi = _turn(d_in, d_out)
    t = radius * math.tan(0.5 * abs(phi))
    left = np.array([-d_in[1], d_in[0]])
    t_in = v - t * d_in
    return Corner(t_in, v + t * d_out, t_in + math.copysign(radius, phi) * left, radius, phi)


def turn_angles(vertices: np.ndarray, closed: bool) -> np.ndarray:
    """Signed turn angle (rad) at each corner vertex (all for a loop, interior for a line)."""
    v = np.asarray(vertices, dtype=float)
    idx = range(len(v)) if closed else range(1, len(v) - 1)
    return np.array([_turn(_unit(v[i] - v[i - 1]), _unit(v[(i + 1) % len(v)] - v[i])) for i in idx])


def fit_radii(
    vertices: np.ndarray, radii: Sequence[float], closed: bool, fill: float = 0.9
) -> np.ndarray:
    """Shrink corner radii so that the tangent lengths of the two corners on every edge take at
    most ``fill`` of it (the arcs never overlap)."""
    v = np.asarray(vertices, dtype=float)
    r = np.array(radii, dtype=float)
    phi = np.abs(turn_angles(v, closed))
    t = r * np.tan(0.5 * phi)
    n = len(v)
    edges = np.hypot(*np.diff(np.vstack([v, v[:1]]) if closed else v, axis=0).T)
    # corner k sits at vertex k (loop) or k + 1 (line); edge e joins vertices e and e + 1
    if closed:
        t_a, t_b = t, np.roll(t, -1)  # edge e: corner e and corner e + 1
    else:
        t_a = np.concatenate([[0.0], t])
        t_b = np.concatenate([t, [0.0]])
    k = np.minimum(1.0, fill * edges / np.maximum(t_a + t_b, 1e-12))
    if closed:
        scale = np.minimum(k, np.roll(k, 1))  # corner e touches edges e - 1 and e
    else:
        scale = np.minimum(k[:-1], k[1:]) if n > 2 else np.ones(0)
    return r * scale


def fillet_path(
    vertices: np.ndarray, radii: Sequence[float], closed: bool, spacing: float = SPACING_M
) -> np.ndarray:
    """Waypoints (N, 2) of a polygon (loop) or polyline with its corners rounded by tangent arcs
    of ``radii`` (one per corner; fit them first with :func:`fit_radii`).

    A loop starts in the middle of the straight part of its first edge and its last point is
    the one before the start (the closing segment is implied). A line runs from the first
    vertex to the last.
    """
    v = np.asarray(vertices, dtype=float)
    n = len(v)
    if closed:
        corners = [_corner(v[i - 1], v[i], v[(i + 1) % n], radii[i]) for i in range(n)]
        # order: corner 1 .. n-1, corner 0; start between corner 0's exit and corner 1's entry
        start = 0.5 * (corners[0].t_out + corners[1].t_in)
        order = corners[1:] + corners[:1]
        pieces = [_sample_line(start, order[0].t_in, spacing)]
        for k, c in enumerate(order):
            pieces.append(_arc_points(c, spacing))
            nxt = order[k + 1].t_in if k + 1 < len(order) else start
            pieces.append(_sample_line(c.t_out, nxt, spacing))
        return np.vstack(pieces)
    corners = [_corner(v[i - 1], v[i], v[i + 1], radii[i - 1]) for i in range(1, n - 1)]
    pieces, pos = [], v[0]
    for c in corners:
        pieces.append(_sample_line(pos, c.t_in, spacing))
        pieces.append(_arc_points(c, spacing))
        pos = c.t_out
    pieces.append(_sample_line(pos, v[-1], spacing))
    pieces.append(v[-1:])
    return np.vstack(pieces)


def _arc_points(c: Corner, spacing: float) -> np.ndarray:
    a0 = math.atan2(c.t_in[1] - c.centre[1], c.t_in[0] - c.centre[0])
    return _sample_arc(c.centre, c.radius, a0, c.turn, spacing)


def arc_path(
    pieces: Sequence[tuple[float, float]],
    spacing: float = SPACING_M,
    start: tuple[float, float] = (0.0, 0.0),
    heading: float = 0.0,
) -> np.ndarray:
    """Open path from a chain of pieces ``(length_m, curvature_1_per_m)`` (0: straight; + left),
    starting at ``start`` heading ``heading`` (rad); waypoints (N, 2) including the end."""
    pos = np.array(start, dtype=float)
    th = float(heading)
    out = []
    for length, kappa in pieces:
        n = max(1, math.ceil(length / spacing))
        ds = length / n
        if abs(kappa) < 1e-12:
            d = np.array([math.cos(th), math.sin(th)])
            out.append(pos + ds * np.arange(n)[:, None] * d)
            pos = pos + length * d
            continue
        r = 1.0 / kappa
        centre = pos + r * np.array([-math.sin(th), math.cos(th)])
        a = th - math.copysign(0.5 * math.pi, kappa) + kappa * ds * np.arange(n + 1)
        pts = centre + abs(r) * np.stack([np.cos(a), np.sin(a)], axis=1)
        out.append(pts[:-1])
        pos, th = pts[-1], th + kappa * length
    out.append(pos[None, :])
    return np.vstack(out)


def arc_lengths(points: np.ndarray, closed: bool) -> tuple[np.ndarray, float]:
    """Arc length at each point and the total length (the closing segment included for a loop)."""
    p = np.asarray(points, dtype=float)
    seg = np.hypot(*np.diff(p, axis=0).T)
    s = np.concatenate([[0.0], np.cumsum(seg)])
    total = s[-1] + (float(np.hypot(*(p[0] - p[-1]))) if closed else 0.0)
    return s, float(total)


def curvature(points: np.ndarray, closed: bool) -> np.ndarray:
    """Signed curvature (1/m) at each point: heading change over the mean adjacent segment
    (as ``control.path.Path.curvature``); 0 at the ends of an open path."""
    p = np.asarray(points, dtype=float)
    q = np.vstack([p, p[:1]]) if closed else p
    d = np.diff(q, axis=0)
    h = np.arctan2(d[:, 1], d[:, 0])
    ln = np.hypot(d[:, 0], d[:, 1])
    if closed:
        dh = np.angle(np.exp(1j * (h - np.roll(h, 1))))
        return dh / (0.5 * (ln + np.roll(ln, 1)))
    dh = np.angle(np.exp(1j * np.diff(h)))
    return np.concatenate([[0.0], dh / (0.5 * (ln[1:] + ln[:-1])), [0.0]])


def clearance_ok(
    points: np.ndarray, closed: bool, clearance: float = CLEARANCE_M, ratio: float = CLEARANCE_RATIO
) -> bool:
    """True when no two points closer than ``clearance`` are farther apart along the path than
    ``ratio`` times their distance (no crossings, no long parallel stretches)."""
    p = np.asarray(points, dtype=float)
    s, total = arc_lengths(p, closed)
    pairs = cKDTree(p).query_pairs(clearance, output_type="ndarray")
    if pairs.size == 0:
        return True
    dist = np.hypot(*(p[pairs[:, 0]] - p[pairs[:, 1]]).T)
    ds = np.abs(s[pairs[:, 0]] - s[pairs[:, 1]])
    if closed:
        ds = np.minimum(ds, total - ds)
    return bool(np.all(ds <= ratio * np.maximum(dist, SPACING_M)))


def scale_to_length(
    make: Callable[[float], np.ndarray], target: float, closed: bool, k0: float = 1.0
) -> tuple[np.ndarray, float]:
    """Find the scale k for which ``make(k)`` (waypoints) has length ``target``; (points, k)."""
    k = k0
    for _ in range(8):
        pts = make(k)
        length = arc_lengths(pts, closed)[1]
        if abs(length - target) < 0.002 * target:
            break
        k *= target / length
    return make(k), k


def _r(values: np.ndarray, nd: int = 3) -> list[float]:
    return [float(x) for x in np.round(np.asarray(values, dtype=float), nd)]


def round_points(points: np.ndarray) -> np.ndarray:
    """Waypoints rounded to mm, consecutive duplicates removed (as they are stored)."""
    p = np.round(np.asarray(points, dtype=float), 3)
    keep = np.concatenate([[True], np.hypot(*np.diff(p, axis=0).T) > 1e-6])
    return p[keep]


def min_radius(points: np.ndarray, closed: bool) -> float:
    """Smallest turn radius (m) along the waypoints, from their curvature."""
    k = np.abs(curvature(points, closed)).max()
    return float("inf") if k == 0.0 else 1.0 / float(k)


# ============================================================================ loops
RadiusClasses = Sequence[tuple[float, tuple[float, float]]]


def random_loop(
    rng: np.random.Generator,
    n: int,
    axes: tuple[float, float],
    radial_jitter: float,
    radius_classes: RadiusClasses,
    lobes: int = 0,
    lobe_amp: tuple[float, float] = (0.05, 0.25),
    max_turn_deg: float = 130.0,
) -> tuple[np.ndarray, np.ndarray] | None:
    """A random polygon of ``n`` vertices around an ellipse of semi-axes ``axes`` (m), its
    radius modulated by ``lobes`` random harmonics (2, 3, ...; relative amplitudes uniform in
    ``lobe_amp``) and jittered by +-``radial_jitter``, with corner radii drawn from the first
    of ``radius_classes`` ``(min_turn_deg, (r_lo, r_hi))`` (descending turn thresholds) that
    the corner's turn exceeds. None when the polygon turns more than ``max_turn_deg``."""
    theta = 2.0 * math.pi * (np.arange(n) + rng.uniform(-0.25, 0.25, n)) / n
    r = 1.0 + rng.uniform(-radial_jitter, radial_jitter, n)
    if lobes:
        k = np.arange(2, 2 + lobes)
        amp = rng.uniform(*lobe_amp, lobes)
        ph = rng.uniform(0.0, 2.0 * math.pi, lobes)
        r += (amp * np.cos(np.outer(theta, k) + ph)).sum(axis=1)
    v = np.stack([axes[0] * r * np.cos(theta), axes[1] * r * np.sin(theta)], axis=1)
    phi = np.degrees(np.abs(turn_angles(v, True)))
    if phi.max() > max_turn_deg:
        return None
    return v, corner_radii(rng, phi, radius_classes)


def corner_radii(
    rng: np.random.Generator, turn_deg: np.ndarray, radius_classes: RadiusClasses
) -> np.ndarray:
    """A radius per corner, uniform in the range of the first class whose turn it exceeds."""
    radii = np.empty(len(turn_deg))
    draws = rng.random(len(turn_deg))
    for i, phi in enumerate(turn_deg):
        lo, hi = next(rng_ for thr, rng_ in radius_classes if phi >= thr)
        radii[i] = lo + (hi - lo) * draws[i]
    return radii


def build_loop(
    vertices: np.ndarray, radii: np.ndarray, target: float | None
) -> tuple[np.ndarray, np.ndarray] | None:
    """Filleted loop (scaled to length ``target`` unless None): (waypoints rounded to mm, fitted
    radii), or None when a fitted radius falls below MIN_RADIUS_M."""
    fitted: dict[str, np.ndarray] = {}

    def make(k: float) -> np.ndarray:
        fitted["r"] = fit_radii(k * vertices, radii, True)
        return fillet_path(k * vertices, fitted["r"], True)

    pts = make(1.0) if target is None else scale_to_length(make, target, True)[0]
    if fitted["r"].min() < MIN_RADIUS_M - 1e-9:
        return None
    return round_points(pts), fitted["r"]


def search_loop(
    seed: int,
    target: float,
    accept: Callable[[np.ndarray, np.ndarray], bool],
    max_area: float = math.inf,
    **loop_kwargs,
) -> tuple[np.ndarray, np.ndarray, int]:
    """First random loop (attempts 0, 1, ... of ``seed``) that builds, keeps its clearance, has
    a bounding box (plus 25 m) under ``max_area`` m^2 and passes ``accept(points, radii)``;
    (waypoints starting mid-way along the longest straight, fitted radii, attempt)."""
    for attempt in range(5000):
        rng = np.random.default_rng([seed, attempt])
        draw = random_loop(rng, **loop_kwargs)
        if draw is None:
            continue
        v = draw[0]
        perimeter = float(np.hypot(*np.diff(np.vstack([v, v[:1]]), axis=0).T).sum())
        if bbox_area(v * (target / perimeter)) > max_area:  # a lower bound: cheap early reject
            continue
        built = build_loop(v, draw[1], target)
        if built is None:
            continue
        pts, radii = built
        if bbox_area(pts) <= max_area and clearance_ok(pts, True) and accept(pts, radii):
            return start_on_longest_straight(pts), radii, attempt
    raise RuntimeError(f"no acceptable loop for seed {seed}")


def start_on_longest_straight(points: np.ndarray) -> np.ndarray:
    """The loop's waypoints re-ordered to start in the middle of its longest straight."""
    straight = np.abs(curvature(points, True)) < STRAIGHT_KAPPA
    if straight.all() or not straight.any():
        return points
    first = int(np.flatnonzero(~straight)[0])
    rolled = np.roll(straight, -first)  # starts on a curved point: runs do not wrap
    edges = np.diff(np.concatenate([[0], rolled.astype(int), [0]]))
    starts, ends = np.flatnonzero(edges == 1), np.flatnonzero(edges == -1)
    k = int(np.argmax(ends - starts))
    mid = (first + (starts[k] + ends[k]) // 2) % len(points)
    return np.roll(points, -mid, axis=0)


def bbox_area(points: np.ndarray, margin: float = 25.0) -> float:
    """Area (m^2) of the bounding box of the points widened by ``margin``."""
    size = np.ptp(points, axis=0) + 2.0 * margin
    return float(size[0] * size[1])
