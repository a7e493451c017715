"""Calibration of the skid-turn vehicle to the paper's Table 1, and the spread of its prediction.

The paper publishes no dimensions, masses or tire data of the vehicle it measured ("a similarly
designed prototype", Sec. 3.1). The numbers it does not publish are fitted here to the
*calibration targets* only: the side-mean motor torques and speeds, the total yaw and the peak
roll (the first six targets of ``assets/validation/skid_turn_paper/test.yaml``, with their
sigmas). The six per-motor torques stay out of the fit: they are the prediction.

Objective: chi2 of the calibration targets plus penalties for a turn that leaves its spot (drift
beyond :data:`DRIFT_PENALTY_FROM_M`, 100 per 0.1 m) and for a wheel that leaves the ground (a
wheel under :data:`LOAD_MARGIN_N`, 1 per 100 N below it). The objective is not smooth: a spin
turns into an orbit at some parameter values (issue 14), so the search is global (scipy's
differential evolution, deterministic for a seed), not a gradient method.

What the targets cannot pin down shows as the spread of the prediction: the per-motor torque
error over every evaluated parameter set whose objective is within :data:`DELTA_CHI2` of the
best (sets the calibration targets do not tell apart at about two sigma).

Kinematics of the spin: with per-wheel speed loops every tread runs at ``R w_m / G`` and, in
full sliding, each end wheel's force points along its slip velocity. Moment balance with the
measured split (middle motors 4.5 x an end motor) then fixes the end wheels' slip direction
(tan theta = 3.25 b / a, half track b, half wheelbase a), and 360 deg in 10 s fixes the tread
speed: ``R w_m / G = w (b + a^2 / (3.25 b))``, 1.1-1.4 m/s for a 3-4 m wheelbase, i.e. G / R of
57-75 per m at 80 rad/s. A top speed of 25 m/s at the MC_AC75's 1047 rad/s needs G / R under 42
per m, so the measured vehicle cannot be the 25 m/s design with one gear: the calibrated vehicle
is a vehicle file of its own (``prototype-skid-calibrated``), not the default.
"""

from __future__ import annotations

import json
import math
import os
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from skidsteer_env.config import VehicleConfig, load_vehicle, with_overrides
from skidsteer_env.config.base import load_yaml
from skidsteer_env.config.vehicle import wheel_centre_design
from skidsteer_env.errors import SkidSteerError
from skidsteer_env.io import asset_path, write_json
from skidsteer_env.measured.spec import load_test
from skidsteer_env.scenarios.base import ScenarioOptions
from skidsteer_env.scenarios.skid_turn import paper_skid_turn, skid_turn
from skidsteer_env.wheels import WHEELS

DRIFT_PENALTY_FROM_M = 0.25  # m: under the 0.3 m limit, so that the optimum keeps a margin
LOAD_MARGIN_N = 1000.0  # N: a wheel must keep this much load, not just touch
FAILED = 1.0e6  # the objective of a set whose run fails
DELTA_CHI2 = 4.0  # sets within this of the best are not told apart by the targets (~2 sigma)
TARGET_TEST = "validation/skid_turn_paper"
REFERENCE_TIRE = "truck-dry-asphalt"  # the curves whose friction level is fitted
RECORD = "validation/skid_calibration.json"  # the fit behind prototype-skid-calibrated.yaml


@dataclass(frozen=True)
class Parameter:
    """One unpublished number: bounds and a one-line reason for them."""

    low: float
    high: float
    why: str


PARAMETERS: dict[str, Parameter] = {
    "wheelbase": Parameter(3.0, 4.2, "m; 4.6 m body, 1 m wheels inside a ~5.1 m length"),
    "track": Parameter(1.8, 2.3, "m; 2.6 m overall width, 0.35 m tires"),
    "wheel_radius": Parameter(0.45, 0.60, "m; 9 t class, 0.9-1.2 m tires"),
    "gear_ratio": Parameter(18.0, 40.0, "hub reduction; max wheel torque scales with it"),
    "friction_scale": Parameter(0.8, 1.3, "x the reference curves' peaks and sliding values"),
    "middle_share": Parameter(1.0, 1.8, "middle strut preload / mean strut preload"),
    "middle_rate": Parameter(20e3, 90e3, "N/m, middle struts"),
    "end_rate": Parameter(12e3, 60e3, "N/m, front and rear struts"),
    "bump_travel": Parameter(0.20, 0.45, "m, wheel travel to jounce and rebound stops"),
    # roadarm geometry (opt-in: not in DEFAULT_NAMES); wheel centres stay, struts stay vertical
    # and as long, attached at the same fraction of the arm (the motion ratio is unchanged)
    "end_arm_angle": Parameter(-10.0, 40.0, "deg below horizontal, front and rear arms"),
    "middle_arm_angle": Parameter(-10.0, 40.0, "deg below horizontal, middle arms"),
    "arm_length": Parameter(0.45, 0.85, "m, pivot to wheel centre, every arm"),
}
GEOMETRY = ("end_arm_angle", "middle_arm_angle", "arm_length")
DEFAULT_NAMES = tuple(n for n in PARAMETERS if n not in GEOMETRY)  # the shipped fit's nine


