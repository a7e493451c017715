"""The combination course: pieces of the other courses joined by connector arcs, their layers
(elevation, soils, features) carried over."""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
from scipy.interpolate import PchipInterpolator
from scipy.ndimage import gaussian_filter1d, maximum_filter1d

from skidsteer_env.courses.course import MAX_GRID_NODES
from skidsteer_env.courses.synthesis.design import (
    _COMMON_NOTES,
    Design,
    _feature_end,
    _notes,
    finish_design,
)
from skidsteer_env.courses.synthesis.geometry import (
    SPACING_M,
    STRAIGHT_KAPPA,
    _r,
    arc_lengths,
    arc_path,
    bbox_area,
    clearance_ok,
    curvature,
    round_points,
)
from skidsteer_env.courses.synthesis.profiles import PROFILE_STEP_M
from skidsteer_env.courses.synthesis.recipes import churchville_b, munson, perryman_a


# ============================================================================ combination
@dataclass
class Piece:
    """A stretch [a, b] of a design in its own coordinates, ready to be joined."""

    points: np.ndarray
    heights: np.ndarray  # elevation at the points, m
    soils: list[dict]  # from_m relative to the stretch start
    features: list[dict]  # at_m relative to the stretch start
    source: str


def _profile_fn(d: Design) -> Callable[[np.ndarray], np.ndarray]:
    if d.profile is None:
        return np.zeros_like
    return PchipInterpolator(np.asarray(d.profile[0]), np.asarray(d.profile[1]))


def _cut_near(d: Design, target: float, window: float = 150.0) -> float:
    """Arc length near ``target`` on a straight (no curvature within 15 m) with the smallest
    grade: a clean place to cut the course."""
    pts = d.points
    s, _ = arc_lengths(pts, d.closed)
    straight = (
        maximum_filter1d(
            np.abs(curvature(pts, d.closed)),
            2 * round(15.0 / SPACING_M) + 1,
            mode="wrap" if d.closed else "nearest",
        )
        < STRAIGHT_KAPPA
    )
    cand = np.flatnonzero(straight & (np.abs(s - target) <= window))
    if cand.size == 0:
        return float(target)
    grade = np.abs(np.gradient(_profile_fn(d)(s), s))
    return float(s[cand[np.argmin(grade[cand] + 1e-4 * np.abs(s[cand] - target))]])


def _piece(d: Design, a: float, b: float) -> Piece:
    """The stretch of ``d`` between arc lengths a < b (ends interpolated)."""
    s, _ = arc_lengths(d.points, d.closed)
    inner = (s > a + 0.5) & (s < b - 0.5)
    ends = [np.interp(x, s, d.points[:, k]) for x in (a, b) for k in (0, 1)]
    pts = np.vstack([ends[:2], d.points[inner], ends[2:]])
    ss = np.concatenate([[a], s[inner], [b]])
    soils = [{"from_m": 0.0, "soil": _soil_at(d.soils, a)}]
    soils += [
        {"from_m": round(x["from_m"] - a, 1), "soil": x["soil"]}
        for x in d.soils
        if a < x["from_m"] < b
    ]
    feats = [
        {**f, "at_m": round(f["at_m"] - a, 2)}
        for f in d.features
        if f["at_m"] >= a and _feature_end(f) <= b
    ]
    return Piece(pts, _profile_fn(d)(ss), soils, feats, d.id)


def _soil_at(soils: list[dict], s: float) -> str:
    return [x["soil"] for x in soils if x["from_m"] <= s][-1]


def _placed(p: Piece, start: np.ndarray, heading: float, mirror: bool) -> np.ndarray:
    """The piece's points moved so that it starts at ``start`` heading ``heading``."""
    q = p.points - p.points[0]
    h0 = math.atan2(*(p.points[min(3, len(q) - 1)] - p.points[0])[::-1])
    c, s = math.cos(-h0), math.sin(-h0)
    local = q @ np.array([[c, s], [-s, c]])  # start tangent along +x
    if mirror:
        local[:, 1] *= -1.0
    c, s = math.cos(heading), math.sin(heading)
    return start + local @ np.array([[c, s], [-s, c]])


CONNECTOR_RADIUS_M = 60.0


CONNECTOR_TURNS_DEG = (0.0, 45.0, -45.0, 90.0, -90.0)


def _connector(start: np.ndarray, heading: float, turn_deg: float) -> tuple[np.ndarray, float]:
    """A 15 m straight, an arc of CONNECTOR_RADIUS_M turning ``turn_deg``, a 15 m straight:
    (points, the first one excluded, end heading)."""
    turn = math.radians(turn_deg)
    arc = (CONNECTOR_RADIUS_M * abs(turn), math.copysign(1.0 / CONNECTOR_RADIUS_M, turn))
    pieces = [(15.0, 0.0), arc, (15.0, 0.0)] if turn else [(30.0, 0.0)]
    return arc_path(pieces, SPACING_M, tuple(start), heading)[1:], heading + turn


def _join(pieces: list[Piece], mirrors: Sequence[bool], turns: Sequence[float]) -> np.ndarray:
    """The pieces end to end (optionally mirrored), joined by connectors turning ``turns``."""
    out, start, heading = [], np.zeros(2), 0.0
    for k, (p, m) in enumerate(zip(pieces, mirrors, strict=True)):
        if k:
            link, heading = _connector(out[-1][-1], heading, turns[k - 1])
            out.append(link)
            start = link[-1]
        pts = _placed(p, start, heading, m)
        out.append(pts if k == 0 else pts[1:])
        d = pts[-1] - pts[-4]
        heading = math.atan2(d[1], d[0])
    return np.vstack(out)


def _connector_length(turn_deg: float) -> float:
    return 30.0 + CONNECTOR_RADIUS_M * math.radians(abs(turn_deg))


