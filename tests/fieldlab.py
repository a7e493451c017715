"""Field tests made outside the model's effect library, logged like a test vehicle's logger.

:func:`make_field_test` drives the project's :class:`~skidsteer_env.sim.Simulator` through a
maneuver given as side wheel-speed targets (a drive controller updating at
:data:`CONTROL_HZ`, optionally switching to zero side torque: a coast) and adds *hidden*
effects implemented here, in forms that share no code and no force law with
:mod:`skidsteer_env.effects`:

* ``rolling_resistance`` (c, -): a force ``-c F_z tanh(v_x / 0.1 m/s)`` per wheel along the
  wheel's heading in the ground plane, applied with ``pb.applyExternalForce`` at the wheel
  centre (a drag on the hub: at the contact point the tire's own friction would cancel it; the
  effect library's ``rolling_resistance`` is a moment about each axle, or a force through it by
  its ``travel_share``, each applied through the model's own loads);
* ``drive_friction`` (T, N m): a Coulomb torque ``-T tanh(w / 0.5 rad/s)`` on each wheel about
  its axle with the reaction ``+T`` on its roadarm, ``pb.applyExternalTorque`` (the library
  uses joint torques);
* ``lateral_scrub`` (mu, -): an extra side force ``-mu F_z tanh(v_y / 0.05 m/s)`` per wheel at
  its contact point (the library scales the tire's lateral friction);
* ``aero_drag`` (C_d A, m^2): ``-1/2 rho C_d A |v| v`` on the chassis at its CG, horizontal,
  rho = 1.2 kg/m^3;
* ``payload`` ({mass_kg, x_m, y_m, z_m}, kg and m in the vehicle frame): a separate rigid box
  held to the chassis by a ``pb.createConstraint`` JOINT_FIXED (the library folds it into the
  chassis body);
* ``overrides`` ({dotted key: value}): parameters of the field vehicle the test does not state.

``F_z`` is the tire's normal load of the same substep (``sim.tires.view.fz``). The forces are
added in one place, :func:`_hook`, which wraps ``sim.loads.apply`` (PyBullet clears external
forces after every step, so they are applied after the model's own loads, before each step).

The logger samples at an odd, jittered rate, adds Gaussian noise per channel
(:data:`NOISE`, times ``noise``), drops ~1% of the cells, logs only what a test vehicle logs
(:data:`LOGGED`) and the commands at the times the controller changed them. The vehicle starts
at rest at an arbitrary pose (``start``) after a brakes-on settle until it stands still; the
test says only ``settle: true``, so its initial pose comes from the data.

``standing_drive`` (bool; on by default with a ``payload``): the field drive takes a wheel
creeping against its request (slower than :data:`CREEP_RAD_S`) as standing. The model's power
system takes such a request as braking, and with its regeneration faded its friction brake
holds the wheel; a rear payload's pitch on brake release locks its rear wheels for good that
way, and a skid turn's start differs for a moment (its clean twin 1.6 instead of 1.1).

The public names (:func:`make_field_test`, :data:`MANEUVERS`, :data:`HIDDEN_EFFECTS`) are
shared with other tests; keep them stable.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pybullet as pb
import yaml

from skidsteer_env.io import write_csv
from skidsteer_env.sim import Simulator
from skidsteer_env.vehicle.drive import DriveCommand
from skidsteer_env.wheels import WHEELS

CONTROL_HZ = 25.0  # the drive controller's update rate (commands held between updates)
# brakes-on rest before the logger's time 0: at least SETTLE_S, then until the chassis stands
# still (the bounce on the struts takes 2-3 s), as a test engineer waits before starting
SETTLE_S = 1.0
STILL_SPEED = 2e-3  # m/s
SETTLE_MAX_S = 5.0
AIR_DENSITY = 1.2  # kg/m^3
CREEP_RAD_S = 1e-2  # wheel rad/s (module docstring)
HIDDEN_EFFECTS = (
    "rolling_resistance",
    "drive_friction",
    "lateral_scrub",
    "aero_drag",
    "payload",
    "overrides",
    "standing_drive",
)
# per-channel noise sigma at noise=1 (the channel's unit): GNSS/INS and drive/BMS estimates
NOISE: dict[str, float] = {
    "x_m": 0.02, "y_m": 0.02, "yaw_deg": 0.1, "vx_m_s": 0.02, "yaw_rate_rad_s": 0.003,
    "ax_m_s2": 0.03, "ay_m_s2": 0.03, "roll_deg": 0.03, "pitch_deg": 0.03,
    **{f"motor_{w}_torque_nm": 2.0 for w in WHEELS.names},
    **{f"motor_{w}_speed_rad_s": 0.5 for w in WHEELS.names},
    "battery_current_a": 1.0, "battery_voltage_v": 0.2,
}  # fmt: skip
LOGGED = tuple(NOISE)

# A maneuver: (duration s, t -> ("side_speed", left, right) or ("coast",)) in wheel rad/s.
Maneuver = tuple[float, Callable[[float], tuple]]


def _ramp(t: float, t0: float, t1: float) -> float:
    return float(np.clip((t - t0) / (t1 - t0), 0.0, 1.0))


def _accel_coast(t: float) -> tuple:
    """Up to 10 rad/s (5 m/s) in 3 s, held to 5 s, then no torque (a coast)."""
    if t >= 5.0:
        return ("coast",)
    w = 10.0 * _ramp(t, 0.0, 3.0)
    return ("side_speed", w, w)


def _skid_turn(t: float) -> tuple:
    """Left forward, right back at 4 rad/s (ramped over 1 s): a turn on the spot."""
    w = 4.0 * _ramp(t, 0.0, 1.0)
    return ("side_speed", w, -w)


def _steady_circle(t: float) -> tuple:
    """8 and 5 rad/s (ramped over 2 s): a circle of about 6 m radius."""
    k = _ramp(t, 0.0, 2.0)
    return ("side_speed", 8.0 * k, 5.0 * k)


def _weave(t: float) -> tuple:
    """6 rad/s with a +-1.5 rad/s side difference at 0.25 Hz (after a 2 s ramp)."""
    k = _ramp(t, 0.0, 2.0)
    d = 1.5 * math.sin(2.0 * math.pi * 0.25 * max(t - 2.0, 0.0))
    return ("side_speed", k * (6.0 + d), k * (6.0 - d))


MANEUVERS: dict[str, Maneuver] = {
    "accel_coast": (10.0, _accel_coast),
    "skid_turn": (8.0, _skid_turn),
    "steady_circle": (12.0, _steady_circle),
    "weave": (12.0, _weave),
}


def make_field_test(
    folder: str | Path,
    maneuver: str,
    hidden: dict[str, Any] | None = None,
    seed: int = 0,
    noise: float = 1.0,
    rate_hz: float = 47.3,
    duration_s: float | None = None,
    dropout: float = 0.01,
    jitter: float = 0.2,
    start: tuple[float, float, float] = (3.0, -2.0, 20.0),
    terrain: str = "asphalt",
    vehicle: str = "prototype",
    name: str | None = None,
) -> Path:
    """Run ``maneuver`` (a :data:`MANEUVERS` key) with the ``hidden`` effects
    (:data:`HIDDEN_EFFECTS` keys; none: the clean twin) and write the logged test into
    ``folder`` (test.yaml and signals.csv); return ``folder``. ``start`` is (x m, y m, yaw deg),
    ``rate_hz`` the logger's mean rate (each period jittered by +-``jitter`` of itself)."""
    hidden = dict(hidden or {})
    unknown = set(hidden) - set(HIDDEN_EFFECTS)
    if unknown:
        raise ValueError(f"unknown hidden effects {sorted(unknown)}; known: {HIDDEN_EFFECTS}")
    length, plan = MANEUVERS[maneuver]
    duration = float(duration_s or length)
    rng = np.random.default_rng(seed)
    times = _sample_times(duration, rate_hz, jitter, rng)
    truth, commands = _run(vehicle, terrain, hidden, plan, duration, times, start)
    columns = {"time_s": times}
    for ch in LOGGED:
        v = truth[ch] + rng.normal(0.0, noise * NOISE[ch], len(times))
        v[rng.random(len(times)) < dropout] = np.nan
        columns[ch] = v
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    _write(folder, columns, commands, name or f"{maneuver}-{seed}", terrain, vehicle)
    return folder


