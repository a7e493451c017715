"""The paper's skid turn and a summary that says what happened.

A spin in place with per-wheel speed loops (every hub motor holds its own wheel speed, as the
paper's Table 1 shows: equal speeds, unequal torques) stays on its spot when the ground friction
of the sliding tires is nearly Coulomb: each patch's force then points against its own sliding
velocity, and a small translation of the body turns those forces against it (the sum over the
six patches of (I - u u^T) / |u| is positive definite), so the spin is damped in place. It leaves
the spot when the friction falls steeply with slip past the peak (a wheel that slides faster
pulls less: the along-slip stiffness turns negative and outgrows the damping; issue 14), or when
a motor reaches its torque limit and loses its speed. The drive models the loops
(:mod:`skidsteer_env.vehicle.drive`, one PI per wheel with anti-windup at the torque limit);
the tire presets say which friction curve the ground gives (``assets/tires``).

The summary therefore reports, besides the paper's quantities, how much of the turn was a spin
in place: the drift of the reference point from where the turn began (largest distance over the
turn, and a flag above :data:`DRIFT_LIMIT_M`), the offset of the centre of rotation (the
instantaneous centre, body frame, mean over the in-place phase), the forward speed, and means
over the in-place phase only (from ``spin_up`` to the time the drift first exceeds the limit,
or the end). ``spread=true`` re-runs the turn under small perturbations (CG +-1 cm along and
across, friction +-5%) and reports the spread of yaw, roll, drift and per-motor error: six
more runs.
"""

from __future__ import annotations

import math
from dataclasses import replace
from typing import Any

import numpy as np
from pydantic import Field, model_validator

from skidsteer_env.config import with_overrides
from skidsteer_env.config.base import KeyedValueError, load_yaml
from skidsteer_env.health import HealthGuard, check_state
from skidsteer_env.io import asset_path
from skidsteer_env.scenarios.base import (
    ScenarioOptions,
    ScenarioParams,
    ScenarioResult,
    as_measured_test,
    base_summary,
    make_simulator,
)
from skidsteer_env.scenarios.maneuvers import energy_summary
from skidsteer_env.vehicle.drive import DriveCommand
from skidsteer_env.wheels import WHEELS

DRIFT_LIMIT_M = 0.3  # m: a spin in place that wanders further has drifted
LIFTED_N = 100.0  # N: a wheel carrying less has left the ground
MIN_YAW_RATE = 0.05  # rad/s: below it the centre of rotation is not defined
CG_STEP_M = 0.01  # perturbations of the spread: CG +-1 cm, friction +-5%
FRICTION_STEP = 0.05
_DURATION_MAX = 3600.0


class SkidTurnParams(ScenarioParams):
    """``skid-turn`` settings."""

    duration: float = Field(10.0, ge=0.1, le=_DURATION_MAX, description="s, of the turn")
    motor_speed: float = Field(80.0, gt=0.0, le=1047.2, description="rad/s, motor side")
    spin_up: float = Field(1.0, ge=0.0, description="s excluded from the means")
    spread: bool = Field(False, description="re-run under CG +-1 cm and friction +-5% (6 runs)")

    @model_validator(mode="after")
    def _spin_up_within(self) -> SkidTurnParams:
        if self.spin_up >= self.duration:
            raise KeyedValueError("spin_up", f"{self.spin_up} s", f"< duration ({self.duration} s)")
        return self


def paper_skid_turn() -> dict[str, Any]:
    """The paper's skid-turn validation data (assets/validation/skid_turn_paper.yaml)."""
    return load_yaml(asset_path("validation", "skid_turn_paper.yaml"))


def spin_quality(sig: dict[str, np.ndarray], spin_up: float) -> dict[str, Any]:
    """How much of a recorded turn was a spin in place (module docstring): ``drift_m`` (largest
    distance of the reference point from where the turn began), ``drift_final_m``, ``drifted``
    (drift above :data:`DRIFT_LIMIT_M`), ``in_place_until_s``, ``in_place_fraction`` (of the
    turn after spin-up), ``centre_of_rotation_offset_m`` (body-frame instantaneous centre, mean
    over the in-place phase, distance from the reference point), ``mean_forward_speed_m_s`` and
    ``max_horizontal_speed_m_s``; ``mask`` the samples of the in-place phase (not JSON)."""
    t = sig["time_s"]
    dx, dy = sig["x_m"] - sig["x_m"][0], sig["y_m"] - sig["y_m"][0]
    dist = np.hypot(dx, dy)
    away = np.nonzero(dist > DRIFT_LIMIT_M)[0]
    until = float(t[away[0]]) if away.size else float(t[-1])
    mask = (t >= spin_up) & (t <= until)
    if not mask.any():  # drifted before the spin-up was over: the spin-up samples alone
        mask = t <= until
    vx, vy = sig["vx_m_s"], sig["vy_m_s"]
    rate = sig["yaw_rate_rad_s"]
    spinning = mask & (np.abs(rate) > MIN_YAW_RATE)
    if spinning.any():
        # instantaneous centre of rotation in the body frame: v = omega x r_icr
        x_icr = float(np.mean(-vy[spinning] / rate[spinning]))
        y_icr = float(np.mean(vx[spinning] / rate[spinning]))
        offset = math.hypot(x_icr, y_icr)
    else:
        x_icr = y_icr = offset = float("nan")
    after = t >= spin_up
    span = float(t[-1] - spin_up)
    return {
        "drift_m": float(dist.max()),
        "drift_final_m": float(dist[-1]),
        "drift_limit_m": DRIFT_LIMIT_M,
        "drifted": bool(dist.max() > DRIFT_LIMIT_M),
        "in_place_until_s": until,
        "in_place_fraction": float(np.clip((until - spin_up) / span, 0.0, 1.0))
        if span > 0
        else 1.0,
        "centre_of_rotation_offset_m": offset,
        "centre_of_rotation_body_m": [x_icr, y_icr],
        "mean_forward_speed_m_s": float(np.mean(vx[mask])),
        "max_horizontal_speed_m_s": float(np.max(np.hypot(vx[after], vy[after]))),
        "mask": mask,
    }


