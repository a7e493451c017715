"""Procedural courses for RL training: random, smooth, drivable, deterministic per seed.

``random_course(seed, difficulty)`` draws an open path of straights and circular arcs, an
elevation profile, an ISO 8608 roughness class, discrete features and soil segments, all
growing harder with ``difficulty`` in [0, 1]:

* curves: arc radii log-uniform in [10 + 40 (1 - d), 30 + 170 (1 - d)] m (10-30 m at d = 1,
  50-200 m at d = 0), turns of 20 deg up to 50 + 70 d deg; straights shorten with d;
* grades: largest grade 2% + 23% d (25% at d = 1), capped at 8% in turns tighter than 30 m;
* roughness: ISO class A at d = 0 to E at d = 1 (``"ABCDE"[round(4 d)]``);
* soils: 40-120 m segments; hard soils (asphalt, concrete, gravel) dominate at low d, firm
  clays appear with d, soft soils (sandy loam, clay, dry sand, LETE sand) from moderate d;
* features: potholes, bumps and ruts, about 4 d per 300 m, sized with d;
* cruise speed 8 - 4 d m/s with a curve speed profile.

The same (seed, difficulty, length) always gives the same course (NumPy ``default_rng`` seeded
with them); stretches of path keep 30 m apart (no crossings). The numbers are training-
distribution choices, not measurements. Built on the helpers of ``courses.synthesis``.

A procedural course has the id ``procedural:SEED:DIFFICULTY[:LENGTH_M]`` (:func:`procedural_id`,
loaded by ``courses.load_course``). Seeds fall in three disjoint ranges: the environment draws its
training courses' seeds below :data:`TRAINING_SEED_END` (2**31 - 1); the validation split
(checkpoint selection) starts at :data:`VALIDATION_SEED_BASE` and the held-out benchmark suite
at :data:`HELDOUT_SEED_BASE`, both above every training seed, so a held-out course is never a
training course. (The roughness surface's seed is the course seed modulo 2**31, so it can repeat
a training course's surface; the path, profile, soils and features come from the full seed.)
"""

from __future__ import annotations

import math

import numpy as np

from skidsteer_env.config.course import library_soil_names
from skidsteer_env.courses.course import Course
from skidsteer_env.courses.synthesis.design import Design, finish_design, ruts
from skidsteer_env.courses.synthesis.geometry import (
    arc_lengths,
    arc_path,
    clearance_ok,
    round_points,
)
from skidsteer_env.courses.synthesis.profiles import elevation_profile, soil_segments

SOIL_TIERS: dict[str, tuple[str, ...]] = {
    "hard": ("asphalt", "concrete", "gravel"),
    "firm": ("lean-clay", "heavy-clay"),
    "soft": ("sandy-loam", "clay", "dry-sand", "lete-sand"),
}
CLEARANCE_M = 30.0
TRAINING_SEED_END = 2**31 - 1  # the environment draws training seeds in [0, this)
HELDOUT_SEED_BASE = 2**32  # the held-out suite's seeds: HELDOUT_SEED_BASE + k
VALIDATION_SEED_BASE = 2**32 + 2**20  # the validation split's: VALIDATION_SEED_BASE + k
DEFAULT_LENGTH_M = 300.0
ID_PREFIX = "procedural:"
MAX_ATTEMPTS = 200


def _rng(seed: int, difficulty: float, length_m: float, attempt: int) -> np.random.Generator:
    return np.random.default_rng([int(seed), round(difficulty * 1e6), round(length_m), attempt])


def _pieces(rng: np.random.Generator, d: float, length_m: float) -> list[tuple[float, float]]:
    """Alternating straights and arcs ``(length, curvature)`` adding up to ``length_m``."""
    r_lo, r_hi = 10.0 + 40.0 * (1.0 - d), 30.0 + 170.0 * (1.0 - d)
    max_turn = math.radians(50.0 + 70.0 * d)
    pieces, total = [], 0.0
    while total < length_m:
        straight = 5.0 + (1.0 - 0.6 * d) * float(rng.uniform(10.0, 60.0))
        radius = math.exp(float(rng.uniform(math.log(r_lo), math.log(r_hi))))
        turn = float(rng.uniform(math.radians(20.0), max_turn)) * float(rng.choice([-1.0, 1.0]))
        pieces += [(straight, 0.0), (radius * abs(turn), math.copysign(1.0 / radius, turn))]
        total += straight + radius * abs(turn)
    out, acc = [], 0.0
    for length, kappa in pieces:  # cut the chain at length_m
        take = min(length, length_m - acc)
        if take > 0.5:
            out.append((take, kappa))
        acc += length
        if acc >= length_m:
            break
    return out


def _path(seed: int, d: float, length_m: float) -> tuple[np.ndarray, int]:
    for attempt in range(MAX_ATTEMPTS):
        rng = _rng(seed, d, length_m, attempt)
        pts = round_points(arc_path(_pieces(rng, d, length_m)))
        if clearance_ok(pts, False, CLEARANCE_M):
            return pts, attempt
    raise RuntimeError(f"no clear random path for seed {seed}")


def _soil_weights(d: float) -> tuple[list[str], list[float]]:
    library = set(library_soil_names())
    tier_w = {"hard": 1.0 - 0.7 * d, "firm": 0.5 * d, "soft": 0.8 * max(0.0, d - 0.2) ** 1.5}
    names, weights = [], []
    for tier, members in SOIL_TIERS.items():
        present = [m for m in members if m in library]
        for m in present:
            names.append(m)
            weights.append(tier_w[tier] / len(present))
    return names, weights