def _sample_times(duration: float, rate_hz: float, jitter: float, rng) -> np.ndarray:
    """The logger's sample times in [0, duration]: periods 1/rate jittered by +-jitter."""
    n = int(duration * rate_hz * 1.5) + 10
    steps = (1.0 + rng.uniform(-jitter, jitter, n)) / rate_hz
    t = np.concatenate([[rng.uniform(0.0, 0.5 / rate_hz)], steps]).cumsum()
    return t[t <= duration]


def _command(step: tuple) -> DriveCommand:
    if step[0] == "coast":
        return DriveCommand(wheel_torque=np.zeros(WHEELS.count), brake_torque=0.0)
    return DriveCommand.speeds(step[1], step[2])


def _run(vehicle, terrain, hidden, plan, duration, times, start):
    """(true signals at ``times``, controller command log) of the field vehicle."""
    with Simulator(vehicle, terrain=terrain, overrides=hidden.get("overrides")) as sim:
        payload = _Payload(sim, hidden["payload"]) if "payload" in hidden else None
        _hook(sim, hidden)
        x, y, yaw = start
        sim.reset(x=x, y=y, yaw=math.radians(yaw))
        if payload is not None:
            payload.place()
        _stand_still(sim)
        dt, n = sim.dt, int(round(duration / sim.dt))
        k = np.floor(times / dt + 1e-9).astype(np.int64)
        record = set(np.clip(np.concatenate([k, k + 1]), 1, n).tolist())
        sim.start_recording(at_log_rate=False)
        log: list[tuple[float, tuple]] = []
        every = max(1, round(1.0 / (CONTROL_HZ * dt)))
        for step in range(n):
            if step % every == 0:
                want = plan(step * dt)
                if not log or log[-1][1] != want:
                    log.append((step * dt, want))
                    sim.command = _command(want)
            sim.advance()
            if step + 1 in record:
                sim.record_now()
        rec = sim.signals()
    return _at(rec, times), log