def _motoring(sig: dict[str, np.ndarray], mask: np.ndarray) -> dict[str, float]:
    """Mean motor torque over ``mask``, signed positive when motoring (the paper's table)."""
    return {
        w: float(
            np.mean(
                sig[f"motor_{w}_torque_nm"][mask] * np.sign(sig[f"motor_{w}_speed_rad_s"][mask])
            )
        )
        for w in WHEELS.names
    }


def _run(options: ScenarioOptions, p: SkidTurnParams):
    sim = make_simulator(options)
    sim.reset()
    sim.settle(1.0)
    check_state(sim)
    sim.start_recording()
    wheel = p.motor_speed / sim.cfg.drive.gear_ratio
    sim.run(p.duration, DriveCommand.speeds(wheel, -wheel), stop=HealthGuard())
    check_state(sim)
    return sim, sim.signals()


def _numbers(sig: dict[str, np.ndarray], p: SkidTurnParams, paper: dict) -> dict[str, Any]:
    quality = spin_quality(sig, p.spin_up)
    mask = quality.pop("mask")
    yaw = np.unwrap(np.radians(sig["yaw_deg"]))
    torque = _motoring(sig, mask)
    speed = {w: float(np.mean(sig[f"motor_{w}_speed_rad_s"][mask])) for w in WHEELS.names}
    measured = {w: paper["motors"][w]["measured"]["torque_nm"] for w in WHEELS.names}
    mae = float(np.mean([abs(torque[w] - measured[w]) for w in WHEELS.names]))
    sides = {}
    for side in ("left", "right"):
        ws = WHEELS.on_side(side)
        sides[side] = {
            "mean_torque_nm": float(np.mean([torque[w] for w in ws])),
            "mean_speed_rad_s": float(np.mean([speed[w] for w in ws])),
        }
    share = {
        side: float(torque[f"{side[0].upper()}M"] / max(sum(torque[w] for w in ws), 1e-9))
        for side, ws in (("left", WHEELS.on_side("left")), ("right", WHEELS.on_side("right")))
    }
    after = sig["time_s"] >= p.spin_up
    loads = {w: float(sig[f"wheel_{w}_fz_n"][after].min()) for w in WHEELS.names}
    return {
        "yaw_total_deg": float(np.degrees(yaw[-1] - yaw[0])),
        "max_roll_deg": float(np.abs(sig["roll_deg"][after]).max()),
        "mean_roll_deg": float(np.mean(sig["roll_deg"][mask])),
        "max_pitch_deg": float(np.abs(sig["pitch_deg"]).max()),
        "motors": {
            w: {"mean_torque_nm": torque[w], "mean_speed_rad_s": speed[w]} for w in WHEELS.names
        },
        "sides": sides,
        "middle_torque_share": share,
        "torque_mae_vs_measured_nm": mae,
        "min_wheel_load_n": loads,
        "wheels_lifted": [w for w, f in loads.items() if f < LIFTED_N],
        "means_over": "in-place phase" if not quality["drifted"] else "in-place phase (drifted)",
        **quality,
    }


def perturbations() -> dict[str, dict[str, Any]]:
    """The small changes of the spread, as functions of a vehicle: name -> overrides maker."""
    return {
        "cg_x+1cm": {"cg": (CG_STEP_M, 0.0)},
        "cg_x-1cm": {"cg": (-CG_STEP_M, 0.0)},
        "cg_y+1cm": {"cg": (0.0, CG_STEP_M)},
        "cg_y-1cm": {"cg": (0.0, -CG_STEP_M)},
        "friction+5%": {"friction": 1.0 + FRICTION_STEP},
        "friction-5%": {"friction": 1.0 - FRICTION_STEP},
    }


