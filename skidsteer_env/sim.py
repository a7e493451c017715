"""The Simulator: composes multibody, terrain, tires, suspension, drive and aero, and records.

One physics substep (DESIGN.md, data flow): one batched PyBullet state query; terrain height and
normal under the six wheels; tire forces at the contact points; strut and bump-stop torques;
wheel torques and brakes; drag; apply everything (PyBullet clears external forces after every
step, so they are applied before every substep); ``stepSimulation``; record at the log rate.
All wheel computations are arrays over the six wheels LF LM LR RF RM RR.
"""

from __future__ import annotations

import contextlib
import math
import os
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass
from itertools import chain
from operator import itemgetter
from typing import Any

import numpy as np
import pybullet as pb

from skidsteer_env.config import SimConfig, VehicleConfig, load_vehicle, with_overrides
from skidsteer_env.config.vehicle import WHEEL_NAMES
from skidsteer_env.energy import EnergyLedger, close_step, mechanical_energy, open_step
from skidsteer_env.errors import SkidSteerError
from skidsteer_env.power.system import PowerSystem
from skidsteer_env.terrain.composite import Terrain
from skidsteer_env.terrain.ground import GroundModel, as_terrain
from skidsteer_env.terrain.surface import Surface
from skidsteer_env.vehicle.drive import DriveCommand, WheelDrive
from skidsteer_env.vehicle.kinematics import chain_geometry, joint_torques, wheel_kinematics
from skidsteer_env.vehicle.multibody import VehicleBody, build_vehicle
from skidsteer_env.vehicle.suspension import Suspension, SuspensionForces
from skidsteer_env.vehicle.tire import TireModel, TireOutput

_JOINT_FIELDS = itemgetter(0, 1, 3)  # getJointStates: position, velocity, applied torque

IDLE = DriveCommand()
_NO_BRAKES = np.zeros(6).tobytes()


@dataclass
class VehicleState:
    """Kinematic state after the last substep (world frame unless named body)."""

    time: float
    position: np.ndarray  # reference point (vehicle-frame origin), m
    rotation: np.ndarray  # body-to-world rotation matrix (3, 3)
    rpy: np.ndarray  # roll, pitch, yaw (rad), Z-Y-X convention
    velocity_body: np.ndarray  # CG velocity in the body frame, m/s
    omega_body: np.ndarray  # body angular velocity (p, q, r), rad/s
    accel_body: np.ndarray  # CG acceleration in the body frame, m/s^2
    arm_angle: np.ndarray  # roadarm joint angles from design, rad (6,)
    arm_rate: np.ndarray  # rad/s (6,)
    wheel_speed: np.ndarray  # spin relative to the roadarm, rad/s (6,)

    @property
    def speed(self) -> float:
        """Forward speed of the CG, m/s."""
        return float(self.velocity_body[0])