def _stand_still(sim: Simulator) -> None:
    """Brakes on for SETTLE_S, then in quarter seconds until the chassis and roadarms are
    still (or SETTLE_MAX_S)."""
    sim.settle(SETTLE_S)
    done = SETTLE_S
    while done < SETTLE_MAX_S:
        s = sim.state
        arms = float(np.max(np.abs(s.arm_rate)))
        if np.linalg.norm(s.velocity_body) < STILL_SPEED and arms < 1.5 * STILL_SPEED:
            return
        sim.settle(0.25)
        done += 0.25


def _at(rec: dict[str, np.ndarray], times: np.ndarray) -> dict[str, np.ndarray]:
    """The logged channels linearly interpolated at ``times`` (yaw through its unwrapped twin)."""
    t = rec["time_s"]
    out = {ch: np.interp(times, t, rec[ch]) for ch in LOGGED if ch != "yaw_deg"}
    out["yaw_deg"] = (np.interp(times, t, rec["yaw_unwrapped_deg"]) + 180.0) % 360.0 - 180.0
    return out


def _hook(sim: Simulator, hidden: dict[str, Any]) -> None:
    """Add the hidden forces after the model's own loads, every substep, and the standing drive
    (module docstring)."""
    # the field vehicle runs its force elements one by one (the simulator's element loop, bit
    # for bit its compiled core step): the hooks below wrap the elements' calls
    sim.run_elements_one_by_one()
    if sim.power is not None and hidden.get("standing_drive", "payload" in hidden):
        step = sim.power.step

        def drive(request: np.ndarray, speed: np.ndarray, dt: float):
            creeping = (np.abs(speed) < CREEP_RAD_S) & (request * speed < 0.0)
            return step(request, np.where(creeping, 0.0, speed), dt)

        sim.power.step = drive
    forces = [f for f in (_wheel_forces(sim, hidden), _drag(sim, hidden)) if f is not None]
    torques = _friction(sim, hidden)
    if torques is not None:
        forces.append(torques)
    if not forces:
        return
    original = sim.loads.apply

    def apply(wheels: np.ndarray) -> None:
        original(wheels)
        for add in forces:
            add()

    sim.loads.apply = apply


