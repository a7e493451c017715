"""The navigator on the military courses, the lane change, and the ``run``/``courses`` commands."""

from __future__ import annotations

import json

import pytest

from skidsteer_env.cli import main
from skidsteer_env.cli.summary import run_lines
from skidsteer_env.courses import COURSE_IDS
from skidsteer_env.scenarios import ScenarioOptions, run_scenario
from skidsteer_env.scenarios.course_run import run_course

RUN_KEYS = (
    "course", "completed", "reason", "time_s", "distance_m", "cross_track_rms_m",
    "cross_track_max_m", "heading_error_rms_deg", "mean_speed_m_s", "source_energy_kwh", "fuel_l",
    "soc_end", "max_roll_deg", "max_pitch_deg", "peak_power_kw",
)  # fmt: skip


@pytest.mark.slow("a stretch of every course, each built and driven")
@pytest.mark.parametrize("course", COURSE_IDS)
def test_navigator_completes_a_stretch_of_every_course(course):
    """A representative stretch (the first 150 m: hills on churchville-b, Belgian block on
    munson, soft soil on perryman-3) at the course's default speed; whole courses are for the
    benchmark."""
    s = run_course(course, ScenarioOptions(), max_distance=150.0).summary
    assert s["completed"], s["reason"]
    assert s["course"] == course
    assert s["distance_m"] >= 149.0
    assert s["cross_track_max_m"] < 1.0
    assert s["max_roll_deg"] < 15.0
    assert abs(s["energy"]["balance_error_pct"]) < 0.5
    for key in RUN_KEYS:
        assert key in s


def test_cross_track_error_on_flat_is_small():
    s = run_course("flat", ScenarioOptions(), max_distance=300.0).summary
    assert s["completed"]
    assert s["cross_track_rms_m"] < 0.05  # measured ~0.001 m on the straight
    assert s["mean_speed_m_s"] == pytest.approx(8.0, rel=0.15)  # from rest, so a bit below
    lines = run_lines(s)  # the console leads with the tracking error, in m, rounded
    assert lines[0].split()[:2] == ["cross-track", "error"]
    assert f"RMS {s['cross_track_rms_m']:.3f} m" in lines[0]
    speed = next(line for line in lines if line.split()[0] == "speed")
    assert "target 8.00 m/s" in speed and f"mean {s['mean_speed_m_s']:.2f} m/s" in speed
    assert not any("duration" in line for line in lines)


def test_lane_change_shifts_one_lane_and_keeps_roll_in_bounds():
    s = run_scenario("lane-change").summary
    assert s["completed"]
    assert s["lateral_shift_m"] == pytest.approx(2.0, abs=0.3)
    # the peak offset is reached on the way to the final one; the overshoot is its excess
    assert s["peak_lateral_offset_m"] >= s["lateral_shift_m"] - 0.05
    assert s["overshoot_m"] == pytest.approx(max(0.0, s["peak_lateral_offset_m"] - 2.0))
    assert s["max_roll_deg"] < 8.25  # the paper's bound
    assert s["mean_speed_m_s"] == pytest.approx(25.0, rel=0.1)  # speed held through the S
    assert s["peak_power_kw"] > 100.0  # the initial acceleration draws hard on the bus
    assert s["engine_power_kw_maneuver"] is not None


@pytest.mark.slow("a course run through the command line")
def test_run_command_writes_its_files(tmp_path):
    out = tmp_path / "pa"
    code = main(["run", "--course", "perryman-a", "--speed", "6", "--max-distance", "60",
                 "--out", str(out)])  # fmt: skip
    assert code == 0
    s = json.loads((out / "summary.json").read_text())
    assert s["course"] == "perryman-a" and s["completed"]
    assert 59.0 <= s["distance_m"] <= 62.0  # stopped at --max-distance
    assert (out / "map.png").exists() and (out / "run.png").exists()
    assert (out / "signals.csv").read_text().splitlines()[0].startswith("time_s,")


def test_run_command_refuses_bad_input(tmp_path, capsys):
    assert main(["run", "--course", "no-such-course", "--out", str(tmp_path / "a")]) == 2
    assert main(["run", "--course", "flat", "--speed", "-3", "--out", str(tmp_path / "b")]) == 2
    err = capsys.readouterr().err
    assert "no-such-course" in err and "speed" in err
    assert not (tmp_path / "a").exists() and not (tmp_path / "b").exists()


def test_courses_command_lists_the_library(capsys):
    assert main(["courses", "--json"]) == 0
    courses = json.loads(capsys.readouterr().out)
    assert [c["id"] for c in courses] == list(COURSE_IDS)
    for c in courses:
        assert c["length_m"] > 500 and c["default_speed_m_s"] > 0 and c["soils"]
