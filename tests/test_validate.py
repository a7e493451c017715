"""``skidsteer validate``: the paper's figures beside ours in one report, with the fields the
README's validation section and other tools read; a test in itself (exit 1 on a miss, every miss
with its reason); a bad vehicle key stops before any run."""

from __future__ import annotations

import contextlib
import io
import json
import math

import pytest

from skidsteer_env.cli import main
from skidsteer_env.validation.checks import NO_REASON, Reason, check, explain
from skidsteer_env.validation.lane_change import PAPER
from skidsteer_env.validation.report import CALIBRATED_VEHICLE, console, exit_code


@pytest.fixture(scope="module")
def report(tmp_path_factory):
    out = tmp_path_factory.mktemp("validate")
    printed = io.StringIO()
    with contextlib.redirect_stdout(printed):
        code = main(["validate", "--out", str(out)])
    return out, json.loads((out / "report.json").read_text()), code, printed.getvalue()


def test_the_report_holds_every_paper_figure_and_its_check(report):
    out, rep, _, _ = report
    skid, lane = rep["skid_turn"], rep["lane_change"]
    for key in ("yaw_total_deg", "max_roll_deg", "drift_m", "torque_mae_predicted_nm"):
        assert math.isfinite(skid[key]), key
    for key in ("max_roll_deg", "lateral_shift_m", "peak_bus_power_kw", "engine_power_in_s_kw",
                "generator_power_in_s_kw", "peak_lateral_offset_m", "overshoot_m"):  # fmt: skip
        assert math.isfinite(lane[key]), key
    keys = {"id", "name", "unit", "paper", "threshold", "ours", "passed"}
    assert all(set(c) >= keys for c in rep["checks"])
    names = " ".join(c["name"] for c in rep["checks"])
    for words in ("per-motor", "roll", "yaw", "lateral shift", "engine", "generator"):
        assert words in names
    assert (out / "report.md").read_text().count("|") > 20
    assert (out / "lane_change_power.png").stat().st_size > 10_000


def test_the_default_vehicle_misses_and_says_why_and_where_the_calibrated_one_is(report):
    out, rep, code, printed = report
    missed = [c for c in rep["checks"] if not c["passed"]]
    assert missed and code == 1  # the 25 m/s design misses the measured skid turn
    for c in missed:  # every miss of the shipped default is one docs/VALIDATION.md explains
        assert c["why"] and c["why"] != NO_REASON, c["id"]
        assert c["why"][:40] in " ".join(printed.split()), c["id"]
    assert "vehicle prototype:" in printed and CALIBRATED_VEHICLE in printed
    assert (
        "pass if"
        in printed.splitlines()[
            next(
                i
                for i, line in enumerate(printed.splitlines())
                if line.strip().startswith("result")
            )
        ]
    )
    assert CALIBRATED_VEHICLE in (out / "report.md").read_text()


def test_the_lane_change_shifts_the_commanded_lane_and_its_checks_follow_the_paper(report):
    _, rep, _, _ = report
    lane = rep["lane_change"]
    assert lane["lateral_shift_m"] == pytest.approx(PAPER["lateral_shift_m"], abs=0.5)
    assert 0.0 < lane["max_roll_deg"] < 15.0  # a 2 m S at 25 m/s rolls, but does not roll over
    # the peak is reached on the way: at least the final shift, the overshoot its excess
    assert lane["peak_lateral_offset_m"] >= lane["lateral_shift_m"] - 0.05
    assert lane["overshoot_m"] == pytest.approx(
        max(0.0, lane["peak_lateral_offset_m"] - PAPER["lateral_shift_m"])
    )
    roll = next(c for c in rep["checks"] if c["id"] == "lane_change.max_roll")
    assert roll["passed"] == (lane["max_roll_deg"] < PAPER["max_roll_deg"])
    engine = next(c for c in rep["checks"] if c["id"] == "lane_change.engine_in_s")
    assert engine["passed"] == (lane["engine_power_in_s_kw"] < PAPER["engine_power_in_s_kw"])


def _report(passed: tuple[bool, ...]) -> dict:
    checks = [check(f"t.c{i}", f"check {i}", "m", "2 (paper)", "1.8 to 2.2", 2.5, p)
              for i, p in enumerate(passed)]  # fmt: skip
    explain(checks, {"t.c0": (Reason("ours is {ours:.1f} m", lambda c: c["ours"] > 2.2),)}, {})
    return {"vehicle": "v", "vehicle_note": "a test vehicle", "checks": checks}


def test_exit_code_and_reasons_follow_the_checks():
    assert exit_code(_report((True, True))) == 0
    rep = _report((False, False, True))
    assert exit_code(rep) == 1
    assert rep["checks"][0]["why"] == "ours is 2.5 m"  # the table's reason, formatted
    assert rep["checks"][1]["why"] == NO_REASON  # no reason known: said so, not left out
    assert "why" not in rep["checks"][2]
    text = console(rep, "out")
    header = next(line for line in text.splitlines() if line.strip().startswith("result"))
    assert header.split()[:6] == ["result", "check", "unit", "paper", "pass", "if"]
    assert "2 (paper)" in text and "1.8 to 2.2" in text and "1 of 3 paper figures met" in text


def test_a_bad_vehicle_key_stops_before_any_run(tmp_path, capsys):
    code = main(["validate", "--set", "chassis.nosuch=1", "--out", str(tmp_path / "v")])
    assert code == 2 and "nosuch" in capsys.readouterr().err
    assert not (tmp_path / "v").exists()
