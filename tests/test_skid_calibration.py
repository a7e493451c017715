"""The skid-turn calibration (issue 14): its parameters set what they name (the static load split
the preloads give, the layout, the friction level), its objective counts the calibration
targets only and penalises a turn that leaves its spot or lifts a wheel, its spread keeps only
the sets the targets do not tell apart, and the shipped fit is the calibrated vehicle."""

from __future__ import annotations

import numpy as np
import pytest

from skidsteer_env.config import load_vehicle, with_overrides
from skidsteer_env.config.layout import layout_value
from skidsteer_env.scenarios.base import ScenarioOptions, make_simulator
from skidsteer_env.validation import skid_calibration as cal
from skidsteer_env.vehicle.drive import DriveCommand
from skidsteer_env.wheels import WHEELS

CALIBRATED = "prototype-skid-calibrated"


@pytest.fixture(scope="module")
def calibrated():
    return load_vehicle(CALIBRATED)


def _static_wheel_loads(cfg) -> dict[str, float]:
    sim = make_simulator(ScenarioOptions(vehicle=cfg))
    sim.reset()
    sim.settle(3.0)
    sim.start_recording()
    sim.run(0.2, DriveCommand.speeds(0.0, 0.0))
    sig = sim.signals()
    return {w: float(np.mean(sig[f"wheel_{w}_fz_n"])) for w in WHEELS.names}


@pytest.mark.parametrize("share", [1.0, 1.6])
def test_preloads_split_the_weight_as_the_middle_share_says(calibrated, share):
    cfg = with_overrides(calibrated, cal.overrides(calibrated, {"middle_share": share}))
    loads = _static_wheel_loads(cfg)
    weight = 9.81 * (cfg.chassis.mass + 6 * (cfg.wheel.mass + cfg.roadarm.mass))
    assert sum(loads.values()) == pytest.approx(weight, rel=0.01)  # equilibrium
    # the strut-borne part of a wheel's load (less its own wheel and half its arm) is
    # proportional to the strut force: middle : end as share : (3 - share) / 2
    unsprung = 9.81 * (cfg.wheel.mass + 0.5 * cfg.roadarm.mass)
    middle = np.mean([loads[w] for w in ("LM", "RM")]) - unsprung
    end = np.mean([loads[w] for w in ("LF", "LR", "RF", "RR")]) - unsprung
    assert middle / end == pytest.approx(share / ((3.0 - share) / 2.0), rel=0.05)


def test_parameters_set_layout_gear_and_friction(calibrated):
    values = {"wheelbase": 3.8, "track": 2.1, "gear_ratio": 30.0, "friction_scale": 1.1}
    cfg = with_overrides(calibrated, cal.overrides(calibrated, values))
    data = cfg.model_dump(mode="python")
    assert layout_value(data, "wheelbase") == pytest.approx(3.8)
    assert layout_value(data, "track") == pytest.approx(2.1)
    assert cfg.drive.max_wheel_torque / cfg.drive.gear_ratio == pytest.approx(
        calibrated.drive.max_wheel_torque / calibrated.drive.gear_ratio
    )  # the motor's torque limit is the same motor's
    reference = cal.reference_friction()  # the level is relative to the reference curves
    after = cfg.tire.force_slip.lateral.double
    assert after.sliding == pytest.approx(1.1 * reference["lateral.double.sliding"], rel=1e-6)
    assert after.peak == pytest.approx(1.1 * reference["lateral.double.peak"], rel=1e-6)
    assert cal.defaults(cfg) == pytest.approx(cal.defaults(calibrated) | values)


def test_unknown_parameter_is_refused(calibrated):
    with pytest.raises(Exception, match="unknown calibration parameters"):
        cal.overrides(calibrated, {"wheel_base": 3.5})