def _ground_frame(st, i: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(heading, left, normal) unit vectors of wheel ``i`` in the ground plane, world frame."""
    n = np.asarray(st.ground_normal[i], dtype=float)
    fwd = st.rot[:, 0] - np.dot(st.rot[:, 0], n) * n
    fwd /= np.linalg.norm(fwd)
    return fwd, np.cross(n, fwd), n


def _wheel_forces(sim: Simulator, hidden: dict[str, Any]) -> Callable[[], None] | None:
    c_rr = float(hidden.get("rolling_resistance", 0.0))
    mu = float(hidden.get("lateral_scrub", 0.0))
    if c_rr == 0.0 and mu == 0.0:
        return None
    body, cid, links = sim.body.body, sim.client, list(sim.body.wheel_joints)
    radius = sim.cfg.tire.radius

    def add() -> None:
        st, fz = sim.st, sim.tires.view.fz
        for i, link in enumerate(links):
            fwd, left, n = _ground_frame(st, i)
            v = np.asarray(st.wheel_velocity[i], dtype=float)
            centre = np.asarray(st.centre[i], dtype=float)
            drag = -c_rr * fz[i] * math.tanh(np.dot(v, fwd) / 0.1) * fwd
            scrub = -mu * fz[i] * math.tanh(np.dot(v, left) / 0.05) * left
            for f, point in ((drag, centre), (scrub, centre - radius * n)):
                pb.applyExternalForce(body, link, f.tolist(), point.tolist(), pb.WORLD_FRAME, cid)

    return add


def _drag(sim: Simulator, hidden: dict[str, Any]) -> Callable[[], None] | None:
    cd_a = float(hidden.get("aero_drag", 0.0))
    if cd_a == 0.0:
        return None
    body, cid = sim.body.body, sim.client

    def add() -> None:
        v = np.array(sim.st.lin, dtype=float)
        v[2] = 0.0
        f = -0.5 * AIR_DENSITY * cd_a * np.linalg.norm(v) * v
        pb.applyExternalForce(body, -1, f.tolist(), sim.st.com.tolist(), pb.WORLD_FRAME, cid)

    return add


def _friction(sim: Simulator, hidden: dict[str, Any]) -> Callable[[], None] | None:
    torque = float(hidden.get("drive_friction", 0.0))
    if torque == 0.0:
        return None
    body, cid, links = sim.body.body, sim.client, list(sim.body.wheel_joints)
    parents = [pb.getJointInfo(body, j, physicsClientId=cid)[16] for j in links]

    def add() -> None:
        st = sim.st
        for i, (link, parent) in enumerate(zip(links, parents, strict=True)):
            axle = np.asarray(st.axle[i], dtype=float)
            m = -torque * math.tanh(st.spin_rate[i] / 0.5) * axle
            pb.applyExternalTorque(body, link, m.tolist(), pb.WORLD_FRAME, cid)
            pb.applyExternalTorque(body, parent, (-m).tolist(), pb.WORLD_FRAME, cid)

    return add


class _Payload:
    """A box body fixed to the chassis at a vehicle-frame point (module docstring)."""

    def __init__(self, sim: Simulator, spec: dict[str, float]) -> None:
        self.sim, cid = sim, sim.client
        mass = float(spec["mass_kg"])
        where = np.array([spec.get("x_m", 0.0), spec.get("y_m", 0.0), spec.get("z_m", 0.5)])
        self.offset = where - np.asarray(sim.body.cg, dtype=float)  # from the chassis CG
        shape = pb.createCollisionShape(pb.GEOM_BOX, halfExtents=[0.5, 0.5, 0.3],
                                        physicsClientId=cid)  # fmt: skip
        self.id = pb.createMultiBody(mass, shape, -1, [0, 0, 5], physicsClientId=cid)
        pb.setCollisionFilterGroupMask(self.id, -1, 0, 0, physicsClientId=cid)
        c = pb.createConstraint(sim.body.body, -1, self.id, -1, pb.JOINT_FIXED, [0, 0, 0],
                                self.offset.tolist(), [0, 0, 0], physicsClientId=cid)  # fmt: skip
        pb.changeConstraint(c, maxForce=1e8, physicsClientId=cid)

    def place(self) -> None:
        """Put the box where the constraint holds it, moving with the chassis."""
        cid, chassis = self.sim.client, self.sim.body.body
        com, quat = pb.getBasePositionAndOrientation(chassis, physicsClientId=cid)
        lin, _ = pb.getBaseVelocity(chassis, physicsClientId=cid)
        rot = np.array(pb.getMatrixFromQuaternion(quat)).reshape(3, 3)
        pb.resetBasePositionAndOrientation(self.id, (np.array(com) + rot @ self.offset).tolist(),
                                           quat, physicsClientId=cid)  # fmt: skip
        pb.resetBaseVelocity(self.id, lin, [0, 0, 0], physicsClientId=cid)


def _write(folder: Path, columns, commands, name: str, terrain: str, vehicle: str) -> None:
    """signals.csv (logged channels and the controller's command rows) and test.yaml."""
    from skidsteer_env.runfile.commands import EXACT_COLUMNS
    from skidsteer_env.runfile.record import merge_commands

    names = ("time_s", "cmd_left_speed_rad_s", "cmd_right_speed_rad_s", "cmd_left_torque_nm",
             "cmd_right_torque_nm", "cmd_brake_nm")  # fmt: skip
    inputs: list[dict[str, Any]] = []
    cmd: dict[str, list[float]] = {k: [] for k in names}
    for t, step in commands:
        kind = "side_torque" if step[0] == "coast" else "side_speed"
        if not inputs or inputs[-1]["kind"] != kind:
            inputs.append({"kind": kind, "from_s": float(t)})
        speed = (np.nan, np.nan) if kind == "side_torque" else step[1:]
        torque = (0.0, 0.0) if kind == "side_torque" else (np.nan, np.nan)
        for key, value in zip(list(cmd), (t, *speed, *torque, 0.0), strict=True):
            cmd[key].append(value)
    cmd = {k: np.array(v, dtype=float) for k, v in cmd.items()}
    if len(inputs) == 1:
        cmd = {k: v for k, v in cmd.items() if "torque" not in k}
    write_csv(folder / "signals.csv", merge_commands(columns, cmd), exact=EXACT_COLUMNS)
    spec = {
        "name": name,
        "vehicle": vehicle,
        "terrain": terrain,
        "settle": True,
        "inputs": inputs[0]["kind"] if len(inputs) == 1 else inputs,
        "interpolation": "hold",
    }
    (folder / "test.yaml").write_text(yaml.safe_dump(spec, sort_keys=False))
