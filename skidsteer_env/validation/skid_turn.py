"""The paper's skid turn (Sec. 3.1, Table 1) as a validation: ours beside the measurement and the
paper's own model, calibration targets and predictions marked as such.

The prototype's unpublished parameters were calibrated (``skidsteer calibrate``) to the side-mean
motor torques and speeds, the 360 deg in 10 s and the 14.5 deg roll only
(:data:`CALIBRATION_TARGETS`); the six per-motor torques were not fitted, so their error is a
prediction, to be set against the paper's own model (47.7 N m mean absolute error).
"""

from __future__ import annotations

import math
import os
from typing import Any

from skidsteer_env.config import VehicleConfig
from skidsteer_env.scenarios.base import ScenarioOptions
from skidsteer_env.scenarios.skid_turn import (
    DRIFT_LIMIT_M,
    LIFTED_N,
    paper_skid_turn,
    skid_turn,
)
from skidsteer_env.validation.checks import Reason, check, explain
from skidsteer_env.wheels import WHEELS

CALIBRATION_TARGETS = (
    "left side mean torque",
    "right side mean torque",
    "left side mean speed",
    "right side mean speed",
    "yaw total",
    "max roll",
)
ROLL_TOLERANCE_DEG = 1.0
YAW_TOLERANCE = 0.05  # of 360 deg


def _row(name: str, unit: str, measured, model, ours, role: str) -> dict[str, Any]:
    return {
        "quantity": name,
        "unit": unit,
        "measured": measured,
        "paper_model": model,
        "ours": ours,
        "role": role,
    }


def _motor_rows(paper: dict[str, Any], s: dict[str, Any]):
    """Per motor: the rows of ``motors`` and of the table (predictions), and the torque errors
    against the measurement (N m)."""
    motors, table, errors = [], [], []
    for w in WHEELS.names:
        m = paper["motors"][w]
        ours = s["motors"][w]
        errors.append(abs(ours["mean_torque_nm"] - m["measured"]["torque_nm"]))
        motors.append(
            {
                "motor": w,
                "torque_measured_nm": m["measured"]["torque_nm"],
                "torque_paper_model_nm": m["model"]["torque_nm"],
                "torque_ours_nm": ours["mean_torque_nm"],
                "speed_measured_rad_s": m["measured"]["speed_rad_s"],
                "speed_paper_model_rad_s": m["model"]["speed_rad_s"],
                "speed_ours_rad_s": ours["mean_speed_rad_s"],
                "role": "prediction",
            }
        )
        table.append(
            _row(
                f"{w} motor torque", "N m", m["measured"]["torque_nm"], m["model"]["torque_nm"],
                ours["mean_torque_nm"], "prediction",
            )
        )  # fmt: skip
    return motors, table, errors


def _target_rows(paper: dict[str, Any], s: dict[str, Any]) -> list[dict[str, Any]]:
    """The table's calibration targets: side means, total yaw, max roll."""
    table: list[dict[str, Any]] = []
    for side in ("left", "right"):
        m, ours = paper["sides"][side], s["sides"][side]
        table.append(
            _row(
                f"{side} side mean torque", "N m", m["measured"]["torque_nm"],
                m["model"]["torque_nm"], ours["mean_torque_nm"], "calibration target",
            )
        )  # fmt: skip
        table.append(
            _row(
                f"{side} side mean speed", "rad/s", m["measured"]["speed_rad_s"],
                m["model"]["speed_rad_s"], ours["mean_speed_rad_s"], "calibration target",
            )
        )  # fmt: skip
    table.append(
        _row("yaw total", "deg", paper["yaw_total_deg"], None, s["yaw_total_deg"],
             "calibration target")
    )  # fmt: skip
    table.append(
        _row("max roll", "deg", paper["roll_deg"]["measured"], paper["roll_deg"]["model"],
             s["max_roll_deg"], "calibration target")
    )  # fmt: skip
    return table