def _summary(yaw=-360.0, roll=14.5, drift=0.1, min_load=5000.0, left=157.0, right=165.0):
    return {
        "yaw_total_deg": yaw, "max_roll_deg": roll, "drift_m": drift,
        "min_wheel_load_n": {w: min_load for w in WHEELS.names},
        "sides": {"left": {"mean_torque_nm": left, "mean_speed_rad_s": 79.0},
                  "right": {"mean_torque_nm": right, "mean_speed_rad_s": -77.0}},
    }  # fmt: skip


def test_objective_counts_targets_and_penalises_drift_and_lift():
    targets = cal.calibration_targets()
    assert {t["channel"] for t in targets} == {
        "motor_left_mean_torque_nm",
        "motor_right_mean_torque_nm",
        "motor_left_mean_speed_rad_s",
        "motor_right_mean_speed_rad_s",
        "yaw_unwrapped_deg",
        "roll_deg",
    }  # fmt: skip  (no per-motor torque: those are the prediction)
    assert cal.objective(_summary(), targets)["total"] == pytest.approx(0.0)
    assert cal.objective(_summary(yaw=-378.0), targets)["chi2"] == pytest.approx(1.0)  # 1 sigma
    assert cal.objective(_summary(drift=0.45), targets)["drift"] == pytest.approx(200.0)
    assert cal.objective(_summary(min_load=0.0), targets)["lift"] == pytest.approx(60.0)


def test_spread_keeps_the_sets_the_targets_cannot_tell_apart():
    def ev(total, mae, x):
        return cal.Evaluation({"wheelbase": x}, {"total": total}, {}, mae, {})

    sets = [ev(10.0, 40.0, 3.0), ev(13.9, 60.0, 3.5), ev(14.1, 20.0, 4.0), ev(50.0, 5.0, 4.2)]
    s = cal.spread(sets)
    assert s["sets"] == 2
    assert s["torque_mae_nm"]["min"] == 40.0 and s["torque_mae_nm"]["max"] == 60.0
    assert s["parameters"]["wheelbase"] == {"min": 3.0, "max": 3.5}


def test_drivers_name_the_parameter_the_prediction_depends_on_and_the_bound_it_runs_to():
    """Errors that fall linearly with the middle share (to its upper bound) and hardly move
    with the wheelbase: the middle share leads, with the slope times its spread as effect."""
    rng = np.random.default_rng(3)
    share = rng.uniform(1.3, cal.PARAMETERS["middle_share"].high, 40)
    base = rng.uniform(3.2, 3.8, 40)
    maes = 200.0 - 80.0 * share + 2.0 * base
    values = [{"middle_share": m, "wheelbase": b} for m, b in zip(share, base, strict=True)]
    d = cal.prediction_drivers(values, maes)
    lead, other = d["parameters"]
    assert lead["name"] == "middle_share" and d["r2"] == pytest.approx(1.0)
    assert lead["effect_nm"] == pytest.approx(-80.0 * share.std())
    assert lead["correlation"] < -0.99
    assert lead["toward_bound"] == cal.PARAMETERS["middle_share"].high
    assert other["toward_bound"] is None  # the wheelbases reach neither bound
    assert cal.prediction_drivers(values[:4], maes[:4]) is None  # too few sets to fit


def test_shipped_fit_is_the_calibrated_vehicle(calibrated):
    record = cal.recorded()
    assert record is not None
    fitted = record["best"]["values"]
    ours = cal.defaults(calibrated)
    assert {k: ours[k] for k in fitted} == pytest.approx(fitted, rel=1e-3)
    again = cal.evaluate(calibrated, {})
    assert again.terms["total"] == pytest.approx(record["best"]["objective"]["total"], rel=0.02)