def _features(rng: np.random.Generator, d: float, total: float) -> list[dict]:
    out: list[dict] = []
    for _ in range(int(rng.poisson(4.0 * d * total / 300.0))):
        at = float(rng.uniform(20.0, max(21.0, total - 30.0)))
        kind = str(rng.choice(["pothole", "bump", "rut"]))
        if kind == "pothole":
            out.append(
                {
                    "kind": "pothole",
                    "at_m": round(at, 2),
                    "length_m": round(float(rng.uniform(1.0, 2.0)), 2),
                    "depth_m": round(0.02 + 0.10 * d * float(rng.random()), 3),
                    "offset_m": round(float(rng.uniform(-1.5, 1.5)), 2),
                }
            )
        elif kind == "bump":
            out.append(
                {
                    "kind": "bump",
                    "at_m": round(at, 2),
                    "length_m": round(float(rng.uniform(1.0, 3.0)), 2),
                    "height_m": round((0.03 + 0.07 * d) * float(rng.choice([-1.0, 1.0])), 3),
                }
            )
        else:
            out += ruts(at, float(rng.uniform(10.0, 25.0)), 0.02 + 0.06 * d)
    return sorted(out, key=lambda f: (f["at_m"], f.get("offset_m", 0.0)))


def random_course_data(seed: int, difficulty: float, length_m: float = 300.0) -> dict:
    """The course file content (a mapping) of a procedural course."""
    d = float(difficulty)
    if int(seed) < 0:
        raise ValueError(f"seed must be >= 0, got {seed}")
    if not 0.0 <= d <= 1.0:
        raise ValueError(f"difficulty must be in [0, 1], got {difficulty}")
    if not 50.0 <= length_m <= 20_000.0:
        raise ValueError(f"length_m must be in [50, 20000] m, got {length_m}")
    pts, attempt = _path(seed, d, float(length_m))
    rng = _rng(seed, d, length_m, MAX_ATTEMPTS + 1)
    total = arc_lengths(pts, False)[1]
    grade = 0.02 + 0.23 * d
    profile = elevation_profile(
        rng, pts, False, grade, (60.0, 250.0), turn_grade=min(grade, 0.08), n_waves=4
    )
    names, weights = _soil_weights(d)
    cruise = round(8.0 - 4.0 * d, 2)
    design = Design(
        id=f"random-{int(seed)}-d{d:.3f}",
        name=f"Procedural course (seed {seed}, difficulty {d:g})",
        description="Random training course of straights and arcs.",
        source="skidsteer_env.courses.procedural",
        notes=f"Procedural (seed {seed}, difficulty {d:g}, path attempt {attempt}); every value "
        "is a training-distribution choice, see skidsteer_env.courses.procedural.\n",
        closed=False,
        points=pts,
        default_speed=cruise,
        profile=profile,
        iso_class="ABCDE"[round(4.0 * d)],
        roughness_seed=int(seed) % 2**31,
        features=_features(rng, d, total),
        soils=soil_segments(rng, total, names, weights, (40.0, 120.0)),
        max_grade=round(grade, 4),
        corridor_half_width_m=15.0,
    )
    return finish_design(design).to_dict()


def random_course(
    seed: int, difficulty: float, length_m: float = 300.0, grid_spacing_m: float | None = None
) -> Course:
    """A procedural training course (see the module docstring); deterministic per arguments."""
    data = random_course_data(seed, difficulty, length_m)
    return Course.from_dict(
        data,
        source=f"random_course(seed={seed}, difficulty={difficulty})",
        grid_spacing_m=grid_spacing_m,
    )


def procedural_id(seed: int, difficulty: float, length_m: float = DEFAULT_LENGTH_M) -> str:
    """The course id of ``random_course(seed, difficulty, length_m)``."""
    return f"{ID_PREFIX}{int(seed)}:{float(difficulty):g}:{float(length_m):g}"


def parse_procedural_id(course_id: str) -> tuple[int, float, float]:
    """(seed, difficulty, length m) of ``procedural:SEED:DIFFICULTY[:LENGTH_M]``; a ConfigError
    naming the id and the part that is wrong."""
    from skidsteer_env.errors import ConfigError

    parts = course_id[len(ID_PREFIX) :].split(":") if course_id.startswith(ID_PREFIX) else []
    form = "procedural:SEED:DIFFICULTY[:LENGTH_M], e.g. procedural:7:0.5:300"
    if len(parts) not in (2, 3):
        raise ConfigError(course_id, "course", "not a procedural course id", form)
    try:
        seed = int(parts[0])
        difficulty = float(parts[1])
        length = float(parts[2]) if len(parts) == 3 else DEFAULT_LENGTH_M
    except ValueError:
        raise ConfigError(course_id, "course", "a part is not a number", form) from None
    checks = (
        ("seed", seed >= 0, "an integer >= 0"),
        ("difficulty", 0.0 <= difficulty <= 1.0, "in [0, 1]"),
        ("length_m", 50.0 <= length <= 20_000.0, "in [50, 20000] m"),
    )
    for key, ok, allowed in checks:
        if not ok:
            raise ConfigError(course_id, key, "out of range", allowed)
    return seed, difficulty, length