# Why a check of the skid turn is missed, by check id (docs/PHYSICS.md 9.1-9.2, docs/VALIDATION.md);
# formatted with the turn's summary, ``g_over_r`` (hub gear over wheel radius, per m) and the
# check's ``ours``. The per-motor error's reason from the shipped fit comes first when it applies.
SPIN_G_OVER_R = (45.0, 75.0)  # per m: what 360 deg in 10 s at 80 rad/s needs (PHYSICS.md 9.1)
REASONS: dict[str, tuple[Reason, ...]] = {
    "skid_turn.per_motor_torque": (
        Reason(
            "the calibration targets (side-mean torques and speeds, yaw, roll) leave the "
            "split between the motors of a side open, and this vehicle is not fitted to them; "
            "even prototype-skid-calibrated, fitted, misses it (docs/VALIDATION.md)"
        ),
    ),
    "skid_turn.max_roll": (
        Reason(
            "the measured {paper_roll_deg:g} deg roll needs struts far softer than a road "
            "vehicle's (ride near 0.4 Hz, as prototype-skid-calibrated has, which meets it); this "
            "vehicle rolls {ours:.1f} deg on its own struts (docs/VALIDATION.md)",
            lambda c: c["ours"] < c["paper_roll_deg"],
        ),
    ),
    "skid_turn.yaw_total": (
        Reason(
            "the spin rate is the tread speed R x 80 rad/s / G: 360 deg in 10 s needs G / R of "
            "{spin_lo:g}-{spin_hi:g} per m, this vehicle has {g_over_r:.1f} per m and turns "
            "{ours:.0f} deg (a 25 m/s top speed at the motors' 1047 rad/s needs G / R under "
            "42 per m, so the 25 m/s design cannot also spin as measured; docs/PHYSICS.md 9.1)",
            lambda c: c["g_over_r"] < SPIN_G_OVER_R[0],
        ),
    ),
    "skid_turn.drift": (
        Reason(
            "with G / R {g_over_r:.1f} per m ({spin_lo:g}-{spin_hi:g} needed, docs/PHYSICS.md "
            "9.1) the treads run faster than the measured spin and the turn leaves its spot: "
            "in place until {in_place_until_s:.1f} s, then an orbit",
            lambda c: c["g_over_r"] < SPIN_G_OVER_R[0] and c["in_place_until_s"] is not None,
        ),
    ),
}


def _checks(paper: dict[str, Any], s: dict[str, Any], mae: float, paper_mae: float) -> list:
    """The skid turn's pass/fail checks against the paper (:func:`checks.check`)."""
    roll, yaw = paper["roll_deg"]["measured"], paper["yaw_total_deg"]
    lo, hi = sorted((yaw * (1.0 - YAW_TOLERANCE), yaw * (1.0 + YAW_TOLERANCE)))
    return [
        check("skid_turn.per_motor_torque", "skid turn: per-motor torque error (prediction)",
              "N m", f"{paper_mae:g} (the paper's model)", f"< {paper_mae:g}", mae,
              mae < paper_mae),
        check("skid_turn.max_roll", "skid turn: max roll", "deg", f"{roll:g} (measured)",
              f"{roll - ROLL_TOLERANCE_DEG:g} to {roll + ROLL_TOLERANCE_DEG:g}", s["max_roll_deg"],
              abs(s["max_roll_deg"] - roll) <= ROLL_TOLERANCE_DEG),
        check("skid_turn.yaw_total", "skid turn: total yaw in 10 s", "deg", f"{yaw:g} (measured)",
              f"{lo:g} to {hi:g}", s["yaw_total_deg"], abs(s["yaw_total_deg"] / yaw - 1.0)
              <= YAW_TOLERANCE),
        check("skid_turn.drift", "skid turn: drift from the spot", "m", "spins in place",
              f"< {DRIFT_LIMIT_M:g}", s["drift_m"], not s["drifted"]),
        check("skid_turn.wheel_load", "skid turn: lowest wheel load", "N", "every wheel on the "
              "ground", f"> {LIFTED_N:g}", min(s["min_wheel_load_n"].values()),
              not s["wheels_lifted"]),
    ]  # fmt: skip


def _reason_context(vehicle, paper: dict[str, Any], s: dict[str, Any]) -> dict[str, Any]:
    """What the reasons are formatted with: the turn's summary, the vehicle's G / R (per m)."""
    from skidsteer_env.config import load_vehicle

    cfg = vehicle if isinstance(vehicle, VehicleConfig) else load_vehicle(vehicle)
    lo, hi = SPIN_G_OVER_R
    return dict(s) | {"g_over_r": cfg.drive.gear_ratio / cfg.tire.radius, "spin_lo": lo,
                      "spin_hi": hi, "paper_roll_deg": paper["roll_deg"]["measured"]}  # fmt: skip