def _design_strut_length(cfg: VehicleConfig) -> float:
    """Mean strut length (m) in the design position, from the roadarm points."""
    lengths = []
    for arm in cfg.roadarms.values():
        sign = 1.0 if arm.orientation == "leading" else -1.0
        angle = math.radians(arm.design_angle)
        point = np.array(arm.pivot, float) + arm.strut_arm_point * np.array(
            [sign * math.cos(angle), 0.0, -math.sin(angle)]
        )
        lengths.append(float(np.linalg.norm(np.array(arm.strut_chassis_point, float) - point)))
    return float(np.mean(lengths))


def _mean_preload_n(cfg: VehicleConfig, design_length: float) -> float:
    """Mean static strut force (N) of ``cfg``'s struts at the design position."""
    forces = []
    for w in WHEELS.names:
        s = cfg.strut.for_wheel(w)
        forces.append(s.rate * (s.free_length - design_length))
    return float(np.mean(forces))


def overrides(base: VehicleConfig, values: Mapping[str, float]) -> list[str]:
    """The ``--set`` overrides that give ``base`` the parameter ``values`` (names of
    :data:`PARAMETERS`). Preloads keep the mean static strut force of ``base`` (the weight is
    unchanged) and split it ``end : middle : end`` as ``(3 - m) / 2 : m : (3 - m) / 2``."""
    unknown = set(values) - set(PARAMETERS)
    if unknown:
        raise SkidSteerError(f"unknown calibration parameters {sorted(unknown)}")
    v = {**defaults(base), **values}
    design = _design_strut_length(base)
    preload = _mean_preload_n(base, design)
    middle, end = v["middle_share"], (3.0 - v["middle_share"]) / 2.0
    g = v["gear_ratio"]
    out = [
        f"layout.wheelbase={v['wheelbase']:.9g}",
        f"layout.track={v['track']:.9g}",
        f"tire.radius={v['wheel_radius']:.9g}",
        f"drive.gear_ratio={g:.9g}",
        f"drive.max_wheel_torque={base.drive.max_wheel_torque * g / base.drive.gear_ratio:.9g}",
        f"bump_stop.jounce={v['bump_travel']:.9g}",
        f"bump_stop.rebound={v['bump_travel']:.9g}",
    ]
    for axle, share, rate in (("front", end, v["end_rate"]), ("middle", middle, v["middle_rate"]),
                              ("rear", end, v["end_rate"])):  # fmt: skip
        out += [
            f"strut.axles.{axle}.rate={rate:.9g}",
            f"strut.axles.{axle}.free_length={design + share * preload / rate:.9g}",
        ]
    for key, value in reference_friction().items():
        out.append(f"tire.force_slip.{key}={value * v['friction_scale']:.9g}")
    here = defaults(base)
    if any(not math.isclose(v[k], here[k], rel_tol=1e-9, abs_tol=1e-12) for k in GEOMETRY):
        out += _arm_overrides(with_overrides(base, out[:2]), v, design)
    return out


def _arm_overrides(laid_out: VehicleConfig, v: Mapping[str, float], design: float) -> list[str]:
    """Every roadarm at its axle's angle and the common length, about the wheel centres of
    ``laid_out`` (wheelbase and track applied): pivot L up and L cos(angle) along, the strut
    vertical from the same fraction of the arm, ``design`` m long in the design position."""
    out = []
    for w, arm in laid_out.roadarms.items():
        angle = v["middle_arm_angle"] if w[1] == "M" else v["end_arm_angle"]
        a, length = math.radians(angle), v["arm_length"]
        sign = 1.0 if arm.orientation == "leading" else -1.0
        cx, cy, cz = wheel_centre_design(arm)
        pivot = (cx - sign * length * math.cos(a), cy, cz + length * math.sin(a))
        d = arm.strut_arm_point / arm.length * length
        top = (pivot[0] + sign * d * math.cos(a), cy, pivot[2] - d * math.sin(a) + design)
        out += [
            f"roadarms.{w}.length={length:.9g}",
            f"roadarms.{w}.design_angle={angle:.9g}",
            f"roadarms.{w}.strut_arm_point={d:.9g}",
            f"roadarms.{w}.pivot=[{pivot[0]:.9g}, {pivot[1]:.9g}, {pivot[2]:.9g}]",
            f"roadarms.{w}.strut_chassis_point=[{top[0]:.9g}, {top[1]:.9g}, {top[2]:.9g}]",
        ]
    return out


