"""The recipes of the built-in courses: each follows its published description (docs/COURSES.md)
with a fixed seed."""

from __future__ import annotations

import math

import numpy as np

from skidsteer_env.courses.synthesis.design import (
    _COMMON_NOTES,
    _ELEVATION_NOTE,
    Design,
    _drop_overlaps,
    _notes,
    finish_design,
    potholes,
    ruts,
)
from skidsteer_env.courses.synthesis.geometry import (
    SPACING_M,
    STRAIGHT_KAPPA,
    arc_lengths,
    build_loop,
    corner_radii,
    curvature,
    fit_radii,
    search_loop,
    turn_angles,
)
from skidsteer_env.courses.synthesis.profiles import (
    _scaled_profile,
    elevation_profile,
    soil_segments,
    undulations,
)


# ============================================================================ the courses
def _perryman_a_features(rng: np.random.Generator, total: float) -> list[dict]:
    """Perryman A's potholes, limited washboard, water erosion and rock outcrops along a loop of
    ``total`` m (drawn from ``rng`` in this order)."""
    feats = potholes(rng, (100.0, total - 100.0), (250.0, 450.0), (1.5, 2.5), (0.04, 0.10), 1.5)
    for at in rng.uniform(200.0, total - 300.0, 2):  # limited washboard
        feats.append(
            {
                "kind": "washboard",
                "at_m": round(float(at), 1),
                "length_m": 50.0,
                "amplitude_m": 0.015,
                "wavelength_m": 3.0,
            }
        )
    for at in rng.uniform(100.0, total - 100.0, 3):  # water erosion: shallow transverse dips
        feats.append(
            {"kind": "bump", "at_m": round(float(at), 1), "length_m": 4.0, "height_m": -0.06}
        )
    for at in rng.uniform(100.0, total - 100.0, 3):  # rock outcrops: short humps in one track
        feats.append(
            {
                "kind": "bump",
                "at_m": round(float(at), 1),
                "length_m": 2.0,
                "height_m": 0.06,
                "offset_m": round(float(rng.choice([-1.0, 1.0])), 1),
                "width_m": 1.5,
            }
        )
    return feats


def perryman_a(seed: int = 1101) -> Design:
    """Perryman A: ~4.8 km gravel and clay loop, grades <= 3%, moderate roughness, a few
    sharp curves (ATC description: "3 mile gravel and clay road ... slopes up to 3 percent ...
    limited washboard, potholes, water erosion, and rock outcrop ... several sharp curves")."""

    def accept(pts: np.ndarray, radii: np.ndarray) -> bool:
        sharp = int(np.sum(radii <= 30.0))
        return 3 <= sharp <= 6 and not np.any((radii > 30.0) & (radii < 80.0))

    pts, _, attempt = search_loop(
        seed,
        4800.0,
        accept,
        1.4e6,
        n=14,
        axes=(1000.0, 250.0),
        radial_jitter=0.15,
        radius_classes=((35.0, (15.0, 25.0)), (0.0, (150.0, 500.0))),
        max_turn_deg=110.0,
    )
    rng = np.random.default_rng([seed, 1])
    total = arc_lengths(pts, True)[1]
    profile = elevation_profile(rng, pts, True, 0.028, (250.0, 1200.0), n_waves=5)
    feats = _perryman_a_features(rng, total)
    soils = soil_segments(
        rng, total, ["gravel", "lean-clay", "clay"], [0.5, 0.3, 0.2], (300.0, 800.0)
    )
    d = Design(
        id="perryman-a",
        name="Perryman A (synthesised)",
        description="About 3 mi (4.8 km) closed loop of gravel and clay road on bottomland flat "
        "and lower terrace; grades up to 3%; moderate roughness with limited washboard, potholes, "
        "water erosion and rock outcrops; mild alignment with several sharp curves.",
        source="Aberdeen Test Center test-course description of Perryman A (as quoted in "
        "docs/COURSES.md); ISO 8608 for the roughness class.",
        notes=_notes(
            *_COMMON_NOTES,
            _ELEVATION_NOTE,
            f"Loop: random 14-gon around a 2:1 ellipse (seed {seed}, attempt {attempt}) scaled "
            "to 4.8 km; 3-6 sharp curves of 15-25 m radius, the other corners 150-500 m.",
            "Grade limit 3% from the description; profile designed to 2.8% so that roughness "
            "does not push the measured grade past 3%.",
            "Roughness class C for 'moderate' (graded road); potholes 1.5-2.5 m across, "
            "4-10 cm deep, every 250-450 m; washboard shown as two 50 m patches of 3 m "
            "wavelength, 1.5 cm amplitude (real gravel washboard, ~0.7 m, is below the "
            "~0.6 m grid this large loop gets); erosion as 6 cm transverse dips 4 m long; "
            "rock outcrops as 6 cm humps 2 m long under one wheel track.",
            "Soils: 'gravel' and 'lean-clay' (graded, compacted clay road) with some 'clay' "
            "(the soft, wet clay of the library) in 300-800 m segments.",
            "Cruise 8 m/s (assumed).",
        ),
        closed=True,
        points=pts,
        default_speed=8.0,
        profile=profile,
        iso_class="C",
        roughness_seed=seed,
        features=feats,
        soils=soils,
        max_grade=0.03,
    )
    return finish_design(d)