def skid_turn_validation(
    vehicle: str | os.PathLike | VehicleConfig = "prototype", spread: bool = False
) -> dict[str, Any]:
    """Run the skid turn on ``vehicle`` and compare with the paper. Returns a JSON-able dict:
    ``yaw_total_deg``, ``max_roll_deg``, ``drift_m``, ``drifted``, ``torque_mae_predicted_nm``
    (per-motor torque error against the measurement; not fitted), ``paper_model_torque_mae_nm``,
    ``motors`` (rows per motor: measured, paper model and ours, torque and speed, role
    "prediction"), ``table`` (every row, with role "calibration target" or "prediction"),
    ``checks`` ([{id, name, unit, paper, threshold, ours, passed, why}], :mod:`.checks`) and
    the scenario ``summary``; ``spread`` adds the spread under small perturbations (six more
    runs)."""
    paper = paper_skid_turn()
    s = skid_turn(ScenarioOptions(vehicle=vehicle, params={"spread": spread})).summary
    motors, table, errors = _motor_rows(paper, s)
    table += _target_rows(paper, s)
    mae = float(sum(errors) / len(errors))
    paper_mae = float(paper["model_torque_mae_nm"])
    checks = _checks(paper, s, mae, paper_mae)
    fitted = _fit_record(vehicle)
    if fitted is not None and mae >= paper_mae:
        lo, hi = (fitted["spread"]["torque_mae_nm"][k] for k in ("min", "max"))
        checks[0]["why"] = (
            f"the calibration targets leave the torque split between the motors of a side open: "
            f"over the {fitted['spread']['sets']} parameter sets of the fit within a chi2 of "
            f"{fitted['spread']['delta_chi2']:g} of the best, the predicted error spans "
            f"{lo:.0f}-{hi:.0f} N m" + _leading_driver(fitted["spread"].get("drivers"))
        )
    context = _reason_context(vehicle, paper, s)
    explain(checks, REASONS, context)
    out = {
        "yaw_total_deg": s["yaw_total_deg"],
        "max_roll_deg": s["max_roll_deg"],
        "drift_m": s["drift_m"],
        "drifted": s["drifted"],
        "centre_of_rotation_offset_m": s["centre_of_rotation_offset_m"],
        "torque_mae_predicted_nm": mae,
        "paper_model_torque_mae_nm": paper_mae,
        "calibration_targets": list(CALIBRATION_TARGETS),
        "motors": motors,
        "table": table,
        "checks": checks,
        "summary": {k: v for k, v in s.items() if k != "paper"},
    }
    if spread:
        out["spread"] = s["spread"]
    if fitted is not None:
        out["calibration"] = {"objective": fitted["best"]["objective"],
                              "prediction_spread": fitted["spread"]}  # fmt: skip
    return out


def _leading_driver(drivers: dict[str, Any] | None) -> str:
    """``why``'s clause on the parameter the predicted error depends on most, '' if none."""
    if not drivers:
        return ""
    from skidsteer_env.validation.skid_calibration import PARAMETERS

    d = drivers["parameters"][0]
    side = "falls" if d["effect_nm"] < 0.0 else "grows"
    text = (
        f", set mostly by {d['name']} ({PARAMETERS[d['name']].why}): the error {side} "
        f"{abs(d['effect_nm']):.1f} N m per {d['std']:.3g} more of it (correlation "
        f"{d['correlation']:+.2f}, {drivers['r2']:.0%} of the spread linear in the parameters)"
    )
    if d["toward_bound"] is not None:
        text += f", on up to the search bound {d['toward_bound']:g}"
    return text + "; a measurement of it would pin the prediction"


def _fit_record(vehicle) -> dict[str, Any] | None:
    """The shipped skid-turn fit, if ``vehicle`` has the numbers it found."""
    from skidsteer_env.config import load_vehicle
    from skidsteer_env.validation.skid_calibration import defaults, recorded

    record = recorded()
    if record is None:
        return None
    cfg = vehicle if isinstance(vehicle, VehicleConfig) else load_vehicle(vehicle)
    ours = defaults(cfg)
    fitted = record["best"]["values"]
    same = all(math.isclose(ours[k], v, rel_tol=1e-3) for k, v in fitted.items())
    return record if same else None