@pytest.mark.slow("a fit over skid-turn replays")
def test_a_short_fit_of_the_gear_alone_moves_the_yaw_to_the_target_and_is_recorded(
    calibrated, tmp_path
):
    """From a gear of 20 (tread too fast: the spin overshoots the 360 deg) a few generations
    over the gear alone bring the objective down and the yaw toward -360 deg; the record holds
    the best set, its overrides and the sets within the spread's chi2."""
    start = with_overrides(calibrated, cal.overrides(calibrated, {"gear_ratio": 20.0}))
    before = cal.evaluate(start, {})
    result = cal.fit(start, names=("gear_ratio",), popsize=4, maxiter=2, seed=0)
    best = result["best"]
    assert best.terms["total"] < before.terms["total"]
    assert abs(best.summary["yaw_total_deg"] + 360.0) < abs(before.summary["yaw_total_deg"] + 360.0)
    path = cal.write_record(result, start, tmp_path / "fit.json")
    record = cal.recorded(path)
    assert record["best"]["values"] == pytest.approx(best.values)
    assert f"drive.gear_ratio={best.values['gear_ratio']:.9g}" in record["best"]["overrides"]
    assert len(record["close_sets"]) == record["spread"]["sets"] >= 1


def test_arm_geometry_keeps_the_wheel_centres_and_a_vertical_strut(calibrated):
    from skidsteer_env.config.vehicle import wheel_centre_design

    assert not any("roadarms." in o for o in cal.overrides(calibrated, {}))  # nothing to move
    values = {"end_arm_angle": 20.0, "middle_arm_angle": -5.0, "arm_length": 0.55}
    cfg = with_overrides(calibrated, cal.overrides(calibrated, values))
    assert cal.defaults(cfg) == pytest.approx(cal.defaults(calibrated) | values)
    for w, arm in cfg.roadarms.items():
        before = calibrated.roadarms[w]
        assert wheel_centre_design(arm) == pytest.approx(wheel_centre_design(before), abs=1e-6)
        assert arm.design_angle == (-5.0 if w[1] == "M" else 20.0)
        assert arm.strut_arm_point / arm.length == pytest.approx(
            before.strut_arm_point / before.length
        )  # the same motion ratio
        a = np.radians(arm.design_angle)
        sign = 1.0 if arm.orientation == "leading" else -1.0
        lower = np.array(arm.pivot) + arm.strut_arm_point * np.array(
            [sign * np.cos(a), 0.0, -np.sin(a)]
        )
        strut = np.array(arm.strut_chassis_point) - lower
        assert strut[:2] == pytest.approx([0.0, 0.0], abs=1e-6)  # vertical
        assert strut[2] == pytest.approx(0.6, abs=1e-6)  # as long as before


def test_ride_floor_penalises_a_suspension_softer_than_it(calibrated):
    ride = cal.ride_frequencies_hz(calibrated, {})
    # a stiffer middle strut with the same preload sags less and rides faster, as sqrt(rate)
    four_times = {"middle_rate": 4 * cal.defaults(calibrated)["middle_rate"]}
    stiffer = cal.ride_frequencies_hz(calibrated, four_times)
    assert stiffer["middle"] == pytest.approx(2 * ride["middle"], rel=1e-9)
    assert stiffer["end"] == pytest.approx(ride["end"], rel=1e-9)
    targets = cal.calibration_targets()
    assert "ride" not in cal.objective(_summary(), targets, 0.3, None)
    assert cal.objective(_summary(), targets, 0.6, 0.8)["ride"] == pytest.approx(200.0)
    assert cal.objective(_summary(), targets, 0.9, 0.8)["ride"] == 0.0


def test_a_set_the_model_cannot_run_is_a_failed_evaluation_not_a_crash(calibrated):
    steep = {
        "end_arm_angle": 40.0,
        "middle_arm_angle": 40.0,
        "arm_length": 0.85,
        "bump_travel": 0.45,
    }  # fmt: skip  (an arm goes over-centre in the turn)
    e = cal.evaluate(calibrated, steep)
    assert e.terms["total"] == cal.FAILED and "error" in e.summary
    assert np.isnan(e.torque_mae_nm)