def ride_frequencies_hz(base: VehicleConfig, values: Mapping[str, float]) -> dict[str, float]:
    """Sprung-mass ride frequency per axle group (``middle``, ``end``) of ``base`` with
    ``values``: f = sqrt(MR g / static strut sag) / (2 pi), MR = strut point / arm length (a
    vertical strut on the arm)."""
    v = {**defaults(base), **values}
    arm = base.roadarms["LF"]
    ratio = arm.strut_arm_point / arm.length
    preload = _mean_preload_n(base, _design_strut_length(base))
    share = {"middle": v["middle_share"], "end": (3.0 - v["middle_share"]) / 2.0}
    rate = {"middle": v["middle_rate"], "end": v["end_rate"]}
    return {k: math.sqrt(ratio * 9.81 / (share[k] * preload / rate[k])) / (2.0 * math.pi)
            for k in share}  # fmt: skip


def reference_friction() -> dict[str, float]:
    """Peak and sliding values of the :data:`REFERENCE_TIRE` curves, by override key: the
    friction level ``friction_scale`` multiplies."""
    curves = load_yaml(asset_path("tires", f"{REFERENCE_TIRE}.yaml"))
    return {f"{d}.{load}.{feature}": float(curves[d][load][feature])
            for d in ("longitudinal", "lateral") for load in ("nominal", "double")
            for feature in ("peak", "sliding")}  # fmt: skip


def defaults(cfg: VehicleConfig) -> dict[str, float]:
    """The parameter values ``cfg`` has today."""
    from skidsteer_env.config.layout import layout_value

    data = cfg.model_dump(mode="python")
    design = _design_strut_length(cfg)
    preload = _mean_preload_n(cfg, design)
    mid = cfg.strut.for_wheel("LM")
    end = cfg.strut.for_wheel("LF")
    return {
        "wheelbase": float(layout_value(data, "wheelbase")),
        "track": float(layout_value(data, "track")),
        "wheel_radius": cfg.tire.radius,
        "gear_ratio": cfg.drive.gear_ratio,
        "friction_scale": cfg.tire.force_slip.longitudinal.nominal.sliding
        / reference_friction()["longitudinal.nominal.sliding"],
        "middle_share": mid.rate * (mid.free_length - design) / preload,
        "middle_rate": mid.rate,
        "end_rate": end.rate,
        "bump_travel": cfg.bump_stop.jounce,
        "end_arm_angle": cfg.roadarms["LF"].design_angle,
        "middle_arm_angle": cfg.roadarms["LM"].design_angle,
        "arm_length": cfg.roadarms["LF"].length,
    }


def calibration_targets() -> list[dict[str, Any]]:
    """The targets of the paper's test that are fitted (not the per-motor torques)."""
    test = load_test(asset_path(TARGET_TEST))
    return [t.model_dump() for t in test.spec.targets if "_mean_" in t.channel
            or t.channel in ("yaw_unwrapped_deg", "roll_deg")]  # fmt: skip


def _summary_value(s: dict[str, Any], channel: str) -> float:
    if channel == "yaw_unwrapped_deg":
        return s["yaw_total_deg"]
    if channel == "roll_deg":
        return s["max_roll_deg"]
    side = "left" if "_left_" in channel else "right"
    return s["sides"][side]["mean_torque_nm" if "torque" in channel else "mean_speed_rad_s"]


def objective(
    s: dict[str, Any],
    targets: list[dict[str, Any]],
    ride_hz: float | None = None,
    ride_floor_hz: float | None = None,
) -> dict[str, float]:
    """The objective's terms for a skid-turn summary: ``chi2`` (calibration targets), ``drift``
    and ``lift`` penalties, with a ``ride_floor_hz`` the ``ride`` penalty (100 per 0.1 Hz of the
    lowest ride frequency ``ride_hz`` below it), and their ``total``."""
    chi2 = sum(((_summary_value(s, t["channel"]) - t["value"]) / t["sigma"]) ** 2 for t in targets)
    terms = {
        "chi2": chi2,
        "drift": 100.0 * max(0.0, s["drift_m"] - DRIFT_PENALTY_FROM_M) / 0.1,
        "lift": sum(max(0.0, LOAD_MARGIN_N - f) / 100.0 for f in s["min_wheel_load_n"].values()),
    }
    if ride_floor_hz is not None and ride_hz is not None:
        terms["ride"] = 100.0 * max(0.0, ride_floor_hz - ride_hz) / 0.1
    return terms | {"total": sum(terms.values())}


