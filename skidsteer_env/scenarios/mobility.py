"""NG-NRMM standard mobility events, each reduced to one figure with a GO/NO-GO rule.

The events of the Next-Generation NATO Reference Mobility Model benchmark (NATO AVT-248;
McCullough et al., "The Next Generation NATO Reference Mobility Model Development",
J. Terramechanics 73 (2017) 49-60; Chrono's M113 NG-NRMM event list), on one soil of the
library (or a user soil file) and, for the vehicle events, on a plane of one slope:

* :func:`wheel_events`: single-wheel drawbar pull and tractive efficiency against slip
  (the wheel rig at the vehicle's static wheel load and tire pressure), and the towed motion
  resistance. Tractive efficiency ``eta = DP v / (T omega) = (DP / (T / r)) (1 - i)`` (Wong,
  *Theory of Ground Vehicles*, 4th ed., sec. 2.7 / 4.6). Reduced to ``DP/W`` at 20% slip, the
  NRMM's traction figure; GO when it is > 0 (the wheel propels itself and pulls).
* :func:`climb`: the whole vehicle (:class:`~skidsteer_env.sim.Simulator`) started at
  ``speed`` straight up a plane of ``slope_deg`` on the soil, asked to hold that speed for
  ``duration`` s. Speed made good = distance along the slope / time in the last half of the
  run. GO when it is at least :data:`GO_SPEED_FRACTION` of the asked speed (NRMM's speed-made-
  good map takes the speed a terrain unit allows; below half the asked speed we call it NO-GO)
  and the vehicle did not slide back or roll over. ``limit`` names what held it back:
  ``traction`` (the wheels turn at the asked speed but the vehicle lags: slip), ``drive`` (the
  wheels turn slower than asked: motor torque, battery or genset power) or ``none`` (speed
  made good within :data:`REACHED` of the asked speed). At a crawl (1 m/s) this is the
  gradeability event: the steepest GO slope.
  Energy per km = (fuel at its heating value + battery net) / distance (the sweep's metric).
* :func:`turn`: the tightest skid-steer turn on the level soil at ``speed``: the inner side
  held still, the outer side at twice the speed. Reduced to the radius turned and the traction
  power at the wheels; GO when the radius is at most two track widths and the yaw rate at least
  a fifth of the commanded one.
* :func:`side_slope`: the vehicle across a plane of ``slope_deg`` (the slope falls to its
  right), holding a straight path with a proportional yaw and lateral-offset loop on the side
  speeds. GO when it keeps moving (same speed rule), stays within :data:`SIDE_DRIFT_M` of the
  path and does not roll over (:data:`ROLLOVER_DEG`).

Each run is a few seconds of simulation so that a map of soils x slopes is affordable.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from skidsteer_env.config import SimConfig, VehicleConfig
from skidsteer_env.health import HealthGuard, check_state
from skidsteer_env.sim import Simulator
from skidsteer_env.terrain.composite import Terrain
from skidsteer_env.terrain.surface import PlaneSurface
from skidsteer_env.vehicle.drive import DriveCommand

GO_SPEED_FRACTION = 0.5
"""A run is GO when its speed made good is at least this fraction of the asked speed."""
REACHED = 0.9
"""A run whose speed made good is this fraction of the asked speed is limited by nothing."""
SIDE_DRIFT_M = 1.0
"""Largest lateral departure from the path (m) a side-slope run may take and be GO."""
ROLLOVER_DEG = 45.0
"""Roll or pitch beyond which the run counts as a rollover (NO-GO)."""
TURN_RADIUS_TRACKS = 2.0
"""A GO turn has a radius of at most this many track widths (our choice, not an NRMM value)."""
TURN_YAW_FRACTION = 0.2
"""... and at least this fraction of the commanded yaw rate."""
DP_SLIP = 0.2
"""Slip at which drawbar pull is quoted (NRMM's DP/W at 20% slip)."""


def wheel_events(vehicle: VehicleConfig, soil_name: str, strength: float = 1.0) -> dict[str, Any]:
    """Drawbar pull / load and tractive efficiency against slip, and the towed motion
    resistance, of one wheel of ``vehicle`` at its static load on ``soil_name`` (cohesion and
    Bekker moduli times ``strength``). Quasi-static, no PyBullet.

    As in the vehicle (:mod:`skidsteer_env.vehicle.tire`), the tire's own flexing loss, its
    ``rolling_resistance`` coefficient, adds to the soil's compaction and bulldozing (Wong,
    *Theory of Ground Vehicles*, tires on deformable terrain); on hard ground the tire rolls
    with that coefficient times the ground's ``rolling_resistance`` over asphalt's.
    """
    from skidsteer_env.scenarios.wheel_rig import run_wheel_rig
    from skidsteer_env.terrain.ground import soil_name as canonical
    from skidsteer_env.terrain.soils import get_soil

    soil = _scaled(get_soil(canonical(soil_name)), strength)
    tire = vehicle.tire
    slips = np.round(np.linspace(0.0, 0.9, 46), 6)
    if soil.kind == "hard":
        return _hard_wheel(soil, tire.rolling_resistance, slips)
    load = vehicle.total_mass * 9.81 / 6.0
    pressure = tire.inflation_pressure + tire.carcass_pressure
    rig = run_wheel_rig(soil, soil_name, load, tire.radius, tire.width, pressure, False, None,
                        slips)  # fmt: skip
    pull = np.asarray(rig["drawbar_pull_n"]) - tire.rolling_resistance * load
    torque = np.asarray(rig["torque_nm"]) + tire.rolling_resistance * load * tire.radius
    # eta = DP v / (T omega) with v = (1 - i) omega r (Wong, sec. 2.7)
    eta = np.clip(pull * tire.radius * (1.0 - slips) / np.maximum(torque, 1e-9), 0.0, 1.0)
    dp = pull / load
    dp20 = float(np.interp(DP_SLIP, slips, dp))
    return {
        "slip": slips.tolist(),
        "dp_over_w": dp.tolist(),
        "tractive_efficiency": eta.tolist(),
        "sinkage_m": rig["sinkage_m"],
        "dp_over_w_20": dp20,
        "dp_over_w_max": float(dp.max()),
        "tractive_efficiency_max": float(eta.max()),
        "towed_resistance_over_w": rig["towed_resistance_coefficient"] + tire.rolling_resistance,
        "traction_go": dp20 > 0.0,
    }


def _hard_wheel(soil: Any, tire_rolling: float, slips: np.ndarray) -> dict[str, Any]:
    """Hard ground: the soil model gives no forces; the figures come from the road's friction
    scale (peak friction 0.8 x ``friction``: Chrono's TMeasy truck tire on dry asphalt) and the
    tire's rolling resistance on it."""
    from skidsteer_env.terrain.soils import get_soil

    mu = 0.8 * soil.friction
    rolling = tire_rolling * soil.rolling_resistance / get_soil("asphalt").rolling_resistance
    return {
        "slip": slips.tolist(),
        "dp_over_w": None,
        "tractive_efficiency": None,
        "sinkage_m": None,
        "dp_over_w_20": mu - rolling,
        "dp_over_w_max": mu - rolling,
        "tractive_efficiency_max": None,
        "towed_resistance_over_w": rolling,
        "traction_go": True,
    }


def _scaled(soil: Any, strength: float) -> Any:
    if strength == 1.0 or soil.kind == "hard":
        return soil
    return soil.model_copy(
        update={"c": soil.c * strength, "k_c": soil.k_c * strength, "k_phi": soil.k_phi * strength}
    )


def make_slope_simulator(
    vehicle: VehicleConfig,
    soil_name: str,
    grade_heading_rad: float,
    slope_deg: float,
    sim: SimConfig,
    strength: float = 1.0,
) -> Simulator:
    """A simulator on a plane of ``slope_deg`` rising towards ``grade_heading_rad`` covered by
    ``soil_name``, its soil strength times ``strength``."""
    from skidsteer_env.terrain.ground import soil_name as canonical

    surface = PlaneSurface(math.tan(math.radians(slope_deg)), grade_heading_rad)
    s = Simulator(vehicle, sim, terrain=Terrain.uniform(surface, canonical(soil_name)))
    if strength != 1.0:
        s.set_soil_strength(strength)
    return s


def place_on_plane(s: Simulator, speed: float, yaw: float = 0.0) -> None:
    """Reset the vehicle at the origin heading ``yaw`` (rad) with its body lying on the plane
    under it (not level), moving forward along the plane at ``speed`` (m/s)."""
    import pybullet as pb
    from scipy.spatial.transform import Rotation

    s.reset(speed=speed, yaw=yaw)
    normal = s.surface.normal(np.zeros(1), np.zeros(1))[0]
    heading = np.array([math.cos(yaw), math.sin(yaw), 0.0])
    x_b = heading - heading.dot(normal) * normal
    x_b /= np.linalg.norm(x_b)
    rot = np.column_stack([x_b, np.cross(normal, x_b), normal])
    cfg = s.cfg
    static = cfg.total_mass * s.sim_cfg.gravity / 6.0 / cfg.tire.radial_stiffness
    origin = np.array([0.0, 0.0, float(s.surface.height(np.zeros(1), np.zeros(1))[0])])
    com = origin + rot @ (np.array([0.0, 0.0, cfg.tire.radius - static]) + s.body.cg)
    quat = Rotation.from_matrix(rot).as_quat().tolist()
    pb.resetBasePositionAndOrientation(s.body.body, com.tolist(), quat, physicsClientId=s.client)
    v = (rot @ np.array([speed, 0.0, 0.0])).tolist()
    pb.resetBaseVelocity(s.body.body, v, [0.0, 0.0, 0.0], physicsClientId=s.client)
    s.tires.reset()


def drive_on_plane(
    vehicle: VehicleConfig,
    soil_name: str,
    plane: tuple[float, float],
    speed: float,
    duration: float,
    controller: DriveCommand | Any,
    sim: SimConfig | None = None,
    strength: float = 1.0,
    *,
    friction: float = 1.0,
    soc: float | None = None,
) -> tuple[Any, dict, float]:
    """Start the vehicle at ``speed`` on a plane ``(rising towards heading rad, slope deg)`` of
    ``soil_name`` and drive it with ``controller`` (a command, or a function of the simulator
    called every 5 substeps) for ``duration`` s or until it overturns: ``(signals, energy,
    largest tilt from the plane in deg)``. ``friction``: hard-ground friction times;
    ``soc``: the battery's state of charge at the start (None: the pack's own)."""
    s = make_slope_simulator(vehicle, soil_name, plane[0], plane[1], sim or SimConfig(), strength)
    try:
        if friction != 1.0:
            s.set_friction_scale(friction)
        place_on_plane(s, speed)
        if soc is not None and s.power is not None:
            s.power.reset(soc=soc)
            s.reset_energy()
        s.start_recording()
        tilt = _Tilt()
        s.run(duration, controller, control_every=5, stop=HealthGuard(tilt))
        check_state(s)
        return s.signals(), s.energy(), tilt.max_deg
    finally:
        s.close()


def climb(
    vehicle: VehicleConfig,
    soil_name: str,
    slope_deg: float,
    speed: float = 1.0,
    duration: float = 4.0,
    sim: SimConfig | None = None,
    strength: float = 1.0,
    *,
    friction: float = 1.0,
    soc: float | None = None,
) -> dict[str, Any]:
    """Up a plane of ``slope_deg`` at ``speed`` (m/s) for ``duration`` s: speed made good,
    GO/NO-GO, what limited it, energy per km (module docstring); ``friction`` and ``soc`` as
    :func:`drive_on_plane`'s."""
    wheel = speed / vehicle.tire.radius
    command = DriveCommand.speeds(wheel, wheel)
    sig, energy, tilt = drive_on_plane(
        vehicle, soil_name, (0.0, slope_deg), speed, duration, command, sim, strength,
        friction=friction, soc=soc,
    )  # fmt: skip
    along = _along(sig, 0.0, slope_deg)
    return _reduce(sig, along, speed, energy, tilt, wheel) | {"event": "climb"}


def side_slope(
    vehicle: VehicleConfig,
    soil_name: str,
    slope_deg: float,
    speed: float = 1.0,
    duration: float = 4.0,
    sim: SimConfig | None = None,
    strength: float = 1.0,
) -> dict[str, Any]:
    """Across a plane of ``slope_deg`` (rising to the vehicle's left) at ``speed`` (m/s) for
    ``duration`` s, holding a straight path: speed made good, drift, GO/NO-GO."""
    wheel = speed / vehicle.tire.radius
    hold = _PathHold(wheel, speed, vehicle)
    sig, energy, tilt = drive_on_plane(
        vehicle, soil_name, (0.5 * math.pi, slope_deg), speed, duration, hold, sim, strength
    )
    drift = float(np.max(np.abs(sig["y_m"] - sig["y_m"][0])))
    out = _reduce(sig, _along(sig, 0.0, 0.0), speed, energy, tilt, wheel)
    out["drift_m"] = drift
    out["go"] = bool(out["go"] and drift <= SIDE_DRIFT_M)
    return out | {"event": "side-slope"}


def turn(
    vehicle: VehicleConfig,
    soil_name: str,
    speed: float = 3.0,
    duration: float = 4.0,
    sim: SimConfig | None = None,
    strength: float = 1.0,
) -> dict[str, Any]:
    """The tightest skid-steer turn at ``speed`` (m/s) on level ``soil_name``: the inner side's
    wheels held still, the outer ones at twice the speed (commanded radius half the track, mean
    wheel speed ``speed``), for ``duration`` s. Reduced to the turn's radius (speed of the
    reference point over the yaw rate) and the traction power at the wheels (sum of torque x
    spin), means over the last half. GO when the radius is at most :data:`TURN_RADIUS_TRACKS`
    tracks and the yaw rate at least :data:`TURN_YAW_FRACTION` of the commanded one (it keeps
    turning rather than digging in)."""
    command = DriveCommand.speeds(0.0, 2.0 * speed / vehicle.tire.radius)
    sig, _, _ = drive_on_plane(
        vehicle, soil_name, (0.0, 0.0), speed, duration, command, sim, strength
    )
    t = sig["time_s"]
    half = t >= t[0] + 0.5 * (t[-1] - t[0])
    track = 2.0 * abs(vehicle.roadarms["LF"].pivot[1])
    yaw_rate = float(np.mean(np.gradient(np.unwrap(np.radians(sig["yaw_deg"])), t)[half]))
    v = float(np.mean(np.hypot(np.gradient(sig["x_m"], t), np.gradient(sig["y_m"], t))[half]))
    wheels = [k.removesuffix("_torque_nm") for k in sig if k.endswith("_torque_nm")]
    wheels = [w for w in wheels if w.startswith("wheel_") and f"{w}_speed_rad_s" in sig]
    power = sum(sig[f"{w}_torque_nm"][half] * sig[f"{w}_speed_rad_s"][half] for w in wheels)
    asked = 2.0 * speed / track
    return {
        "event": "turn",
        "radius_m": v / abs(yaw_rate) if abs(yaw_rate) > 1e-6 else None,
        "commanded_radius_m": 0.5 * track,
        "yaw_rate_ratio": yaw_rate / asked,
        "speed_m_s": v,
        "power_kw": float(np.mean(power)) / 1000.0,
        "go": bool(
            yaw_rate >= TURN_YAW_FRACTION * asked and v <= TURN_RADIUS_TRACKS * track * yaw_rate
        ),
    }


class _PathHold:
    """Side wheel speeds that hold the line y = 0, heading 0: a proportional loop on the
    heading error and the lateral offset (gains in rad/s of wheel speed difference per rad and
    per m; a skid-steered vehicle steers by the side speed difference)."""

    def __init__(self, wheel: float, speed: float, cfg: VehicleConfig) -> None:
        self.wheel, self.speed = wheel, speed
        self.track = 2.0 * abs(cfg.roadarms["LF"].pivot[1])
        self.r = cfg.tire.radius

    def __call__(self, s: Simulator) -> DriveCommand:
        st = s.state
        yaw, y = float(st.rpy[2]), float(st.position[1])
        # yaw rate asked: turn back to the line within ~2 s (heading) and ~4 s (offset)
        yaw_rate = -(0.5 * yaw + 0.5 * math.atan2(y, 2.0 * max(self.speed, 0.5)))
        dw = yaw_rate * self.track / (2.0 * self.r)
        return DriveCommand.speeds(self.wheel - dw, self.wheel + dw)


class _Tilt:
    """Largest angle (deg) between the body's z axis and the plane's normal so far; as a stop
    predicate, true once it passes :data:`ROLLOVER_DEG` (the vehicle is overturning)."""

    def __init__(self) -> None:
        self.max_deg = 0.0

    def __call__(self, s: Simulator) -> bool:
        normal = s.surface.normal(np.zeros(1), np.zeros(1))[0]
        cos = float(np.clip(s.state.rotation[:, 2].dot(normal), -1.0, 1.0))
        self.max_deg = max(self.max_deg, math.degrees(math.acos(cos)))
        return self.max_deg > ROLLOVER_DEG


def _along(sig: Any, heading: float, slope_deg: float) -> np.ndarray:  # noqa: D103
    """Distance travelled along the path (m): the horizontal progress along ``heading`` over
    the cosine of the slope (the plane's own length)."""
    dx = sig["x_m"] - sig["x_m"][0]
    dy = sig["y_m"] - sig["y_m"][0]
    horizontal = math.cos(heading) * dx + math.sin(heading) * dy
    return horizontal / math.cos(math.radians(slope_deg))


def _reduce(
    sig: Any, along: np.ndarray, speed: float, energy: dict, tilt_deg: float, wheel: float
) -> dict[str, Any]:
    """Speed made good over the last half, GO, limit, slip, sinkage and energy per km;
    ``wheel`` the asked wheel speed (rad/s): the drive limits the run when the wheels turn
    slower than :data:`REACHED` of it, traction when they turn but the vehicle lags."""
    t = sig["time_s"]
    half = t >= t[0] + 0.5 * (t[-1] - t[0])
    span = float(t[half][-1] - t[half][0]) or 1e-9
    smg = float((along[half][-1] - along[half][0]) / span)
    wheels = [k for k in sig if k.startswith("wheel_") and k.endswith("_slip")]
    slip = float(np.mean([np.mean(np.abs(sig[k][half])) for k in wheels]))
    spins = [k for k in sig if k.startswith("wheel_") and k.endswith("_speed_rad_s")]
    spin = float(np.mean([np.mean(sig[k][half]) for k in spins]))
    sink = [k for k in sig if k.endswith("_sinkage_m")]
    sinkage = float(np.mean([np.mean(sig[k][half]) for k in sink])) if sink else 0.0
    overturned = tilt_deg > ROLLOVER_DEG
    go = smg >= GO_SPEED_FRACTION * speed and not overturned
    limit = "none" if smg >= REACHED * speed else "drive" if spin < REACHED * wheel else "traction"
    distance_km = max(float(along[-1] - along[0]), 0.0) / 1000.0
    used = energy.get("fuel_kwh", 0.0) + energy.get("battery_kwh", 0.0)
    return {
        "speed_made_good_m_s": max(smg, 0.0),
        "go": bool(go),
        "limit": limit,
        "mean_slip": slip,
        "wheel_speed_ratio": spin / wheel if wheel > 0.0 else None,
        "mean_sinkage_m": sinkage,
        "max_tilt_deg": tilt_deg,
        "overturned": bool(overturned),
        "energy_per_km_kwh": used / distance_km if distance_km > 1e-4 else None,
    }