def combination(seed: int = 1601) -> Design:
    """Combination: stretches of Churchville B, Perryman A and Munson joined end to end."""
    spans = [
        (churchville_b(), 600.0, 1500.0),
        (perryman_a(), 1000.0, 1500.0),
        (munson(), 0.0, 1050.0),
    ]
    pieces, cuts = [], []
    for d, a, length in spans:
        a = _cut_near(d, a) if a > 0.0 else 0.0
        b = _cut_near(d, a + length)
        pieces.append(_piece(d, a, b))
        cuts.append((d.id, round(a, 1), round(b, 1)))
    pts, mirrors, turns = _combination_layout(pieces)
    profile, soils, feats = _joined_layers(pieces, mirrors, turns, pts)
    spacing = max(0.5, math.sqrt(bbox_area(pts) / MAX_GRID_NODES))
    min_size = round(2.5 * spacing, 2)
    feats = [_coarsened(f, min_size) for f in feats]
    d = Design(
        id="combination",
        name="Combination course (synthesised)",
        description="Segments of Churchville B (hills, tight turns), Perryman A (gravel and "
        "clay road) and Munson (paved ride features) joined into one open course.",
        source="docs/COURSES.md; the stretches come from the synthesised churchville-b, "
        "perryman-a and munson courses of this library.",
        notes=_notes(
            *_COMMON_NOTES,
            "Stretches (course, from_m, to_m of that course): "
            + "; ".join(f"{c} {a}-{b}" for c, a, b in cuts)
            + "; cut on straights where the grade is smallest and joined by connectors (15 m "
            f"straight, {CONNECTOR_RADIUS_M:.0f} m radius arc, 15 m straight) turning "
            f"{turns} deg, stretches mirrored: {mirrors} (the first layout, in a fixed search "
            "order, whose stretches keep clear of each other).",
            "Elevation: the stretches' profiles joined end to end (heights offset to be "
            "continuous, connectors flat) and smoothed over ~5 m; grades <= 30% (Churchville).",
            "Roughness: one class for the whole course, C (ASSUMPTION: the Munson stretch is "
            "therefore rougher than its own class B).",
            "Features and soils of each stretch are kept at their place along it; the features "
            f"are enlarged to at least {min_size} m (wavelength, sett size, bump and pothole "
            f"length, rut width): this course's height grid is ~{spacing:.2f} m (its bounding "
            "box is large), too coarse for the 0.5-1.2 m Munson features.",
            "Cruise 5 m/s (assumed); section limits of the Munson features kept.",
        ),
        closed=False,
        points=pts,
        default_speed=5.0,
        profile=profile,
        iso_class="C",
        roughness_seed=seed,
        features=feats,
        soils=soils,
        max_grade=0.30,
    )
    caps = [(f["at_m"], _feature_end(f), 3.0) for f in feats if f["kind"] != "pothole"]
    return finish_design(d, caps)


def _coarsened(f: dict, min_size: float) -> dict:
    """The feature with its characteristic size raised to at least ``min_size`` (m)."""
    key = {"washboard": "wavelength_m", "belgian_block": "block_size_m", "rut": "width_m"}.get(
        f["kind"], "length_m"
    )
    if f.get(key, min_size) >= min_size:
        return f
    g = {**f, key: min_size}
    if f["kind"] == "washboard":
        g["length_m"] = max(f["length_m"], 2.0 * min_size)
    return g


def _combination_layout(pieces: list[Piece]) -> tuple[np.ndarray, list[bool], list[float]]:
    """First (mirrors, connector turns), in a fixed order, whose joined path keeps clearance."""
    for code in range(2 ** len(pieces)):
        mirrors = [bool(code >> k & 1) for k in range(len(pieces))]
        for t1 in CONNECTOR_TURNS_DEG:
            for t2 in CONNECTOR_TURNS_DEG:
                pts = round_points(_join(pieces, mirrors, (t1, t2)))
                if clearance_ok(pts, False):
                    return pts, mirrors, [t1, t2]
    raise RuntimeError("no clear combination layout")


def _joined_layers(
    pieces: list[Piece], mirrors: Sequence[bool], turns: Sequence[float], pts: np.ndarray
) -> tuple[tuple[list[float], list[float]], list[dict], list[dict]]:
    """Profile, soils and features of the joined pieces along the joined path."""
    s_all, total = arc_lengths(pts, False)
    knots_s, knots_h, soils, feats = [], [], [], []
    offset_s, offset_h = 0.0, 0.0
    for k, (p, m) in enumerate(zip(pieces, mirrors, strict=True)):
        sp, length = arc_lengths(p.points, False)
        h = p.heights - p.heights[0] + offset_h
        knots_s.append(sp + offset_s)
        knots_h.append(h)
        soils += [{"from_m": round(x["from_m"] + offset_s, 1), "soil": x["soil"]} for x in p.soils]
        for f in p.features:
            g = {**f, "at_m": round(f["at_m"] + offset_s, 2)}
            if m and "offset_m" in g:
                g["offset_m"] = -g["offset_m"]
            feats.append(g)
        offset_s += length + (_connector_length(turns[k]) if k < len(turns) else 0.0)
        offset_h = float(h[-1])
    ks, kh = np.concatenate(knots_s), np.concatenate(knots_h)
    fine = np.linspace(0.0, total, math.ceil(total) + 1)
    hf = gaussian_filter1d(np.interp(fine, ks, kh), 5.0, mode="nearest")
    d = np.linspace(0.0, total, math.ceil(total / PROFILE_STEP_M) + 1)
    merged = [x for i, x in enumerate(soils) if i == 0 or x["soil"] != soils[i - 1]["soil"]]
    return (_r(d), _r(np.interp(d, fine, hf) - hf[0])), merged, feats