def perryman_1_outer(seed: int = 1201) -> Design:
    """Perryman I, outer loop: an old railroad bed, nearly straight with mild curves, rough from
    ruts and potholes, fine-grained soil."""
    rng = np.random.default_rng([seed, 0])
    length, width = 1600.0, 220.0
    south = [(x + rng.uniform(-40, 40), rng.uniform(-12, 12)) for x in (320, 640, 960, 1280)]
    north = [
        (x + rng.uniform(-40, 40), width + rng.uniform(-12, 12)) for x in (1280, 960, 640, 320)
    ]
    v = np.array([(0.0, 0.0), *south, (length, 0.0), (length, width), *north, (0.0, width)])
    phi = np.degrees(np.abs(turn_angles(v, True)))
    radii = corner_radii(rng, phi, ((45.0, (70.0, 90.0)), (0.0, (400.0, 1000.0))))
    pts, _ = build_loop(v, fit_radii(v, radii, True), None)
    total = arc_lengths(pts, True)[1]
    profile = elevation_profile(rng, pts, True, 0.009, (400.0, 1500.0), n_waves=4)
    feats = potholes(rng, (50.0, total - 50.0), (60.0, 160.0), (1.0, 2.0), (0.013, 0.127), 1.8)
    pos = 150.0
    while pos < total - 300.0:
        rut_len = float(rng.uniform(40.0, 150.0))
        feats += ruts(pos, rut_len, float(rng.uniform(0.04, 0.10)))
        pos += rut_len + float(rng.uniform(250.0, 500.0))
    feats = _drop_overlaps(feats)
    soils = soil_segments(rng, total, ["sandy-loam", "clay"], [0.6, 0.4], (200.0, 600.0))
    d = Design(
        id="perryman-1-outer",
        name="Perryman I outer loop (synthesised)",
        description="Old railroad bed of fine-grained soil with some rock on a level lower "
        "terrace and bottomland flat; rough from old ruts and potholes; reasonably straight with "
        "some mild curves. 'Outer': the outer loop of the course.",
        source="Aberdeen Test Center test-course description of Perryman I (as quoted in "
        "docs/COURSES.md); pothole depths 0.5-5 in from the Perryman II description.",
        notes=_notes(
            *_COMMON_NOTES,
            _ELEVATION_NOTE,
            "Loop: an elongated ~1.6 km x 0.22 km circuit (both long sides nearly straight "
            "with 400-1000 m radius bends, 70-90 m radius end curves), ~3.5 km; the real "
            "layout of the outer loop is not public.",
            "Grades <= 1% (a railroad bed); profile designed to 0.9%.",
            "Roughness class D ('rough'); potholes 1-2 m across, 1.3-12.7 cm deep (0.5-5 in), "
            "every 60-160 m within 1.8 m of the centreline; ruts in both wheel tracks (2 m "
            "apart, cosine troughs 1 m wide (0.5 m at half depth), 4-10 cm deep) over 40-150 m "
            "sections every 250-500 m.",
            "Soils: 'sandy-loam' and 'clay' (fine-grained) in 200-600 m segments.",
            "Cruise 6 m/s (assumed).",
        ),
        closed=True,
        points=pts,
        default_speed=6.0,
        profile=profile,
        iso_class="D",
        roughness_seed=seed,
        features=feats,
        soils=soils,
        max_grade=0.01,
    )
    return finish_design(d)


