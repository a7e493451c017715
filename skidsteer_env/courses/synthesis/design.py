"""A synthesised course's design (path, profiles, roughness, features, soils, speeds, notes) and the
discrete road features its recipes place: potholes and ruts."""

from __future__ import annotations

import math
import textwrap
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from skidsteer_env.courses.synthesis.geometry import (
    arc_lengths,
    min_radius,
    round_points,
)
from skidsteer_env.courses.synthesis.profiles import A_LAT, A_LONG, speed_profile


# ============================================================================ course records
@dataclass
class Design:
    """A course being synthesised (everything a course file holds)."""

    id: str
    name: str
    description: str
    source: str
    notes: str
    closed: bool
    points: np.ndarray
    default_speed: float
    profile: tuple[list[float], list[float]] | None = None
    iso_class: str | None = None
    roughness_seed: int = 0
    features: list[dict] = field(default_factory=list)
    soils: list[dict] = field(default_factory=list)
    speeds: list[float] | None = None
    max_grade: float | None = None
    min_turn_radius_m: float | None = None
    grid_spacing_m: float = 0.5
    corridor_half_width_m: float = 25.0

    @property
    def length(self) -> float:
        return arc_lengths(self.points, self.closed)[1]

    def to_dict(self) -> dict:
        """The course file as a mapping (key order as written)."""
        elevation: dict = {"type": "flat"}
        if self.profile is not None:
            elevation = {
                "type": "profile",
                "distance_m": self.profile[0],
                "height_m": self.profile[1],
            }
        return {
            "id": self.id,
            "name": self.name,
            "description": self.description,
            "source": self.source,
            "notes": self.notes,
            "closed": self.closed,
            "default_speed_m_s": self.default_speed,
            "max_grade": self.max_grade,
            "min_turn_radius_m": self.min_turn_radius_m,
            "corridor_half_width_m": self.corridor_half_width_m,
            "grid_spacing_m": self.grid_spacing_m,
            "roughness": {"iso_class": self.iso_class, "seed": self.roughness_seed},
            "soils": self.soils,
            "features": self.features,
            "elevation": elevation,
            "waypoints": [[float(x), float(y)] for x, y in self.points],
            "speed_profile": self.speeds,
        }


# ============================================================================ features
def potholes(
    rng: np.random.Generator,
    span: tuple[float, float],
    spacing: tuple[float, float],
    diameter: tuple[float, float],
    depth: tuple[float, float],
    offset: float,
) -> list[dict]:
    """Potholes every ``spacing`` (m, uniform range) over the arc lengths ``span``."""
    out, s = [], span[0] + float(rng.uniform(*spacing))
    while s < span[1]:
        dia = float(rng.uniform(*diameter))
        out.append(
            {
                "kind": "pothole",
                "at_m": round(s, 2),
                "length_m": round(dia, 2),
                "depth_m": round(float(rng.uniform(*depth)), 3),
                "offset_m": round(float(rng.uniform(-offset, offset)), 2),
            }
        )
        s += dia + float(rng.uniform(*spacing))
    return out


def ruts(at: float, length: float, depth: float, track: float = 2.0, width: float = 1.0):
    """A pair of ruts (one per wheel track, ``track`` m apart) over [at, at + length]."""
    return [
        {
            "kind": "rut",
            "at_m": round(at, 2),
            "length_m": round(length, 2),
            "depth_m": round(depth, 3),
            "offset_m": side * 0.5 * track,
            "width_m": width,
        }
        for side in (1.0, -1.0)
    ]


def _feature_end(f: dict) -> float:
    return f["at_m"] + f["length_m"]


def _notes(*lines: str) -> str:
    """Assumption lines as a bullet list wrapped at 96 columns."""
    return "".join(
        textwrap.fill(x, 96, initial_indent="- ", subsequent_indent="  ") + "\n" for x in lines
    )


_COMMON_NOTES = (
    "All geometry is synthesised (the surveyed course is not public) from the public "
    "description; every number below is an assumption unless a source is named.",
    "Path: straights joined by tangent circular arcs, waypoints every ~2 m (mm precision).",
    "Roughness: ISO 8608 random surface of the stated class, wavelengths 20 m down to three "
    "grid cells; longer waves are part of the elevation profile.",
    f"Speed profile: cruise speed limited to sqrt({A_LAT} m/s^2 x R) in curves and by section "
    f"limits, with {A_LONG} m/s^2 speed changes between (assumed comfortable limits of a "
    "skid-steered 9 t vehicle).",
)


_ELEVATION_NOTE = (
    "Elevation: a smooth random grade signal (sum of sinusoids, tanh-saturated, Gaussian "
    "vertical curves) integrated along the path and scaled to the course's max_grade; it is "
    "extruded across the path (no cross slope on the road)."
)


def finish_design(d: Design, caps: Sequence[tuple[float, float, float]] = ()) -> Design:
    """Round, add the speed profile and the measured minimum radius."""
    d.points = round_points(d.points)
    d.speeds = speed_profile(d.points, d.closed, d.default_speed, caps)
    radius = min_radius(d.points, d.closed)
    d.min_turn_radius_m = None if math.isinf(radius) else math.floor(10.0 * radius) / 10.0
    d.features = sorted(d.features, key=lambda f: (f["at_m"], f["kind"], f.get("offset_m", 0)))
    return d


def _drop_overlaps(features: list[dict]) -> list[dict]:
    """Drop potholes that fall inside a rut section (ruts win)."""
    rut_spans = [(f["at_m"] - 3.0, _feature_end(f) + 3.0) for f in features if f["kind"] == "rut"]
    return [
        f
        for f in features
        if f["kind"] != "pothole"
        or not any(a < _feature_end(f) and f["at_m"] < b for a, b in rut_spans)
    ]