class Simulator:
    """A vehicle on a terrain, stepped at ``sim.time_step``.

    Parameters
    ----------
    vehicle: a :class:`VehicleConfig`, a vehicle name or a YAML path.
    sim: numerical settings (default :class:`SimConfig`).
    terrain: a Terrain (surface and soil map), a bare surface (asphalt), or a soil name
        (``"sand"``: a flat plane of it); default the flat asphalt plane.
    overrides: dotted overrides applied to the vehicle (``{"chassis.mass": 9500}``).
    gui: open the PyBullet GUI instead of the headless DIRECT connection.
    """

    def __init__(
        self,
        vehicle: VehicleConfig | str = "prototype",
        sim: SimConfig | None = None,
        terrain: Terrain | Surface | str | None = None,
        overrides: Mapping[str, Any] | Iterable[str] | None = None,
        gui: bool = False,
    ) -> None:
        if isinstance(vehicle, VehicleConfig):
            cfg = with_overrides(vehicle, overrides) if overrides else vehicle
        else:
            cfg = load_vehicle(vehicle, overrides)
        self.cfg = cfg
        self.sim_cfg = sim or SimConfig()
        self.terrain = as_terrain(terrain)
        self.surface = self.terrain.surface
        self.ground_model = GroundModel(self.terrain, cfg.tire)
        self.dt = self.sim_cfg.time_step
        if gui and not os.environ.get("DISPLAY"):
            raise SkidSteerError(
                "the PyBullet GUI needs a display and DISPLAY is not set "
                "(headless: use render_mode='rgb_array', or run under xvfb-run)"
            )
        self.client = pb.connect(pb.GUI if gui else pb.DIRECT)
        pb.setTimeStep(self.dt, physicsClientId=self.client)
        pb.setGravity(0.0, 0.0, -self.sim_cfg.gravity, physicsClientId=self.client)
        pb.setPhysicsEngineParameter(
            numSolverIterations=self.sim_cfg.solver_iterations,
            deterministicOverlappingPairs=1,
            physicsClientId=self.client,
        )
        self.ground = self.terrain.build_pybullet(self.client)
        self.power: PowerSystem | None = None
        if cfg.power is not None:
            self.power = PowerSystem(
                cfg.power,
                gear_ratio=cfg.drive.gear_ratio,
                brake_max_torque_nm=cfg.drive.max_brake_torque,
            )
        extra = self.power.reflected_inertia_kg_m2 if self.power is not None else 0.0
        self._regen_fade_start = cfg.power.brakes.regen_fade_start_rad_s if cfg.power else 0.0
        self.body: VehicleBody = build_vehicle(self.client, cfg, extra_spin_inertia=extra)
        self.ledger = EnergyLedger()
        self.tires = TireModel(cfg.tire)
        self._attach_ground()
        self.suspension = Suspension(cfg, self.body.arm_dirs)
        self.drive = WheelDrive(cfg.drive)
        self.log_every = max(1, round(1.0 / (self.sim_cfg.log_rate * self.dt)))
        self._joints = list(self.body.all_joints)
        self._wheels = list(self.body.wheel_joints)
        lengths = [cfg.roadarms[name].length for name in WHEEL_NAMES]
        self._chain = chain_geometry(self.body.pivots, self.body.cg, self.body.arm_dirs, lengths)
        self._brake = np.full(6, -1.0)
        self._brake_key = self._brake.tobytes()
        self.command = IDLE
        self.recorder = Recorder()
        self.recording = False
        # callables returning extra named floats for each recorded row (e.g. a driver's errors)
        self.signal_hooks: list[Callable[[], dict[str, float]]] = []
        self.time = 0.0
        self.substeps = 0
        self.tire_out: TireOutput | None = None
        self.susp_out: SuspensionForces | None = None
        self.wheel_torque = np.zeros(6)
        self.brake_applied = np.zeros(6)
        self._lin = self._prev_lin = None
        self._state: VehicleState | None = None
        self._last_command: DriveCommand | None = None
        self._fixed_torque: np.ndarray | None = None
        self._joint_torque = np.zeros(12)
        aero = cfg.aero
        self._aero_k = 0.5 * aero.air_density * aero.cd_a
        self._cop_from_com = tuple((np.asarray(aero.centre_of_pressure) - self.body.cg).tolist())
        self.drag = (0.0, 0.0, 0.0)
        self.reset()

    # ------------------------------------------------------------------ setup
    def close(self) -> None:
        """Disconnect the PyBullet client."""
        if self.client is not None and pb.isConnected(self.client):
            pb.disconnect(self.client)
        self.client = None

    def __enter__(self) -> Simulator:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def __del__(self) -> None:
        with contextlib.suppress(Exception):
            self.close()

    def set_terrain(self, terrain: Terrain | Surface | str | None) -> None:
        """Replace the ground (its PyBullet body is removed, so repeated swaps do not grow the
        world); takes effect from the next :meth:`reset`."""
        pb.removeBody(self.ground, physicsClientId=self.client)
        self.terrain = as_terrain(terrain)
        self.surface = self.terrain.surface
        self.ground = self.terrain.build_pybullet(self.client)
        strength = self.ground_model.soil_strength  # a new ground keeps the soil strength
        self.ground_model = GroundModel(self.terrain, self.cfg.tire, soil_strength=strength)
        self._attach_ground()

    def set_soil_strength(self, strength: float) -> None:
        """Scale the cohesion and Bekker moduli of every soft soil under the vehicle by
        ``strength`` (1: the library soils); takes effect from the next substep."""
        if strength != self.ground_model.soil_strength:
            self.ground_model = GroundModel(self.terrain, self.cfg.tire, soil_strength=strength)
            self._attach_ground()

    def _attach_ground(self) -> None:
        """Point the tire kernel at the ground model's tables and per-wheel arrays (which the
        ground model refreshes in place)."""
        ground = self.ground_model
        if ground.tables is not None:
            self.tires.set_soil_tables(ground.tables)
        self.tires.soft = ground.soft
        self.tires.soil_index = ground.soil_index
        self.tires.rolling_resistance = ground.rolling

    def reset(
        self,
        seed: int | None = None,
        x: float = 0.0,
        y: float = 0.0,
        yaw: float = 0.0,
        speed: float = 0.0,
    ) -> VehicleState:
        """Place the vehicle at ride height over (x, y) heading ``yaw`` (rad), moving forward at
        ``speed`` (m/s) with wheels rolling; clears recorded signals. ``seed`` is stored for
        components that draw random numbers (default: ``sim.seed``)."""
        self.seed = self.sim_cfg.seed if seed is None else int(seed)
        self.rng = np.random.default_rng(self.seed)
        cfg = self.cfg
        static = cfg.total_mass * self.sim_cfg.gravity / 6.0 / cfg.tire.radial_stiffness
        h = float(self.surface.height(np.array([x]), np.array([y]))[0])
        z = h + cfg.tire.radius - static
        rot = np.array(pb.getMatrixFromQuaternion(pb.getQuaternionFromEuler([0, 0, yaw]))).reshape(
            3, 3
        )
        com = np.array([x, y, z]) + rot @ self.body.cg
        quat = pb.getQuaternionFromEuler([0.0, 0.0, yaw])
        pb.resetBasePositionAndOrientation(
            self.body.body, com.tolist(), quat, physicsClientId=self.client
        )
        v = rot @ np.array([speed, 0.0, 0.0])
        pb.resetBaseVelocity(
            self.body.body, v.tolist(), [0.0, 0.0, 0.0], physicsClientId=self.client
        )
        spin = speed / (cfg.tire.radius - static / 3.0)
        for j in self.body.arm_joints:
            pb.resetJointState(self.body.body, j, 0.0, 0.0, physicsClientId=self.client)
        for j in self.body.wheel_joints:
            pb.resetJointState(self.body.body, j, 0.0, spin, physicsClientId=self.client)
        self.tires.reset()
        self.drive.reset()
        if self.power is not None:
            self.power.reset()
        self._command_brake = np.zeros(6)
        self._braking = False
        self._brakes_released = False
        self._brake[:] = -1.0
        self._brake_key = self._brake.tobytes()
        self._set_brakes(np.zeros(6))
        self.command = IDLE
        self.time = 0.0
        self.substeps = 0
        self.recorder = Recorder()
        self._lin = None
        self._last_command = None
        self._query()
        self.reset_energy()
        return self.state

    # ------------------------------------------------------------------ stepping
    def step(self, command: DriveCommand | None = None, n: int = 1) -> VehicleState:
        """Advance ``n`` substeps holding ``command`` (default: the last command)."""
        if command is not None:
            self.command = command
        for _ in range(n):
            self._substep()
        return self.state

    def run(
        self,
        duration: float,
        controller: DriveCommand | Callable[[Simulator], DriveCommand] | None = None,
        control_every: int = 1,
        stop: Callable[[Simulator], bool] | None = None,
    ) -> VehicleState:
        """Run for ``duration`` s; ``controller`` is a fixed command or a function of the
        simulator called every ``control_every`` substeps; ``stop`` ends the run early."""
        steps = int(round(duration / self.dt))
        for i in range(steps):
            if callable(controller) and i % control_every == 0:
                self.command = controller(self)
            elif isinstance(controller, DriveCommand):
                self.command = controller
            self._substep()
            if stop is not None and stop(self):
                break
        return self.state

    def settle(self, duration: float = 1.0, brake_torque: float | None = None) -> VehicleState:
        """Let the vehicle come to rest, brakes on, without recording; then time restarts at 0."""
        brake = self.cfg.drive.max_brake_torque if brake_torque is None else brake_torque
        was = self.recording
        self.recording = False
        self.run(duration, DriveCommand(brake_torque=brake))
        self.recording = was
        self.time = 0.0
        self.substeps = 0
        return self.state

    def start_recording(self) -> None:
        """Record signals (at the log rate) and energy flows from now on."""
        self.recording = True
        self.recorder = Recorder()
        self.reset_energy()
        self._record()

    def _elastic(self) -> tuple[float, float]:
        """Elastic energy (J) in the tires and in the struts and stops, in the current state
        (the tire model is evaluated with a zero time step, which leaves its states alone)."""
        self._query()
        c = self._centre
        h, n = self.surface.height_and_normal(c[:, 0], c[:, 1])
        tire = self.tires.compute(
            c, self._wvel, self._womega, self._rot[:, 1], h, n, self.ground_model.friction, 0.0
        )
        tire_energy = float(tire.spring_energy.sum())
        susp = self.suspension.forces(self._q, self._qd[:6])
        return tire_energy, float(susp.spring_energy.sum())

    def reset_energy(self) -> None:
        """Start the energy ledgers (vehicle and power system) from the current state."""
        mech = mechanical_energy(self.client, self.body.body, self.sim_cfg.gravity)
        self.ledger.reset(mech, self._elastic())
        self._last_command = None  # the next substep recomputes actuation from a fresh query
        self._power_energy0 = self.power.energy() if self.power is not None else None

    def energy(self) -> dict:
        """Where the energy went since the ledger started (the summaries' ``energy`` block)."""
        self._query()
        self._close_step()
        mech = mechanical_energy(self.client, self.body.body, self.sim_cfg.gravity)
        power = None
        if self.power is not None:
            power = _ledger_difference(self.power.energy(), self._power_energy0)
        return self.ledger.summary(mech, self._elastic(), power)

    def _set_brakes(self, brake: np.ndarray) -> None:
        key = brake.tobytes()  # called every substep: a cheap exact comparison
        if key == self._brake_key:
            return
        released = key == _NO_BRAKES
        if released and self._brakes_released:
            return
        self._brakes_released = released
        self._brake_key = key
        self._brake = brake.copy()
        pb.setJointMotorControlArray(
            self.body.body,
            self._wheels,
            pb.VELOCITY_CONTROL,
            targetVelocities=[0.0] * 6,
            forces=brake.tolist(),
            physicsClientId=self.client,
        )

    def _query(self) -> None:
        """One batched PyBullet read of everything a substep needs (the hot path)."""
        # (positional client ids: PyBullet parses keywords at ~0.5 us a call)
        body, cid = self.body.body, self.client
        self._com, self._quat = pb.getBasePositionAndOrientation(body, cid)
        self._prev_lin = self._lin
        self._lin, self._ang = pb.getBaseVelocity(body, cid)
        joints = pb.getJointStates(body, self._joints, cid)
        # flattened straight from PyBullet's tuples (about half the cost of per-row tuples)
        n = len(joints)
        flat = chain.from_iterable(map(_JOINT_FIELDS, joints))
        pos_vel = np.fromiter(flat, float, 3 * n).reshape(n, 3)
        self._q, self._qd = pos_vel[:6, 0], pos_vel[:, 1]
        # Friction brakes are PyBullet's velocity motors; their reported torque means something
        # only while they have a capacity.
        self._brake_torque = pos_vel[6:, 2]
        # PyBullet keeps each link's world transform from before the last step until forward
        # kinematics runs; applyExternalForce maps world points and forces through it, so a
        # stale transform (a wheel spun by w dt since) puts every tire force in the wrong place.
        # One link's query with computeForwardKinematics=1 refreshes the whole body.
        pb.getLinkState(body, self._wheels[0], 0, 1, cid)  # computeForwardKinematics=1
        # wheel centres and velocities from the chain's kinematics: what getLinkStates with
        # computeForwardKinematics=1 returns, for a fraction of its cost
        self._rot, self._centre = np.empty((3, 3)), np.empty((6, 3))
        self._wvel, self._womega = np.empty((6, 3)), np.empty((6, 3))
        wheel_kinematics(
            self._com, self._quat, self._lin, self._ang, self._q, self._qd, *self._chain,
            self._rot, self._centre, self._wvel, self._womega,
        )  # fmt: skip
        self._state = None

    @property
    def state(self) -> VehicleState:
        """Kinematic state at the current time (built on demand from the last query)."""
        if self._state is None:
            self._state = self._make_state()
        return self._state

    def _make_state(self) -> VehicleState:
        rot = self._rot
        rt = rot.T
        vel = np.array(self._lin)
        if self._prev_lin is None:
            accel = np.zeros(3)
        else:
            accel = rt @ ((vel - np.array(self._prev_lin)) / self.dt)
        return VehicleState(
            time=self.time,
            position=np.array(self._com) - rot @ self.body.cg,
            rotation=rot,
            rpy=np.array(pb.getEulerFromQuaternion(self._quat)),
            velocity_body=rt @ vel,
            omega_body=rt @ np.array(self._ang),
            accel_body=accel,
            arm_angle=self._q.copy(),
            arm_rate=self._qd[:6].copy(),
            wheel_speed=self._qd[6:].copy(),
        )

    def _actuation(self, wheel_speed: np.ndarray) -> np.ndarray:
        """Wheel torques (6,) for this substep; sets the friction-brake capacities."""
        cmd = self.command
        if cmd is not self._last_command:
            self._last_command = cmd
            self._command_brake = self.drive.brakes(cmd)
            self._braking = bool(self._command_brake.any())
            if cmd.wheel_torque is not None or cmd.side_speed is None:
                self._fixed_torque = self.drive.torques(cmd, wheel_speed, self.dt)
            else:
                self._fixed_torque = None
            if self.power is None:
                self._set_brakes(self._command_brake)
        if self._fixed_torque is not None:
            request = self._fixed_torque
        else:
            request = self.drive.torques(cmd, wheel_speed, self.dt)
        if self.power is None:
            return request
        # A brake command is a braking torque request against each wheel's rotation: the power
        # system regenerates what it can and returns the friction share; near standstill (below
        # the regeneration fade) the friction brakes hold the full command.
        brake = self._command_brake
        if self._braking:
            request = request - np.sign(wheel_speed) * brake
        out = self.power.step(request, wheel_speed, self.dt)
        friction = out.brake_torque_request_nm
        if self._braking:
            slow = np.abs(wheel_speed) < self._regen_fade_start
            friction = np.maximum(friction, np.where(slow, brake, 0.0))
        self._set_brakes(friction)
        return out.wheel_torque_nm

    def _close_step(self) -> None:
        """Book the last substep's work (see ``energy.close_step``) after a fresh query."""
        led = self.ledger
        if led.open:
            close_step(
                led.buffer, self._qd, self._wvel, self._womega, self._rot[:, 1], self._lin,
                self._brake_torque, self._brake > 0.0, self.dt, led.totals,
            )  # fmt: skip
            led.open = False

    def _substep(self) -> None:
        self._query()
        self._close_step()
        rot = self._rot
        centre = self._centre
        h, n = self.surface.height_and_normal(centre[:, 0], centre[:, 1])
        ground = self.ground_model
        ground.update(centre[:, 0], centre[:, 1])
        tire = self.tires.compute(
            centre, self._wvel, self._womega, rot[:, 1], h, n, ground.friction, self.dt
        )
        susp = self.suspension.forces(self._q, self._qd[:6])
        torque = self._actuation(self._qd[6:])
        body, cid = self.body.body, self.client
        apply_force, world = pb.applyExternalForce, pb.WORLD_FRAME
        for link, force, point in zip(
            self._wheels, tire.force.tolist(), tire.point.tolist(), strict=True
        ):
            apply_force(body, link, force, point, world, cid)
        # The soil's moment M_i about each axle beyond that of its forces (0 on hard ground): a
        # couple on the wheel alone. Every axle is the chassis y axis, so it is applied as the
        # wheel joint torque +M_i (-M_i on the arm), the arm joint torque +M_i (-M_i on the
        # chassis) and sum(M_i) on the chassis: one PyBullet call instead of six external torques.
        total = joint_torques(susp.torque, torque, tire.moment, self._joint_torque)
        if total != 0.0:
            couple = (total * rot[0, 1], total * rot[1, 1], total * rot[2, 1])
            pb.applyExternalTorque(body, -1, couple, world, cid)
        if self._aero_k > 0.0:
            vx, vy, vz = self._lin
            k = -self._aero_k * math.sqrt(vx * vx + vy * vy + vz * vz)
            cx, cy, cz = self._com
            ox, oy, oz = self._cop_from_com
            cop = (
                cx + rot[0, 0] * ox + rot[0, 1] * oy + rot[0, 2] * oz,
                cy + rot[1, 0] * ox + rot[1, 1] * oy + rot[1, 2] * oz,
                cz + rot[2, 0] * ox + rot[2, 1] * oy + rot[2, 2] * oz,
            )
            self.drag = (k * vx, k * vy, k * vz)
            apply_force(body, -1, self.drag, cop, world, cid)
        pb.setJointMotorControlArray(
            body,
            self._joints,
            pb.TORQUE_CONTROL,
            forces=self._joint_torque.tolist(),
            physicsClientId=cid,
        )
        pb.stepSimulation(cid)
        open_step(
            torque, tire.force, tire.point, self._centre, tire.moment, susp.torque, self._qd,
            self.drag, self._lin, float(tire.ground_power.sum()),
            self.ledger.buffer,
        )  # fmt: skip
        self.ledger.open = True
        self.tire_out, self.susp_out, self.wheel_torque = tire, susp, torque
        self.time += self.dt
        self.substeps += 1
        if self.recording and self.substeps % self.log_every == 0:
            self._query()
            self._record()

    # ------------------------------------------------------------------ signals
    def _record(self) -> None:
        if self.tire_out is None:
            return
        s, t, sp = self.state, self.tire_out, self.susp_out
        row: dict[str, float] = {
            "time_s": self.time,
            "x_m": s.position[0],
            "y_m": s.position[1],
            "z_m": s.position[2],
            "roll_deg": math.degrees(s.rpy[0]),
            "pitch_deg": math.degrees(s.rpy[1]),
            "yaw_deg": math.degrees(s.rpy[2]),
            "roll_rate_rad_s": s.omega_body[0],
            "pitch_rate_rad_s": s.omega_body[1],
            "yaw_rate_rad_s": s.omega_body[2],
            "vx_m_s": s.velocity_body[0],
            "vy_m_s": s.velocity_body[1],
            "vz_m_s": s.velocity_body[2],
            "ax_m_s2": s.accel_body[0],
            "ay_m_s2": s.accel_body[1],
            "az_m_s2": s.accel_body[2],
        }
        ratio = self.cfg.drive.gear_ratio
        for i, w in enumerate(WHEEL_NAMES):
            row[f"wheel_{w}_fz_n"] = t.fz[i]
            row[f"wheel_{w}_fx_n"] = t.fx[i]
            row[f"wheel_{w}_fy_n"] = t.fy[i]
            row[f"wheel_{w}_slip"] = t.slip_x[i]
            row[f"wheel_{w}_slip_lat"] = t.slip_y[i]
            row[f"wheel_{w}_deflection_m"] = t.deflection[i]
            row[f"wheel_{w}_sinkage_m"] = t.sinkage[i]
            row[f"wheel_{w}_speed_rad_s"] = s.wheel_speed[i]
            row[f"wheel_{w}_torque_nm"] = self.wheel_torque[i]
            row[f"motor_{w}_speed_rad_s"] = s.wheel_speed[i] * ratio
            row[f"motor_{w}_torque_nm"] = self.wheel_torque[i] / ratio
            row[f"roadarm_{w}_deg"] = math.degrees(s.arm_angle[i])
            row[f"strut_{w}_force_n"] = sp.strut_force[i]
        for hook in self.signal_hooks:
            row.update(hook())
        braking = np.where(self._brake > 0.0, self._brake_torque, 0.0)
        row["brake_power_w"] = -float(np.dot(braking, s.wheel_speed))
        if self.power is not None:
            self._record_power(row)
        self.recorder.append(row)

    def _record_power(self, row: dict[str, float]) -> None:
        p = self.power.signals()
        for i, w in enumerate(WHEEL_NAMES):
            row[f"motor_{w}_torque_nm"] = p["motor_torque_nm"][i]
            row[f"motor_{w}_speed_rad_s"] = p["motor_speed_rad_s"][i]
            row[f"motor_{w}_power_w"] = p["motor_electrical_power_w"][i]
            row[f"motor_{w}_loss_w"] = p["motor_loss_w"][i]
            row[f"motor_{w}_temperature_c"] = p["motor_temperature_c"][i]
        for key in (
            "bus_power_w",
            "battery_voltage_v",
            "battery_current_a",
            "battery_power_w",
            "soc",
            "battery_temperature_c",
            "engine_on",
            "engine_speed_rad_s",
            "engine_torque_nm",
            "engine_power_w",
            "fuel_rate_kg_s",
            "fuel_used_l",
            "generator_power_w",
        ):
            row[key] = float(p[key])

    def signals(self) -> dict[str, np.ndarray]:
        """Recorded signals as columns (``time_s`` first)."""
        return self.recorder.columns()


def _ledger_difference(now: dict, then: dict | None) -> dict:
    """Power-system energies accumulated between two ``PowerSystem.energy()`` readings."""
    if then is None:
        return now
    out: dict = {}
    for key, value in now.items():
        if isinstance(value, dict):
            out[key] = {k: v - then[key].get(k, 0.0) for k, v in value.items()}
        elif key.endswith("_kwh"):
            out[key] = value - then[key]
        else:
            out[key] = value
    return out


class Recorder:
    """Rows of named floats, turned into columns on demand."""

    def __init__(self) -> None:
        self.rows: list[dict[str, float]] = []

    def append(self, row: dict[str, float]) -> None:
        self.rows.append(row)

    def columns(self) -> dict[str, np.ndarray]:
        if not self.rows:
            return {}
        names = list(self.rows[0])
        return {k: np.array([r[k] for r in self.rows], dtype=float) for k in names}