def perryman_3(seed: int = 1301) -> Design:
    """Perryman III: flat overall with random undulations, soft fine-grained native soil."""

    pts, _, attempt = search_loop(
        seed,
        3000.0,
        lambda pts, radii: True,
        0.9e6,
        n=10,
        axes=(600.0, 300.0),
        radial_jitter=0.15,
        radius_classes=((45.0, (20.0, 35.0)), (0.0, (60.0, 200.0))),
        max_turn_deg=110.0,
    )
    rng = np.random.default_rng([seed, 1])
    total = arc_lengths(pts, True)[1]
    step = 2.0
    n = math.ceil(total / step)
    d_nodes = np.linspace(0.0, total, n + 1)
    macro_d, macro_h = elevation_profile(rng, pts, True, 0.008, (500.0, 1500.0), n_waves=3)
    wave = undulations(rng, d_nodes, (15.0, 80.0), 8, total, True)
    wave *= 0.025 / np.abs(np.gradient(wave, d_nodes)).max()
    h = np.interp(d_nodes, macro_d, macro_h) + wave
    h[-1] = h[0]
    profile = _scaled_profile(d_nodes, h - h[0], 0.03)
    soils = soil_segments(rng, total, ["clay", "sandy-loam"], [0.6, 0.4], (200.0, 500.0))
    d = Design(
        id="perryman-3",
        name="Perryman III (synthesised)",
        description="Bottomland flat and lower level terrace of native fine-grained soil; "
        "random undulations of varying frequency and amplitude (milder than Perryman IV).",
        source="Aberdeen Test Center test-course descriptions of Perryman III and IV (as quoted "
        "in docs/COURSES.md); ISO 8608.",
        notes=_notes(
            *_COMMON_NOTES,
            _ELEVATION_NOTE,
            f"Loop: random 10-gon (seed {seed}, attempt {attempt}) scaled to ~3 km, corner "
            "radii 20-35 m (sharp) and 60-200 m; length and layout assumed.",
            "Elevation: flat overall (macro grade <= 0.8%) plus undulations: 8 sinusoids of "
            "15-80 m wavelength (whole periods per lap), amplitudes proportional to the "
            "wavelength, each under a slow random envelope (varying amplitude), grades <= 2.5%; "
            "total grade scaled to 3%, stored every 2 m (limit stated as 3.5%).",
            "Roughness class D on top of the undulations; along the path the height PSD is "
            "about class D-E at 0.01-0.1 cycles/m (the undulations) and D above 0.1 cycles/m.",
            "Soils: 'clay' (38% moisture, soft) and 'sandy-loam' in 200-500 m segments.",
            "Cruise 5 m/s (assumed).",
        ),
        closed=True,
        points=pts,
        default_speed=5.0,
        profile=profile,
        iso_class="D",
        roughness_seed=seed,
        soils=soils,
        max_grade=0.035,
    )
    return finish_design(d)


