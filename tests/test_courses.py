"""Courses: the built-in library loads and keeps its stated limits, user files are validated,
the generator reproduces the stored files, procedural courses are deterministic and graded."""

from __future__ import annotations

import math

import numpy as np
import pytest
import yaml

from skidsteer_env.config.course import library_soil_names
from skidsteer_env.courses import COURSE_IDS, list_courses, load_course, random_course
from skidsteer_env.courses.library import course_file
from skidsteer_env.courses.synthesis.writer import BUILDERS, course_data
from skidsteer_env.errors import ConfigError
from skidsteer_env.terrain.heightmap import HeightMapSurface
from skidsteer_env.terrain.soils import load_soils
from skidsteer_env.terrain.surface import PlaneSurface

# Lengths (m) as COURSES.md describes them (or as assumed and stated in the course notes).
LENGTHS = {
    "perryman-a": (4500.0, 5200.0),  # about 3 mi
    "churchville-b": (4500.0, 5200.0),  # assumed the 3-mile loop of the test area
    "perryman-1-outer": (2500.0, 5000.0),
    "perryman-3": (2000.0, 4000.0),
    "munson": (1000.0, 2500.0),
    "combination": (3000.0, 6000.0),
    "flat": (950.0, 1050.0),
}
COARSE_M = 2.0  # grid spacing for the grade checks (grades are a long-wave property)


@pytest.fixture(scope="module")
def courses():
    return {cid: load_course(cid, grid_spacing_m=COARSE_M) for cid in COURSE_IDS}


def _along(course, step=1.0):
    s = np.arange(0.0, course.length_m, step)
    return s, course.points_at(s)


def test_every_builtin_course_loads_and_validates(courses):
    assert set(courses) == set(COURSE_IDS) == set(BUILDERS)
    for cid, course in courses.items():
        assert course.id == cid
        assert course.config.notes.strip(), f"{cid}: assumptions must be documented"
        assert course.path.points.shape[0] >= 2
        assert 0.0 < course.default_speed <= 25.0
        assert course_file(cid).stat().st_size < 400_000


@pytest.mark.parametrize("cid", COURSE_IDS)
def test_lengths_as_described(courses, cid):
    lo, hi = LENGTHS[cid]
    assert lo <= courses[cid].length_m <= hi


@pytest.mark.filterwarnings("ignore::UserWarning")  # coarse grid: fine features are aliased
@pytest.mark.parametrize("cid", COURSE_IDS)
def test_grades_within_the_stated_limit(courses, cid):
    course = courses[cid]
    limit = course.config.max_grade
    assert limit is not None
    s, xy = _along(course)
    # the elevation layer of the terrain along the path, 1 m differences
    bare = course.surface(roughness=False, features=False)
    h = bare.height(xy[:, 0], xy[:, 1])
    grade = np.abs(np.diff(h))
    assert grade.max() <= limit + 0.002
    # the full terrain (roughness and features): grade over a 20 m baseline
    full = course.terrain.surface.height(xy[:, 0], xy[:, 1])
    mean = np.convolve(full, np.ones(20) / 20.0, mode="valid")
    assert np.abs(mean[20:] - mean[:-20]).max() / 20.0 <= limit + 0.005
    if cid == "churchville-b":
        assert grade.max() > 0.25  # the hills are there
    if cid == "perryman-a":
        assert grade.max() > 0.02


@pytest.mark.parametrize("cid", COURSE_IDS)
def test_turn_radius_is_drivable(courses, cid):
    course = courses[cid]
    kappa = np.abs(course.path.curvature()).max()
    radius = math.inf if kappa == 0.0 else 1.0 / kappa
    assert radius >= 8.0
    if course.config.min_turn_radius_m is not None:
        assert radius >= course.config.min_turn_radius_m - 0.05
    if cid in ("churchville-b", "combination"):
        assert radius <= 15.0  # tight turns
    if cid == "perryman-1-outer":
        assert radius >= 50.0  # mild curves only


def test_soils_named_exist_in_the_library(courses):
    library = set(load_soils())
    for course in courses.values():
        assert course.soils and set(course.soils) <= library
        assert set(course.soil_map.soil_names) <= library
    assert {"gravel"} <= set(courses["perryman-a"].soils)
    assert set(courses["perryman-1-outer"].soils) <= {"sandy-loam", "clay"}
    assert courses["flat"].soils == ["asphalt"]


@pytest.mark.parametrize("cid", COURSE_IDS)
def test_generator_reproduces_the_stored_file(cid):
    stored = yaml.load(course_file(cid).read_text(), Loader=yaml.CSafeLoader)
    fresh = course_data(cid)
    assert fresh["waypoints"] == stored["waypoints"]
    assert fresh == stored


