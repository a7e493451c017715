"""The skid turn says what happened (issue 14): in place on the calibrated vehicle
(``prototype-skid-calibrated``) and at its calibration targets with every wheel down, flagged
when the vehicle orbits (``prototype``, whose Chrono truck curves fall steeply past the peak);
the per-motor torques predicted better than the paper's own model (not yet: 58.8 N m); the
wide-tire camber contact, the force-slip presets and the layout keys it rests on."""

from __future__ import annotations

import math

import numpy as np
import pytest

from skidsteer_env.config import load_vehicle
from skidsteer_env.config.layout import layout_value
from skidsteer_env.errors import ConfigError
from skidsteer_env.scenarios import ScenarioOptions, run_scenario
from skidsteer_env.scenarios.skid_turn import DRIFT_LIMIT_M, spin_quality
from skidsteer_env.validation import skid_turn_validation
from skidsteer_env.vehicle.tire import _wide_contact

PAPER_MODEL_MAE_NM = 47.7  # the paper's own model, per-motor torque (Table 1)
CALIBRATED = "prototype-skid-calibrated"


@pytest.fixture(scope="module")
def validation():
    return skid_turn_validation(CALIBRATED)


def test_calibrated_prototype_spins_in_place(validation):
    assert validation["drift_m"] < DRIFT_LIMIT_M, validation["drift_m"]
    assert not validation["drifted"]
    assert validation["summary"]["in_place_fraction"] == 1.0


def test_calibrated_prototype_meets_its_calibration_targets_on_all_wheels(validation):
    """What the fit was asked for: yaw within 5% of 360 deg, roll within 1 deg of 14.5, the
    side-mean torques within 10 N m (one sigma) of 157/165, every wheel on the ground."""
    assert validation["yaw_total_deg"] == pytest.approx(-360.0, rel=0.05)
    assert validation["max_roll_deg"] == pytest.approx(14.5, abs=1.0)
    sides = {r["quantity"]: r for r in validation["table"] if "side mean torque" in r["quantity"]}
    for row in sides.values():
        assert row["ours"] == pytest.approx(row["measured"], abs=10.0), row
    assert not validation["summary"]["wheels_lifted"]
    assert min(validation["summary"]["min_wheel_load_n"].values()) > 1000.0


def test_validation_marks_targets_and_predictions(validation):
    assert validation["paper_model_torque_mae_nm"] == PAPER_MODEL_MAE_NM
    roles = {row["quantity"]: row["role"] for row in validation["table"]}
    assert roles["LM motor torque"] == "prediction"
    assert roles["yaw total"] == roles["max roll"] == "calibration target"
    assert [m["motor"] for m in validation["motors"]] == ["LF", "LM", "LR", "RF", "RM", "RR"]
    keys = {"id", "name", "unit", "paper", "threshold", "ours", "passed"}
    assert {c["name"] for c in validation["checks"]} and all(
        set(c) - {"why"} == keys for c in validation["checks"]
    )
    assert all(c["passed"] is False for c in validation["checks"] if "why" in c)
    assert all("why" in c for c in validation["checks"] if not c["passed"])


@pytest.mark.xfail(
    strict=True,
    reason="issue 14 goal not met: 58.8 N m predicted on prototype-skid-calibrated; the "
    "calibration targets leave the split open (38-82 N m over the sets they cannot tell apart, "
    "assets/validation/skid_calibration.json)",
)
def test_predicted_per_motor_torques_beat_the_papers_model(validation):
    assert validation["torque_mae_predicted_nm"] < PAPER_MODEL_MAE_NM


def test_summary_flags_a_vehicle_that_orbits():
    # prototype.yaml: the Chrono truck curves fall steeply past the peak, the spin leaves its
    # spot after a second or two and orbits (issue 14)
    s = run_scenario("skid-turn", ScenarioOptions(vehicle="prototype")).summary
    assert s["drifted"] and s["drift_m"] > DRIFT_LIMIT_M
    assert s["in_place_until_s"] < s["duration_s"]
    assert s["means_over"] == "in-place phase (drifted)"


def test_spin_quality_of_a_circle_about_an_offset_point():
    t = np.linspace(0.0, 10.0, 1001)
    rate, r = -1.0, 0.25  # rad/s; the body turns about a point 0.25 m to its left
    yaw = rate * t
    # the reference point circles the fixed point (0, r): X = P - R(yaw) (0, r)
    x, y = r * np.sin(yaw), r - r * np.cos(yaw)
    sig = {
        "time_s": t,
        "x_m": x,
        "y_m": y,
        "vx_m_s": np.full_like(t, rate * r),  # v = omega x (-r_icr), body frame
        "vy_m_s": np.zeros_like(t),
        "yaw_rate_rad_s": np.full_like(t, rate),
    }
    q = spin_quality(sig, 1.0)
    assert q["drift_m"] == pytest.approx(2 * r, rel=1e-3)
    assert q["drifted"] is (2 * r > DRIFT_LIMIT_M)
    assert q["centre_of_rotation_offset_m"] == pytest.approx(r, rel=1e-6)


def test_wide_tire_camber_contact():
    w = 0.35
    # no camber: the disc's penetration
    assert _wide_contact(0.02, 0.0, w) == (0.02, 0.0, pytest.approx(0.0004))
    # whole width down: mean penetration unchanged, centroid shift w^2 sin(g) / (12 dz)
    g = math.radians(3.0)
    t = 0.5 * w * math.sin(g)
    dz, offset, _ = _wide_contact(0.02, t, w)
    assert dz == 0.02 and offset == pytest.approx(w * w * math.sin(g) / (12 * 0.02))
    # 15 deg: the lower edge reaches 4.5 cm further than the centre plane
    t15 = 0.5 * w * math.sin(math.radians(15.0))
    assert t15 == pytest.approx(0.045, abs=1e-3)
    dz, offset, _ = _wide_contact(-0.02, t15, w)  # centre plane clear of the ground
    assert dz == pytest.approx((t15 - 0.02) ** 2 / (4 * t15)) and dz > 0
    assert 0.5 * w / 3 < offset <= 0.5 * w
    assert _wide_contact(-0.05, t15, w) == (0.0, 0.0, 0.0)


def test_force_slip_presets_and_layout_keys():
    v = load_vehicle("prototype", {"tire.force_slip.preset": "chrono-truck80"})
    assert v.tire.force_slip.longitudinal.nominal.sliding == pytest.approx(0.462)
    with pytest.raises(ConfigError, match="chrono-truck80"):
        load_vehicle("prototype", {"tire.force_slip.preset": "nope"})
    moved = load_vehicle("prototype", ["layout.wheelbase=3.9", "layout.track=1.9"])
    data = moved.model_dump()
    assert layout_value(data, "wheelbase") == pytest.approx(3.9)
    assert layout_value(data, "track") == pytest.approx(1.9)
    with pytest.raises(ConfigError, match="layout"):
        load_vehicle("prototype", {"layout.height": 1.0})
