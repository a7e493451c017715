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


def _checks(paper: dict[str, Any], s: dict[str, Any], mae: float, paper_mae: float) -> list:
    """The skid turn's pass/fail checks against the paper."""
    return [
        {
            "name": "skid turn: per-motor torque error (prediction) under the paper's model",
            "paper": paper_mae,
            "ours": mae,
            "passed": mae < paper_mae,
        },
        {
            "name": f"skid turn: max roll within {ROLL_TOLERANCE_DEG:g} deg of the measured",
            "paper": paper["roll_deg"]["measured"],
            "ours": s["max_roll_deg"],
            "passed": abs(s["max_roll_deg"] - paper["roll_deg"]["measured"]) <= ROLL_TOLERANCE_DEG,
        },
        {
            "name": f"skid turn: total yaw within {YAW_TOLERANCE:.0%}",
            "paper": paper["yaw_total_deg"],
            "ours": s["yaw_total_deg"],
            "passed": abs(s["yaw_total_deg"] / paper["yaw_total_deg"] - 1.0) <= YAW_TOLERANCE,
        },
        {
            "name": f"skid turn: spin in place (drift under {DRIFT_LIMIT_M} m)",
            "paper": DRIFT_LIMIT_M,
            "ours": s["drift_m"],
            "passed": not s["drifted"],
        },
        {
            "name": f"skid turn: every wheel on the ground (over {LIFTED_N:g} N)",
            "paper": LIFTED_N,
            "ours": min(s["min_wheel_load_n"].values()),
            "passed": not s["wheels_lifted"],
        },
    ]


def skid_turn_validation(
    vehicle: str | os.PathLike | VehicleConfig = "prototype", spread: bool = False
) -> dict[str, Any]:
    """Run the skid turn on ``vehicle`` and compare with the paper. Returns a JSON-able dict:
    ``yaw_total_deg``, ``max_roll_deg``, ``drift_m``, ``drifted``, ``torque_mae_predicted_nm``
    (per-motor torque error against the measurement; not fitted), ``paper_model_torque_mae_nm``,
    ``motors`` (rows per motor: measured, paper model and ours, torque and speed, role
    "prediction"), ``table`` (every row, with role "calibration target" or "prediction"),
    ``checks`` ([{name, paper, ours, passed}]) and the scenario ``summary``; ``spread`` adds
    the spread under small perturbations (six more runs)."""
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