def test_flat_course_is_flat(courses):
    course = load_course("flat")
    assert isinstance(course.terrain.surface, PlaneSurface)
    s, xy = _along(course, 5.0)
    h, n = course.terrain.surface.height_and_normal(xy[:, 0], xy[:, 1])
    assert np.all(h == 0.0)
    assert np.allclose(n, [0.0, 0.0, 1.0])
    assert course.start_pose() == (0.0, 0.0, 0.0)


@pytest.mark.filterwarnings("ignore::UserWarning")  # 2 m grid: potholes and ruts are aliased
def test_terrain_is_lazy_cached_and_covers_the_corridor():
    course = load_course("perryman-1-outer", grid_spacing_m=2.0)
    assert "terrain" not in course.__dict__
    terrain = course.terrain
    assert course.terrain is terrain
    surf = terrain.surface
    assert isinstance(surf, HeightMapSurface)
    x0, x1, y0, y1 = surf.extent
    pts, margin = course.path.points, course.config.corridor_half_width_m - 1e-6
    assert x0 <= pts[:, 0].min() - margin and pts[:, 0].max() + margin <= x1
    assert y0 <= pts[:, 1].min() - margin and pts[:, 1].max() + margin <= y1
    # soils follow the segments along the path
    first = course.config.soils[0].soil
    w = terrain.soil_map.soil_weights(*course.points_at(np.array([5.0])).T)
    assert terrain.soil_names[int(np.argmax(w[0]))] == first


def test_list_courses():
    rows = list_courses()
    assert [r["id"] for r in rows] == list(COURSE_IDS)
    for r in rows:
        assert {"id", "length_m", "default_speed_m_s", "soils"} <= set(r)
        assert r["length_m"] > 0 and r["soils"]


# ---------------------------------------------------------------------------- user files
def _user_course() -> dict:
    s = np.linspace(0.0, math.pi / 2.0, 40)
    arc = [[200.0 + 50.0 * math.sin(a), 50.0 - 50.0 * math.cos(a)] for a in s[1:]]
    waypoints = [[float(x), 0.0] for x in np.arange(0.0, 200.0, 2.0)] + arc
    return {
        "id": "my-course",
        "name": "User course",
        "closed": False,
        "waypoints": waypoints,
        "default_speed_m_s": 5.0,
        "elevation": {
            "type": "profile",
            "distance_m": [0.0, 100.0, 300.0],
            "height_m": [0.0, 2.0, 2.0],
        },
        "roughness": {"iso_class": None, "seed": 3},
        "features": [{"kind": "bump", "at_m": 50.0, "length_m": 2.0, "height_m": 0.1}],
        "soils": [{"from_m": 0.0, "soil": "asphalt"}, {"from_m": 150.0, "soil": "gravel"}],
        "corridor_half_width_m": 10.0,
    }


def _write(tmp_path, data, name="course.yaml"):
    path = tmp_path / name
    path.write_text(yaml.safe_dump(data))
    return path


def test_valid_user_course_loads(tmp_path):
    path = _write(tmp_path, _user_course())
    course = load_course(path)
    assert course.length_m == pytest.approx(200.0 + 50.0 * math.pi / 2.0, rel=1e-3)
    assert course.soils == ["asphalt", "gravel"]
    assert course.start_pose() == (0.0, 0.0, 0.0)
    x = np.array([51.0, 80.0, 100.0, 150.0])
    dz = course.terrain.surface.height(x, np.zeros(4)) - course.elevation_at(x)
    assert dz[0] == pytest.approx(0.1, abs=0.005)  # the bump crest, on top of the profile
    assert np.abs(dz[1:]).max() < 0.005
    assert course.elevation_at(np.array([0.0, 100.0, 250.0])) == pytest.approx([0, 2, 2])
    w = course.terrain.soil_map.soil_weights(np.array([10.0, 190.0]), np.zeros(2))
    assert np.argmax(w[0]) == course.terrain.soil_names.index("asphalt")
    assert np.argmax(w[1]) == course.terrain.soil_names.index("gravel")


def test_user_course_with_a_grid_file(tmp_path):
    data = _user_course()
    data["elevation"] = {"type": "grid", "file": "hill.npz"}
    xs, ys = np.arange(-20.0, 280.0, 1.0), np.arange(-20.0, 80.0, 1.0)
    heights = 0.01 * xs[None, :] + 0.0 * ys[:, None]
    np.savez(tmp_path / "hill.npz", x0=xs[0], y0=ys[0], dx=1.0, dy=1.0, heights=heights)
    course = load_course(_write(tmp_path, data))
    h = course.surface(features=False).height(np.array([100.0]), np.array([0.0]))
    assert h[0] == pytest.approx(1.0, abs=1e-9)
    assert course.elevation_at(np.array([100.0]))[0] == pytest.approx(1.0, abs=1e-9)