def churchville_b(seed: int = 1401) -> Design:
    """Churchville B: a hilly winding loop with steep long grades (<= 30%) and tight turns."""

    def accept(pts: np.ndarray, radii: np.ndarray) -> bool:
        return int(np.sum(radii <= 15.5)) >= 6

    pts, _, attempt = search_loop(
        seed,
        4800.0,
        accept,
        1.2e6,
        n=30,
        axes=(500.0, 380.0),
        radial_jitter=0.2,
        lobes=7,
        lobe_amp=(0.05, 0.3),
        max_turn_deg=145.0,
        radius_classes=((50.0, (10.0, 15.0)), (25.0, (25.0, 60.0)), (0.0, (60.0, 200.0))),
    )
    rng = np.random.default_rng([seed, 1])
    total = arc_lengths(pts, True)[1]
    profile = elevation_profile(
        rng,
        pts,
        True,
        0.29,
        (300.0, 1200.0),
        turn_grade=0.08,
        n_waves=5,
        saturation=2.0,
        smooth_m=10.0,
    )
    soils = soil_segments(
        rng, total, ["gravel", "lean-clay", "heavy-clay"], [0.5, 0.3, 0.2], (250.0, 700.0)
    )
    d = Design(
        id="churchville-b",
        name="Churchville B (synthesised)",
        description="Hilly cross-country loop with steep natural grades and tight turns, used "
        "to stress engines, drivetrains and suspensions of heavy military vehicles.",
        source="Aberdeen Test Center, Churchville Test Area: '7% to 29% grades', '3-mile and "
        "4-mile winding closed loop courses', 'mud, dust, and gravel surfaces' (ATC facilities "
        "guide); docs/COURSES.md.",
        notes=_notes(
            *_COMMON_NOTES,
            _ELEVATION_NOTE,
            "Length: assumed to be the 3-mile (4.8 km) winding loop.",
            f"Loop: random 30-gon with 7 lobe harmonics (seed {seed}, attempt {attempt}); turns "
            "over 50 deg get 10-15 m radii (tight turns), 25-50 deg 25-60 m, others 60-200 m.",
            "Grades up to about 30% (ASSUMPTION, after the 29% maximum of the test area); "
            "profile designed to 29%, long grades from a tanh-saturated signal, reduced to "
            "about 8% (9% at most) from ~20 m before to ~20 m after turns tighter than 30 m "
            "(switchbacks are flattened, as on built hill roads).",
            "Roughness class C ('controlled course roughness', graded trail).",
            "Soils: firm soil and gravel: 'gravel', 'lean-clay', 'heavy-clay' in 250-700 m "
            "segments.",
            "Cruise 4 m/s (assumed); slower in the tight turns.",
        ),
        closed=True,
        points=pts,
        default_speed=4.0,
        profile=profile,
        iso_class="C",
        roughness_seed=seed,
        soils=soils,
        max_grade=0.30,
    )
    return finish_design(d)


# Munson sections (arc length from the start, m). The oval: south straight 0-300, east end
# 300-477, north straight 477-1077, west end 1077-1254, south straight 1254-1554.
MUNSON_BELGIAN = (20.0, 170.0)


MUNSON_BUMPS = (200.0, 273.0)


MUNSON_WASHBOARD_2IN = (500.0, 600.0)


MUNSON_WASHBOARD_6IN = (640.0, 700.0)


MUNSON_GRAVEL = (740.0, 1040.0)


def _munson_sections(seed: int) -> list[dict]:
    """Munson's ride and durability sections: Belgian block, two washboards and seven bumps."""
    feats: list[dict] = [
        {
            "kind": "belgian_block",
            "at_m": MUNSON_BELGIAN[0],
            "length_m": MUNSON_BELGIAN[1] - MUNSON_BELGIAN[0],
            "amplitude_m": 0.025,
            "block_size_m": 0.5,
            "joint_depth_m": 0.01,
            "seed": seed,
            "width_m": 6.0,
        },
        {
            "kind": "washboard",
            "at_m": MUNSON_WASHBOARD_2IN[0],
            "length_m": MUNSON_WASHBOARD_2IN[1] - MUNSON_WASHBOARD_2IN[0],
            "amplitude_m": 0.025,
            "wavelength_m": 1.2,
            "width_m": 6.0,
        },
        {
            "kind": "washboard",
            "at_m": MUNSON_WASHBOARD_6IN[0],
            "length_m": MUNSON_WASHBOARD_6IN[1] - MUNSON_WASHBOARD_6IN[0],
            "amplitude_m": 0.075,
            "wavelength_m": 2.4,
            "width_m": 6.0,
        },
    ]
    for k in range(7):
        feats.append(
            {
                "kind": "bump",
                "at_m": MUNSON_BUMPS[0] + 12.0 * k,
                "length_m": 1.0,
                "height_m": 0.075,
                "width_m": 6.0,
            }
        )
    return feats


def _check_on_straights(pts: np.ndarray) -> None:
    """Every Munson section lies on a straight of the loop ``pts`` (5 m margin)."""
    s, _ = arc_lengths(pts, True)
    kappa = np.abs(curvature(pts, True))
    sections = (MUNSON_BELGIAN, MUNSON_BUMPS, MUNSON_WASHBOARD_2IN, MUNSON_WASHBOARD_6IN)
    for a, b in (*sections, MUNSON_GRAVEL):
        if kappa[(s >= a - 5.0) & (s <= b + 5.0)].max() > STRAIGHT_KAPPA:
            raise AssertionError(f"Munson section {a}-{b} m is not on a straight")