@dataclass
class Evaluation:
    values: dict[str, float]
    terms: dict[str, float]
    prediction: dict[str, float]  # per-motor mean torque, N m
    torque_mae_nm: float
    summary: dict[str, Any] = field(repr=False)


def evaluate(
    base: VehicleConfig,
    values: Mapping[str, float],
    targets: list[dict[str, Any]] | None = None,
    ride_floor_hz: float | None = None,
) -> Evaluation:
    """Run the skid turn with ``values`` on ``base``; its objective and prediction."""
    targets = targets if targets is not None else calibration_targets()
    ride = min(ride_frequencies_hz(base, values).values())
    try:
        s = skid_turn(ScenarioOptions(vehicle=base, overrides=overrides(base, values))).summary
    except SkidSteerError as exc:  # a set the model cannot run (an arm over-centre, a NaN)
        return Evaluation(dict(values), {"failed": FAILED, "total": FAILED}, {}, math.nan,
                          {"error": str(exc)})  # fmt: skip
    paper = paper_skid_turn()["motors"]
    prediction = {w: s["motors"][w]["mean_torque_nm"] for w in WHEELS.names}
    measured = {w: paper[w]["measured"]["torque_nm"] for w in WHEELS.names}
    mae = float(np.mean([abs(prediction[w] - measured[w]) for w in WHEELS.names]))
    terms = objective(s, targets, ride, ride_floor_hz)
    return Evaluation(dict(values), terms, prediction, mae, s)


def spread(evaluations: list[Evaluation]) -> dict[str, Any]:
    """The prediction over the sets within :data:`DELTA_CHI2` of the best (by total), and what
    it depends on across them (:func:`prediction_drivers`)."""
    close = close_sets(evaluations)
    maes = [e.torque_mae_nm for e in close]
    return {
        "delta_chi2": DELTA_CHI2,
        "sets": len(close),
        "torque_mae_nm": {"min": min(maes), "median": float(np.median(maes)), "max": max(maes)},
        "parameters": {k: {"min": min(e.values[k] for e in close),
                           "max": max(e.values[k] for e in close)} for k in close[0].values},
        "drivers": prediction_drivers([e.values for e in close], maes),
    }  # fmt: skip


def prediction_drivers(
    values: Sequence[Mapping[str, float]], maes: Sequence[float]
) -> dict[str, Any] | None:
    """Which unpublished numbers the predicted error depends on, over sets the calibration
    targets cannot tell apart: a least-squares fit of the error (N m) on every parameter
    standardised over the sets. Per parameter: ``effect_nm`` (change of the error per standard
    deviation ``std`` of the parameter, the others held), ``correlation`` (with the error alone)
    and ``toward_bound``: the search bound the sets reach (within 2 % of the range) on the side
    where the error falls, else None. Returns ``r2`` of the joint fit and ``parameters``, largest
    ``|effect_nm|`` first; None with fewer sets than parameters + 3 or no spread of the error."""
    names = list(values[0]) if values else []
    y = np.asarray(maes, dtype=float)
    if len(values) < len(names) + 3 or np.ptp(y) == 0.0:
        return None
    x = np.array([[v[n] for n in names] for v in values], dtype=float)
    std = x.std(axis=0)
    varied = std > 0.0
    z = (x[:, varied] - x[:, varied].mean(axis=0)) / std[varied]
    design = np.column_stack([z, np.ones(len(y))])
    coef = np.linalg.lstsq(design, y, rcond=None)[0]
    r2 = 1.0 - float(np.sum((design @ coef - y) ** 2) / np.sum((y - y.mean()) ** 2))
    effects = dict(zip(np.array(names)[varied], coef[:-1], strict=True))
    out = []
    for i, n in enumerate(names):
        if not varied[i]:
            continue
        effect = float(effects[n])
        out.append({
            "name": n,
            "effect_nm": effect,
            "std": float(std[i]),
            "correlation": float(np.corrcoef(x[:, i], y)[0, 1]),
            "toward_bound": _bound_reached(n, x[:, i], effect),
        })  # fmt: skip
    return {"r2": r2, "parameters": sorted(out, key=lambda d: -abs(d["effect_nm"]))}