BROKEN = [
    ("missing waypoints", {"waypoints": None}, "waypoints", "required key is missing"),
    ("unknown key", {"colour": "red"}, "colour", "unknown key"),
    ("wrong type", {"default_speed_m_s": "fast"}, "default_speed_m_s", "valid number"),
    ("too fast", {"default_speed_m_s": 30.0}, "default_speed_m_s", "less than or equal to 25"),
    ("duplicate waypoint", {"waypoints": [[0, 0], [0, 0], [5, 0]]}, "waypoints.1", "repeats"),
    (
        "non-increasing profile",
        {"elevation": {"type": "profile", "distance_m": [0, 50, 40], "height_m": [0, 1, 2]}},
        "elevation.distance_m.2",
        "not increasing",
    ),
    (
        "profile length mismatch",
        {"elevation": {"type": "profile", "distance_m": [0, 50], "height_m": [0]}},
        "elevation.height_m",
        "1 heights for 2 distances",
    ),
    ("grid without file", {"elevation": {"type": "grid"}}, "elevation.file", "required"),
    (
        "unknown soil",
        {"soils": [{"from_m": 0, "soil": "moon-dust"}]},
        "soils.0.soil",
        "not in the soil library",
    ),
    (
        "first soil not at 0",
        {"soils": [{"from_m": 5, "soil": "asphalt"}]},
        "soils.0.from_m",
        "the path start",
    ),
    (
        "speed profile length",
        {"speed_profile": [5.0, 5.0]},
        "speed_profile",
        "2 speeds for 139 waypoints",
    ),
    (
        "iso class",
        {"roughness": {"iso_class": "Z", "seed": 1}},
        "roughness.iso_class",
        "not one of A, B",
    ),
    (
        "feature key missing",
        {"features": [{"kind": "pothole", "at_m": 10, "length_m": 1}]},
        "features.0.depth_m",
        "required for a pothole",
    ),
    (
        "feature key of another kind",
        {
            "features": [
                {"kind": "bump", "at_m": 10, "length_m": 1, "height_m": 0.1, "wavelength_m": 2.0}
            ]
        },
        "features.0.wavelength_m",
        "not used by a bump",
    ),
    (
        "feature past the end",
        {"features": [{"kind": "bump", "at_m": 500, "length_m": 1, "height_m": 0.1}]},
        "features.0.at_m",
        "runs past the path end",
    ),
    (
        "unknown feature kind",
        {"features": [{"kind": "crater", "at_m": 1, "length_m": 1}]},
        "features.0.kind",
        "pothole",
    ),
]


@pytest.mark.parametrize(("label", "change", "key", "fragment"), BROKEN, ids=[b[0] for b in BROKEN])
def test_broken_user_course_is_refused_naming_the_key(tmp_path, label, change, key, fragment):
    data = _user_course()
    for k, v in change.items():
        if v is None:
            del data[k]
        else:
            data[k] = v
    path = _write(tmp_path, data)
    with pytest.raises(ConfigError) as err:
        load_course(path)
    text = str(err.value)
    assert text.startswith(f"{path}: {key}: "), text
    assert fragment in text, text


def test_closed_course_must_return_to_its_start_height(tmp_path):
    data = _user_course()
    data["closed"] = True
    path = _write(tmp_path, data)
    with pytest.raises(ConfigError, match="elevation.height_m: closed course ends"):
        load_course(path)


def test_grid_file_must_exist(tmp_path):
    data = _user_course()
    data["elevation"] = {"type": "grid", "file": "absent.npz"}
    with pytest.raises(ConfigError, match="elevation.file: .*absent.npz not found"):
        load_course(_write(tmp_path, data))


def test_unknown_course_id_is_refused():
    with pytest.raises(ConfigError, match="no such course"):
        load_course("perryman-9")


# ---------------------------------------------------------------------------- procedural
def _max_grade(course) -> float:
    s = np.arange(0.0, course.length_m, 1.0)
    return float(np.abs(np.diff(course.elevation_at(s))).max())


def test_procedural_is_deterministic_per_seed():
    a, b = random_course(7, 0.6), random_course(7, 0.6)
    assert a.config == b.config
    xy = a.path.points[::25]
    ha = a.terrain.surface.height(xy[:, 0], xy[:, 1])
    hb = b.terrain.surface.height(xy[:, 0], xy[:, 1])
    assert np.array_equal(ha, hb)
    c = random_course(8, 0.6)
    assert c.path.points.shape != a.path.points.shape or not np.allclose(
        c.path.points, a.path.points
    )