def munson(seed: int = 1501) -> Design:
    """Munson: a paved loop with standard ride and durability sections (assumed layout)."""
    v = np.array([(-350.0, 0.0), (350.0, 0.0), (350.0, 120.0), (-350.0, 120.0)])
    pts, _ = build_loop(v, fit_radii(v, [50.0] * 4, True), None)
    feats = _munson_sections(seed)
    _check_on_straights(pts)
    soils = [
        {"from_m": 0.0, "soil": "asphalt"},
        {"from_m": MUNSON_BELGIAN[0], "soil": "belgian-block"},
        {"from_m": MUNSON_BELGIAN[1], "soil": "asphalt"},
        {"from_m": MUNSON_GRAVEL[0], "soil": "gravel"},
        {"from_m": MUNSON_GRAVEL[1], "soil": "asphalt"},
    ]
    caps = [
        (*MUNSON_BELGIAN, 4.0),
        (*MUNSON_BUMPS, 3.0),
        (*MUNSON_WASHBOARD_2IN, 4.0),
        (*MUNSON_WASHBOARD_6IN, 2.5),
        (*MUNSON_GRAVEL, 5.0),
    ]
    d = Design(
        id="munson",
        name="Munson test area (synthesised layout)",
        description="Paved loop with standard ride and durability sections: Belgian block, "
        "discrete bumps, washboard (2 in and 6 in) and a gravel section.",
        source="Aberdeen Test Center Munson Test Area (paved ride and durability courses), as "
        "listed in docs/COURSES.md; section sizes assumed.",
        notes=_notes(
            *_COMMON_NOTES,
            "Layout ASSUMED: a 1.55 km paved oval (two 700 m straights 120 m apart, ends of "
            "two 50 m radius quarter circles and a 20 m straight); the sections are laid on "
            "the straights in this order: Belgian "
            f"block {MUNSON_BELGIAN}, 7 bumps {MUNSON_BUMPS}, 2-in washboard "
            f"{MUNSON_WASHBOARD_2IN}, 6-in washboard {MUNSON_WASHBOARD_6IN}, gravel "
            f"{MUNSON_GRAVEL} (arc length from the start, m); asphalt elsewhere.",
            "Belgian block: setts of 0.5 m (a tire-scale equivalent: the real 0.1-0.2 m setts "
            "are below the 0.2 m grid and enveloped by the 1 m tire), +-2.5 cm, 1 cm joints, "
            "on the 'belgian-block' soil.",
            "Bumps: 7.5 cm (3 in) haversine bumps 1 m long every 12 m across the road.",
            "Washboard: 2 in peak to peak at 1.2 m wavelength (100 m) and 6 in at 2.4 m "
            "(60 m); wavelengths kept >= 6 grid cells.",
            "Flat (no grade); roughness class B (paved).",
            "Cruise 6 m/s (assumed); section speed limits 4 (Belgian block, 2-in washboard), "
            "3 (bumps), 2.5 (6-in washboard) and 5 m/s (gravel).",
        ),
        closed=True,
        points=pts,
        default_speed=6.0,
        iso_class="B",
        roughness_seed=seed,
        features=feats,
        soils=soils,
        max_grade=0.0,
        grid_spacing_m=0.2,
    )
    return finish_design(d, caps)


def flat() -> Design:
    """The calibration course: a 1 km straight on a flat asphalt plane."""
    pts = np.stack([np.arange(0.0, 1000.0 + 1e-9, SPACING_M), np.zeros(501)], axis=1)
    d = Design(
        id="flat",
        name="Flat calibration straight",
        description="A 1 km straight on a flat, hard (asphalt) plane: the calibration course.",
        source="docs/COURSES.md",
        notes=_notes(
            "Flat infinite plane (no grid): no elevation, no roughness, no features.",
            "A 1000 m straight along +x from the origin, waypoints every 2 m; cruise 8 m/s "
            "(assumed).",
        ),
        closed=False,
        points=pts,
        default_speed=8.0,
        soils=[{"from_m": 0.0, "soil": "asphalt"}],
        max_grade=0.0,
    )
    return finish_design(d)
