"""The standard maneuvers of the vehicle core: settle, accel, brake (the paper's skid turn is in
:mod:`.skid_turn`).

Each takes :class:`ScenarioOptions` (``params`` holds maneuver settings, declared with their
defaults and ranges by the ``*Params`` section beside it) and returns a :class:`ScenarioResult`
whose summary fields are a contract (README, issue texts). A state that goes non-finite or
beyond physical bounds raises :class:`~skidsteer_env.errors.NumericalFailure` (``health``).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from pydantic import Field

from skidsteer_env.config.course import MAX_SPEED_M_S
from skidsteer_env.health import HealthGuard, check_state
from skidsteer_env.scenarios.base import (
    ScenarioOptions,
    ScenarioParams,
    ScenarioResult,
    as_measured_test,
    base_summary,
    make_simulator,
)
from skidsteer_env.scenarios.plots import Panel, per_wheel, power_panel, time_plot, wheels_panel
from skidsteer_env.sim import Simulator
from skidsteer_env.vehicle.drive import DriveCommand
from skidsteer_env.wheels import WHEELS

SETTLE_SPEED_TOL = 0.01  # m/s: "at rest"
MAX_DURATION_S = 3600.0
MIN_DURATION_S = 0.1  # shorter runs record (almost) nothing to summarise


def _duration(default: float, what: str) -> Any:
    return Field(default, ge=MIN_DURATION_S, le=MAX_DURATION_S, description=f"s, {what}")


def _speed(default: float, what: str) -> Any:
    return Field(default, gt=0.0, le=MAX_SPEED_M_S, description=f"m/s, {what}")


class SettleParams(ScenarioParams):
    """``settle`` settings."""

    duration: float = _duration(3.0, "of settling")
    drop: float = Field(0.05, ge=0.0, le=0.5, description="m above ride height, released from")


class AccelParams(ScenarioParams):
    """``accel`` settings."""

    speed: float = _speed(10.0, "target")
    throttle: float = Field(0.5, gt=0.0, le=1.0, description="drive torque / max wheel torque")
    duration: float = _duration(60.0, "time limit to reach the speed")
    stuck_time: float = Field(3.0, gt=0.0, le=60.0, description="s immobilised that end the run")


class BrakeParams(ScenarioParams):
    """``brake`` settings."""

    speed: float = _speed(15.0, "at the start of braking")
    brake: float = Field(0.3, gt=0.0, le=1.0, description="braking torque / brake rating")
    duration: float = _duration(60.0, "time limit to stop")


def energy_summary(sim: Simulator, sig: dict[str, np.ndarray]) -> dict[str, Any]:
    """The energy fields every maneuver summary carries (and SOC, fuel, peak bus power)."""
    out: dict[str, Any] = {"energy": sim.energy()}
    if sim.power is not None and "soc" in sig:
        out |= {
            "soc_start": float(sig["soc"][0]),
            "soc_end": float(sim.power.battery.soc),
            "fuel_l": float(sig["fuel_used_l"][-1] - sig["fuel_used_l"][0]),
            "peak_bus_power_kw": float(np.max(sig["bus_power_w"]) / 1000.0),
        }
    else:
        out |= {"soc_start": None, "soc_end": None, "fuel_l": 0.0, "peak_bus_power_kw": None}
    return out


def settle(options: ScenarioOptions) -> ScenarioResult:
    """Drop the vehicle from 5 cm above ride height onto flat ground; it comes to rest.

    params: ``duration`` (s, 3), ``drop`` (m, 0.05), see :class:`SettleParams`.
    """
    p = SettleParams.of("settle", options.params)
    duration = p.duration
    sim = make_simulator(options)
    sim.reset()
    sim.lift(p.drop)
    sim.start_recording()
    sim.run(duration, DriveCommand(), stop=HealthGuard())
    check_state(sim)
    sig = sim.signals()
    loads = {w: float(sig[f"wheel_{w}_fz_n"][-1]) for w in WHEELS.names}
    total = sum(loads.values())
    weight = sim.cfg.total_mass * sim.sim_cfg.gravity
    speed = float(np.linalg.norm(sim.state.velocity_body))
    summary = (
        base_summary("settle", sim, options, duration)
        | {
            "wheel_normal_load_n": loads,
            "total_normal_load_n": total,
            "weight_n": weight,
            "load_error_pct": 100.0 * (total - weight) / weight,
            "at_rest": speed < SETTLE_SPEED_TOL,
            "final_speed_m_s": speed,
            "ride_height_m": float(
                sig["z_m"][-1] - sim.surface.height(np.zeros(1), np.zeros(1))[0]
            ),
            "roadarm_deg": {w: float(sig[f"roadarm_{w}_deg"][-1]) for w in WHEELS.names},
        }
        | energy_summary(sim, sig)
    )
    sim.close()
    initial = {"drop_m": p.drop}
    share = [(weight / 6.0e3, "weight / 6", "target")]  # kN, as the panel
    plots = {
        "settle": time_plot(
            [
                Panel("z (m)", ["z_m"]),
                Panel("Fz (kN)", per_wheel("wheel_{}_fz_n"), share, split=True),
                wheels_panel("arm (deg)", "roadarm_{}_deg"),
            ],
            "settle",
            lambda s: f"at rest: {s['at_rest']}; wheel loads {s['load_error_pct']:+.2f}% of weight",
        )
    }
    result = ScenarioResult(summary, sig, plots)
    return as_measured_test(result, sim, options, "settle", initial=initial)


def _pitch_drift(sig: dict[str, np.ndarray], yaw0: float) -> tuple[float, float, float]:
    """(max nose-up pitch, max nose-down pitch) in degrees and lateral drift in m."""
    pitch = sig["pitch_deg"]
    dx = sig["x_m"] - sig["x_m"][0]
    dy = sig["y_m"] - sig["y_m"][0]
    lateral = -math.sin(yaw0) * dx + math.cos(yaw0) * dy
    return float(-pitch.min()), float(pitch.max()), float(lateral[-1])


class StuckDetector:
    """True once the vehicle has been immobilised for ``duration`` s: slower than
    ``speed_tol`` m/s with its wheels spinning (mean longitudinal slip above 0.8), as in soft
    soil that gives less thrust than the wheels meet in resistance."""

    def __init__(self, duration: float, speed_tol: float = 0.1) -> None:
        self.duration, self.speed_tol = duration, speed_tol
        self.since: float | None = None
        self.stuck = False

    def __call__(self, sim: Simulator) -> bool:
        slow = abs(sim.state.speed) < self.speed_tol
        spinning = float(np.mean(np.abs(sim.tire_out.slip_x))) > 0.8
        if slow and spinning:
            if self.since is None:
                self.since = sim.time
            self.stuck = sim.time - self.since >= self.duration
        else:
            self.since = None
        return self.stuck


def accel(options: ScenarioOptions) -> ScenarioResult:
    """Straight-line acceleration from rest to ``speed`` (m/s, default 10) with the drive torque
    ``throttle`` x max wheel torque (default 0.5) on all six wheels, then 2 s holding speed.

    Nose-up pitch under acceleration is squat (pitch is positive nose down). The run ends early,
    with ``immobilised`` true, once the vehicle has been stuck for ``stuck_time`` s (default 3):
    slower than 0.1 m/s with its wheels spinning (mean slip above 0.8) or its belly on the
    ground (see :class:`StuckDetector`).
    """
    p = AccelParams.of("accel", options.params)
    target, throttle = p.speed, p.throttle
    sim = make_simulator(options)
    sim.reset()
    sim.settle(0.5)
    check_state(sim)
    sim.start_recording()
    torque = throttle * sim.cfg.drive.max_wheel_torque
    r = sim.cfg.tire.radius
    stuck = StuckDetector(p.stuck_time)
    sim.run(
        p.duration,
        DriveCommand.sides(torque, torque),
        stop=HealthGuard(lambda s: s.state.speed >= target or stuck(s)),
    )
    check_state(sim)
    reached = sim.state.speed >= target
    t_reach = sim.time if reached else None
    d_reach = float(sim.state.position[0])
    if not stuck.stuck:
        sim.run(2.0, DriveCommand.speeds(target / r, target / r), stop=HealthGuard())
        check_state(sim)
    sig = sim.signals()
    squat, _, drift = _pitch_drift(sig, 0.0)
    summary = (
        base_summary("accel", sim, options, sim.time)
        | {
            "target_speed_m_s": target,
            "throttle": throttle,
            "reached": bool(reached),
            "time_to_speed_s": t_reach,
            "distance_to_speed_m": d_reach if reached else None,
            "final_speed_m_s": sim.state.speed,
            "mean_accel_m_s2": target / t_reach if reached and t_reach else None,
            "immobilised": stuck.stuck,
            "peak_pitch_deg": squat,
            "drift_m": drift,
        }
        | energy_summary(sim, sig)
    )
    sim.close()
    result = ScenarioResult(summary, sig, {"accel": _long_plot("accel")})
    return as_measured_test(result, sim, options, "accel", settle={"duration_s": 0.5})


def brake(options: ScenarioOptions) -> ScenarioResult:
    """From ``speed`` (m/s, default 15) to a stop with a braking torque of ``brake`` x the brake
    rating (default 0.3) asked of every wheel. Through the power system, the motors regenerate
    what the battery can absorb and the friction brakes take the rest; without one, the friction
    brakes take it all. Nose-down pitch under braking is dive."""
    p = BrakeParams.of("brake", options.params)
    speed, level = p.speed, p.brake
    sim = make_simulator(options)
    sim.reset(speed=speed)
    wheel = speed / sim.cfg.tire.radius
    sim.run(0.5, DriveCommand.speeds(wheel, wheel), stop=HealthGuard())
    check_state(sim)
    sim.restart_clock()
    x0 = float(sim.state.position[0])
    v0 = sim.state.speed
    sim.start_recording()
    cmd = DriveCommand(brake_torque=level * sim.cfg.drive.max_brake_torque)
    sim.run(p.duration, cmd, stop=HealthGuard(lambda s: s.state.speed < SETTLE_SPEED_TOL))
    check_state(sim)
    stopped = sim.state.speed < SETTLE_SPEED_TOL
    sig = sim.signals()
    _, dive, drift = _pitch_drift(sig, 0.0)
    summary = (
        base_summary("brake", sim, options, sim.time)
        | {
            "initial_speed_m_s": v0,
            "brake_level": level,
            "stopped": bool(stopped),
            "stopping_time_s": sim.time if stopped else None,
            "stopping_distance_m": float(sim.state.position[0] - x0) if stopped else None,
            "mean_decel_m_s2": v0 / sim.time if stopped and sim.time > 0 else None,
            "peak_pitch_deg": dive,
            "drift_m": drift,
        }
        | energy_summary(sim, sig)
    )
    summary["regen_kwh"] = _regen_kwh(sig)
    sim.close()
    result = ScenarioResult(summary, sig, {"brake": _long_plot("brake")})
    initial = {"speed": speed, "hold_s": 0.5}
    return as_measured_test(result, sim, options, "brake", initial=initial)


def _regen_kwh(sig: dict[str, np.ndarray]) -> float:
    """Electrical energy the motors returned to the bus (kWh), from the logged bus power."""
    if "bus_power_w" not in sig:
        return 0.0
    t = sig["time_s"]
    returned = np.maximum(-sig["bus_power_w"], 0.0)
    return float(np.sum(0.5 * (returned[1:] + returned[:-1]) * np.diff(t)) / 3.6e6)


def _long_plot(title: str):
    target = "target_speed_m_s" if title == "accel" else "initial_speed_m_s"

    def outcome(s: dict[str, Any]) -> str:
        if title == "accel":
            if not s["reached"]:
                return "immobilised" if s["immobilised"] else "target speed not reached"
            return f"{s['target_speed_m_s']:g} m/s in {s['time_to_speed_s']:.1f} s"
        if not s["stopped"]:
            return "not stopped"
        return f"stopped in {s['stopping_time_s']:.1f} s, {s['stopping_distance_m']:.1f} m"

    return time_plot(
        [
            Panel("speed (m/s)", ["vx_m_s"], [(target, "target" if title == "accel" else "start")]),
            Panel("pitch (deg)", ["pitch_deg"]),
            wheels_panel("Fz (kN)", "wheel_{}_fz_n"),
            wheels_panel("slip (-)", "wheel_{}_slip"),
            power_panel(("bus_power_w", "battery_power_w", "generator_power_w", "brake_power_w")),
            Panel("SOC (-)", ["soc"]),
        ],
        title,
        outcome,
    )