def _perturbed(cfg, change: dict[str, Any]):
    if "cg" in change:
        x, y, z = cfg.chassis.cg
        return with_overrides(cfg, {"chassis.cg": [x + change["cg"][0], y + change["cg"][1], z]})
    scale = change["friction"]
    out = {}
    fs = cfg.tire.force_slip
    for direction in ("longitudinal", "lateral"):
        for load in ("nominal", "double"):
            curve = getattr(getattr(fs, direction), load)
            key = f"tire.force_slip.{direction}.{load}"
            out[f"{key}.peak"] = curve.peak * scale
            out[f"{key}.sliding"] = curve.sliding * scale
            # keep the curve able to reach its peak (initial_slope * slip_at_peak >= peak)
            out[f"{key}.initial_slope"] = max(
                curve.initial_slope, curve.peak * scale / curve.slip_at_peak
            )
    return with_overrides(cfg, out)


def spread(options: ScenarioOptions, p: SkidTurnParams, paper: dict) -> dict[str, Any]:
    """The turn under each of :func:`perturbations`: per-run numbers and the range of each."""
    cfg = options.vehicle_config()
    runs = {}
    for name, change in perturbations().items():
        opts = replace(options, vehicle=_perturbed(cfg, change), overrides=None)
        sim, sig = _run(opts, p)
        sim.close()
        n = _numbers(sig, p, paper)
        runs[name] = {
            k: n[k]
            for k in (
                "yaw_total_deg",
                "max_roll_deg",
                "drift_m",
                "drifted",
                "torque_mae_vs_measured_nm",
            )
        }
    keys = ("yaw_total_deg", "max_roll_deg", "drift_m", "torque_mae_vs_measured_nm")
    ranges = {
        k: {"min": min(r[k] for r in runs.values()), "max": max(r[k] for r in runs.values())}
        for k in keys
    }
    return {
        "perturbations": "CG +-1 cm along and across, friction (peak and sliding) +-5%",
        "runs": runs,
        "range": ranges,
        "any_drifted": any(r["drifted"] for r in runs.values()),
    }


def skid_turn(options: ScenarioOptions) -> ScenarioResult:
    """The paper's validation maneuver: a clockwise spin in place on hard ground, left wheels
    forward and right wheels backward at commanded wheel speeds of ``motor_speed`` (rad/s,
    default 80, the paper's motor speeds) through the hub gear, for ``duration`` (s, 10).

    Motor torques are reported motor side and signed as in the paper's table (positive when
    motoring); means are over the in-place phase (after the first ``spin_up`` seconds, default
    1, until the drift first exceeds :data:`DRIFT_LIMIT_M`). ``spread=true`` adds the spread
    under small perturbations (six more runs). See the module docstring.
    """
    p = SkidTurnParams.of("skid-turn", options.params)
    paper = paper_skid_turn()
    sim, sig = _run(options, p)
    summary = (
        base_summary("skid-turn", sim, options, p.duration)
        | _numbers(sig, p, paper)
        | {"paper": paper}
        | energy_summary(sim, sig)
    )
    if p.spread:
        summary["spread"] = spread(options, p, paper)
    sim.close()
    plots = {"skid_turn": _plot(paper)}
    result = ScenarioResult(summary, sig, plots)
    return as_measured_test(result, sim, options, "skid-turn", settle={"duration_s": 1.0})


def _plot(paper: dict[str, Any]):
    """Yaw unwrapped beside the paper's -360 deg, roll beside its measured and model maxima,
    motor torques and speeds per wheel beside the paper's measured and model means (signed as
    the signals are: the right side turns backwards); the drift in the title."""
    from skidsteer_env.scenarios.plots import Panel, time_plot, wheels_panel

    def refs(quantity: str) -> dict[str, list[tuple[float, str]]]:
        out = {}
        for w in WHEELS.names:
            sign = 1.0 if quantity == "speed_rad_s" or w[0] == "L" else -1.0
            m = paper["motors"][w]
            out[w] = [(sign * m["measured"][quantity], "measured"),
                      (sign * m["model"][quantity], "paper model")]  # fmt: skip
        return out

    roll = paper["roll_deg"]

    def outcome(s: dict[str, Any]) -> str:
        place = f"drifted {s['drift_m']:.2f} m" if s.get("drifted") else "in place"
        return (f"yaw {s['yaw_total_deg']:.0f} deg (paper {paper['yaw_total_deg']:.0f}); "
                f"torque error {s['torque_mae_vs_measured_nm']:.0f} N m "
                f"(paper model {paper['model_torque_mae_nm']:g}); {place}")  # fmt: skip

    return time_plot(
        [
            Panel("yaw (deg)", ["yaw_unwrapped_deg"], points=[
                (10.0, paper["yaw_total_deg"], f"paper: {paper['yaw_total_deg']:g} deg in 10 s")]),
            Panel("roll, pitch (deg)", ["roll_deg", "pitch_deg"],
                  [(roll["measured"], "measured max roll"), (roll["model"], "paper model max")]),
            wheels_panel("motor torque (N m)", "motor_{}_torque_nm", refs("torque_nm")),
            wheels_panel("motor speed (rad/s)", "motor_{}_speed_rad_s", refs("speed_rad_s")),
            wheels_panel("Fz (kN)", "wheel_{}_fz_n"),
        ],
        "skid turn",
        outcome,
    )  # fmt: skip