def test_procedural_courses_are_drivable_and_valid():
    library = set(library_soil_names())
    for seed in range(6):
        for d in (0.0, 0.5, 1.0):
            course = random_course(seed, d)
            assert course.length_m == pytest.approx(300.0, abs=1.0)
            assert 1.0 / np.abs(course.path.curvature()).max() >= 8.0
            assert set(course.soils) <= library
            assert _max_grade(course) <= course.config.max_grade + 1e-3


def test_harder_procedural_courses_are_rougher_steeper_and_tighter():
    easy = [random_course(seed, 0.1) for seed in range(5)]
    hard = [random_course(seed, 0.9) for seed in range(5)]
    classes = "ABCDEFGH"

    def mean(values):
        return float(np.mean(list(values)))

    assert mean(classes.index(c.config.roughness.iso_class) for c in hard) > mean(
        classes.index(c.config.roughness.iso_class) for c in easy
    )
    assert mean(_max_grade(c) for c in hard) > 2.0 * mean(_max_grade(c) for c in easy)
    assert mean(np.abs(c.path.curvature()).max() for c in hard) > mean(
        np.abs(c.path.curvature()).max() for c in easy
    )
    hard_soils = {s for c in hard for s in c.soils}
    easy_soils = {s for c in easy for s in c.soils}
    assert easy_soils <= {"asphalt", "concrete", "gravel", "lean-clay", "heavy-clay"}
    assert hard_soils & {"sandy-loam", "clay", "dry-sand", "lete-sand"}
    assert sum(len(c.config.features) for c in hard) > sum(len(c.config.features) for c in easy)


def test_built_terrain_is_kept_on_disk_keyed_by_the_file_content(tmp_path, monkeypatch):
    """A course read from a file is built once: a later load reads its height grid back bit for
    bit; a changed file (or code) is a new entry, never the stale grid; an unreadable entry is
    rebuilt; SKIDSTEER_CACHE_DIR=off builds every time."""
    from skidsteer_env.courses import course as course_module

    monkeypatch.setenv("SKIDSTEER_CACHE_DIR", str(tmp_path / "cache"))
    data = _user_course() | {"roughness": {"iso_class": "C", "seed": 4}}
    path = _write(tmp_path, data)
    built = load_course(path).terrain.surface.heights
    entries = list((tmp_path / "cache").glob("terrain-*.npz"))
    assert len(entries) == 1

    def no_build(*args, **kwargs):
        raise AssertionError("built again instead of read from the cache")

    with monkeypatch.context() as m:
        m.setattr(course_module.Course, "_roughness_grid", no_build)
        np.testing.assert_array_equal(load_course(path).terrain.surface.heights, built)
    _write(tmp_path, data | {"roughness": {"iso_class": "C", "seed": 5}})  # same name, new content
    assert not np.array_equal(load_course(path).terrain.surface.heights, built)
    assert len(list((tmp_path / "cache").glob("terrain-*.npz"))) == 2
    _write(tmp_path, data)
    entries[0].write_bytes(b"not an npz")  # e.g. a disk that filled up under another tool
    np.testing.assert_array_equal(load_course(path).terrain.surface.heights, built)
    assert not list((tmp_path / "cache").glob(".terrain-*"))  # no temporary file left
    monkeypatch.setenv("SKIDSTEER_CACHE_DIR", "off")
    with monkeypatch.context() as m:
        m.setattr(course_module.Course, "_roughness_grid", no_build)
        with pytest.raises(AssertionError, match="built again"):
            load_course(path).terrain  # noqa: B018


def test_procedural_id_loads_the_course_it_names():
    from skidsteer_env.courses.procedural import parse_procedural_id, procedural_id

    cid = procedural_id(2**32 + 3, 0.4, 350.0)
    assert parse_procedural_id(cid) == (2**32 + 3, 0.4, 350.0)
    by_id, direct = load_course(cid), random_course(2**32 + 3, 0.4, 350.0)
    assert by_id.length_m == pytest.approx(direct.length_m, abs=1e-9)
    assert np.array_equal(by_id.path.points, direct.path.points)


@pytest.mark.parametrize(
    "cid, key",
    [("procedural:1", "course"), ("procedural:a:0.5", "course"), ("procedural:1:1.5", "difficulty"),
     ("procedural:1:0.5:10", "length_m"), ("procedural:-3:0.5", "seed")],
)  # fmt: skip
def test_bad_procedural_id_is_refused_naming_the_part(cid, key):
    with pytest.raises(ConfigError) as err:
        load_course(cid)
    assert err.value.key == key and cid in str(err.value)


def test_held_out_and_validation_seeds_are_never_training_seeds():
    from skidsteer_env.courses import procedural as p

    assert p.TRAINING_SEED_END <= p.HELDOUT_SEED_BASE < p.VALIDATION_SEED_BASE