def _bound_reached(name: str, column: np.ndarray, effect: float) -> float | None:
    """The bound of :data:`PARAMETERS` ``[name]`` that the sets reach where the error falls."""
    p = PARAMETERS.get(name)
    if p is None or effect == 0.0:
        return None
    margin = 0.02 * (p.high - p.low)
    if effect < 0.0 and column.max() >= p.high - margin:
        return p.high
    if effect > 0.0 and column.min() <= p.low + margin:
        return p.low
    return None


def fit(
    vehicle: str | VehicleConfig = "prototype-skid-calibrated",
    names: tuple[str, ...] = DEFAULT_NAMES,
    seed: int = 0,
    popsize: int = 8,
    maxiter: int = 30,
    progress: Callable[[int, float], None] | None = None,
    ride_floor_hz: float | None = None,
) -> dict[str, Any]:
    """Differential evolution over ``names`` (the others stay at ``vehicle``'s values), with
    an optional ride-frequency floor (a prior: the objective's ``ride`` term). Returns ``best``
    (values, objective terms, prediction), ``spread`` and ``evaluations``."""
    from scipy.optimize import differential_evolution

    base = vehicle if isinstance(vehicle, VehicleConfig) else load_vehicle(vehicle)
    targets = calibration_targets()
    evaluations: list[Evaluation] = []

    def total(x: np.ndarray) -> float:
        e = evaluate(base, dict(zip(names, map(float, x), strict=True)), targets, ride_floor_hz)
        evaluations.append(e)
        if progress is not None:
            progress(len(evaluations), min(v.terms["total"] for v in evaluations))
        return e.terms["total"]

    bounds = [(PARAMETERS[n].low, PARAMETERS[n].high) for n in names]
    result = differential_evolution(total, bounds, popsize=popsize, maxiter=maxiter, seed=seed,
                                    tol=1e-3, polish=False, init="sobol")  # fmt: skip
    best = min(evaluations, key=lambda e: e.terms["total"])
    return {
        "best": best,
        "spread": spread(evaluations),
        "evaluations": evaluations,
        "converged": bool(result.success),
        "settings": {
            "names": list(names),
            "seed": seed,
            "popsize": popsize,
            "maxiter": maxiter,
            "ride_floor_hz": ride_floor_hz,
        },  # fmt: skip
    }


def close_sets(evaluations: list[Evaluation]) -> list[Evaluation]:
    """The evaluations within :data:`DELTA_CHI2` of the best (by total)."""
    best = min(e.terms["total"] for e in evaluations)
    return [e for e in evaluations if e.terms["total"] <= best + DELTA_CHI2]


def write_record(result: dict[str, Any], base: VehicleConfig, path: str | os.PathLike) -> Path:
    """Write a :func:`fit` result as JSON: the best set and, for the spread, every set within
    :data:`DELTA_CHI2` of it."""
    best: Evaluation = result["best"]
    s = best.summary
    record = {
        "vehicle": base.name,
        "settings": result["settings"],
        "converged": result["converged"],
        "targets": calibration_targets(),
        "best": {
            "values": best.values,
            "overrides": overrides(base, best.values),
            "objective": best.terms,
            "yaw_total_deg": s["yaw_total_deg"],
            "max_roll_deg": s["max_roll_deg"],
            "drift_m": s["drift_m"],
            "sides": s["sides"],
            "min_wheel_load_n": s["min_wheel_load_n"],
            "predicted_torques_nm": best.prediction,
            "torque_mae_predicted_nm": best.torque_mae_nm,
        },
        "spread": result["spread"],
        "evaluations": len(result["evaluations"]),
        "close_sets": [
            {"values": e.values, "objective": e.terms["total"], "torque_mae_nm": e.torque_mae_nm}
            for e in close_sets(result["evaluations"])
        ],
    }
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    write_json(path, record)
    return path


def recorded(path: str | os.PathLike | None = None) -> dict[str, Any] | None:
    """The shipped fit (``assets/validation/skid_calibration.json``), None if absent."""
    path = Path(path) if path is not None else asset_path(RECORD)
    if not path.is_file():
        return None
    record = json.loads(path.read_text())
    if "drivers" not in record["spread"]:  # written before the spread named its drivers
        close = record["close_sets"]
        record["spread"]["drivers"] = prediction_drivers(
            [c["values"] for c in close], [c["torque_mae_nm"] for c in close]
        )
    return record
