"""The Simulator: a vehicle multibody on a terrain, driven by its force elements, recorded.

One physics substep (DESIGN.md, data flow):

    query -> elements -> apply -> step -> ledger and record

*query*: one batched PyBullet read of the chassis and joint states, the wheel kinematics of the
roadarm chain, and the terrain under the wheels, into the named substep state
(:mod:`skidsteer_env.elements.state`); *elements*: every force element (tires, suspension, drive
request, drivetrain, aero, the vehicle's optional effects; :mod:`skidsteer_env.elements.base`)
reads that state and writes its loads; *apply*: the loads go to PyBullet
(:mod:`skidsteer_env.elements.loads`; PyBullet clears external forces after every step, so they
are applied before every substep); *step*: ``stepSimulation``; *ledger and record*: the energy
ledger books every account's work (:mod:`skidsteer_env.energy`) and the signals are recorded at
the log rate. Nothing in the substep knows what any element does.
"""

from __future__ import annotations

import contextlib
import functools
import os
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
import pybullet as pb

from skidsteer_env import effects as effect_library
from skidsteer_env.config import SimConfig, VehicleConfig, load_vehicle, with_overrides
from skidsteer_env.core_step import CoreStep
from skidsteer_env.elements.base import STAGES, Build, ForceElement
from skidsteer_env.elements.loads import Loads
from skidsteer_env.elements.state import SubstepState
from skidsteer_env.energy import EnergyLedger, close_step, mechanical_energy, open_step
from skidsteer_env.errors import SkidSteerError
from skidsteer_env.kernel import Direct, fma, kernel, tuple_float, tuple_item
from skidsteer_env.power.system import PowerSystem
from skidsteer_env.query import read_arguments
from skidsteer_env.sim_signals import SignalRecording
from skidsteer_env.terrain.composite import Terrain
from skidsteer_env.terrain.ground import GroundModel, as_terrain
from skidsteer_env.terrain.heightmap import height_normal_kernel
from skidsteer_env.terrain.surface import Surface
from skidsteer_env.vehicle.aero import AeroDrag
from skidsteer_env.vehicle.drive import DriveCommand, DriveRequest
from skidsteer_env.vehicle.drivetrain import Drivetrain
from skidsteer_env.vehicle.envelope import envelope_for
from skidsteer_env.vehicle.kinematics import chain_geometry, query_kernel
from skidsteer_env.vehicle.multibody import ChassisSplit, ShapeCache, VehicleBody, build_vehicle
from skidsteer_env.vehicle.suspension import Suspension
from skidsteer_env.vehicle.tire import Tires
from skidsteer_env.wheels import WHEELS
from skidsteer_env.worlds import HoldsWorld, connect, disconnect

IDLE = DriveCommand()
NO_GROUND, GEOMETRY, FULL = 0, 1, 2  # what a query refreshes of the ground under the wheels


@dataclass
class VehicleState:
    """Kinematic state after the last substep (world frame unless named body)."""

    time: float
    position: np.ndarray  # reference point (vehicle-frame origin), m
    rotation: np.ndarray  # body-to-world rotation matrix (3, 3)
    rpy: np.ndarray  # roll, pitch, yaw (rad), Z-Y-X convention
    velocity_body: np.ndarray  # CG velocity in the body frame, m/s
    omega_body: np.ndarray  # body angular velocity (p, q, r), rad/s
    arm_angle: np.ndarray  # roadarm joint angles from design, rad (6,)
    arm_rate: np.ndarray  # rad/s (6,)
    wheel_speed: np.ndarray  # spin relative to the roadarm, rad/s (6,)
    velocity: np.ndarray  # CG velocity in the world frame, m/s
    previous_velocity: np.ndarray | None = None  # the same one substep earlier (None: at rest)
    time_step: float = 0.0  # s between the two

    @property
    def speed(self) -> float:
        """Forward speed of the CG, m/s."""
        return self.velocity_body.item(0)

    @functools.cached_property
    def accel_body(self) -> np.ndarray:
        """CG acceleration in the body frame over the last substep, m/s^2 (zeros after a
        reset); computed when first asked for (the recorded rows read it, a control step
        does not)."""
        if self.previous_velocity is None:
            return np.zeros(3)
        return self.rotation.T @ ((self.velocity - self.previous_velocity) / self.time_step)


_N_WHEELS = WHEELS.count
STATE_SIZE = 27 + 3 * _N_WHEELS  # the numbers of a VehicleState's arrays (state_kernel's)


@kernel
def state_kernel(chassis, joints, velocity, previous, euler, cg, out):
    """A :class:`VehicleState`'s arrays into ``out`` (:data:`STATE_SIZE`): the rotation (9,
    row by row), roll, pitch and yaw, the CG velocity and the angular velocity in the body
    frame (R^T v, R^T w: each row of R^T times the vector, summed in order, as numpy's product
    of a transposed matrix sums them), the roadarm angles and rates and the wheel speeds (the
    joint record's first 12 rows), the CG velocity and the one of a substep earlier in the
    world frame (PyBullet's ``getBaseVelocity`` answers and ``getEulerFromQuaternion``'s,
    given by their addresses; ``previous`` 0: none), and the reference point, the CG less R
    times the body-frame ``cg`` (m; see :func:`_rotated`)."""
    c = chassis[0]
    rot, ang = c.rot, c.ang
    lin = tuple_item(velocity, 0)
    v0, v1, v2 = tuple_float(lin, 0), tuple_float(lin, 1), tuple_float(lin, 2)
    for i in range(3):
        for j in range(3):
            out[3 * i + j] = rot[i, j]
        out[9 + i] = tuple_float(euler, i)
        out[12 + i] = rot[0, i] * v0 + rot[1, i] * v1 + rot[2, i] * v2
        out[15 + i] = rot[0, i] * ang[0] + rot[1, i] * ang[1] + rot[2, i] * ang[2]
    n = _N_WHEELS  # the joint record's arm rows, then its spin rows
    for i in range(n):
        out[18 + i] = joints[i].position
        out[18 + n + i] = joints[i].velocity
        out[18 + 2 * n + i] = joints[n + i].velocity
    v = 18 + 3 * n
    out[v], out[v + 1], out[v + 2] = v0, v1, v2
    if previous != 0:
        prev = tuple_item(previous, 0)
        for k in range(3):
            out[v + 3 + k] = tuple_float(prev, k)
    for i in range(3):
        out[v + 6 + i] = c.com[i] - _rotated(rot, i, cg)


@kernel
def _rotated(rot, i, x):
    """Entry ``i`` of the product of the rotation ``rot`` (3, 3) and the vector ``x`` (3,),
    summed as numpy's ``rot @ x`` sums it (OpenBLAS's gemv kernel: fused multiply-adds of the
    middle, first and last products, plus 0.0), so that the state is the one numpy made."""
    return fma(rot[i, 2], x[2], fma(rot[i, 0], x[0], rot[i, 1] * x[1])) + 0.0


_STATE = Direct(state_kernel)  # (its arguments' types are the same for every simulator)


class Simulator(SignalRecording, HoldsWorld):
    """A vehicle on a terrain, stepped at ``sim.time_step``.

    Parameters
    ----------
    vehicle: a :class:`VehicleConfig`, a vehicle name or a YAML path.
    sim: numerical settings (default :class:`SimConfig`).
    terrain: a Terrain (surface and soil map), a bare surface (asphalt), or a soil name
        (``"sand"``: a flat plane of it); default the flat asphalt plane.
    overrides: dotted overrides applied to the vehicle (``{"chassis.mass": 9500}``).
    gui: open the PyBullet GUI instead of the headless DIRECT connection.

    ``vehicle_cfg`` is the vehicle as given (with its ``effects``); ``cfg`` the vehicle the
    multibody is built from (configuring effects folded into its parameters).

    A simulator owns its PyBullet world (:mod:`skidsteer_env.worlds`): it cannot be copied or
    pickled (TypeError; make another with the same arguments), and closing it, or its garbage
    collection, disconnects its own world only.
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
            vehicle = with_overrides(vehicle, overrides) if overrides else vehicle
        else:
            vehicle = load_vehicle(vehicle, overrides)
        self.sim_cfg = sim or SimConfig()
        self.terrain = as_terrain(terrain)
        self.surface = self.terrain.surface
        self.dt = self.sim_cfg.time_step
        if gui and not os.environ.get("DISPLAY"):
            raise SkidSteerError(
                "the PyBullet GUI needs a display and DISPLAY is not set "
                "(headless: use render_mode='rgb_array', or run under xvfb-run)"
            )
        self.client = connect(self, pb.GUI if gui else pb.DIRECT)
        pb.setTimeStep(self.dt, physicsClientId=self.client)
        pb.setGravity(0.0, 0.0, -self.sim_cfg.gravity, physicsClientId=self.client)
        pb.setPhysicsEngineParameter(
            numSolverIterations=self.sim_cfg.solver_iterations,
            deterministicOverlappingPairs=1,
            physicsClientId=self.client,
        )
        self.ground = self.terrain.build_pybullet(self.client)
        self._tile = self.terrain.ground_tile(self.client)
        self.soil_strength_scale = 1.0  # the soil_strength effect's factor
        self.friction_scale = 1.0  # set_friction_scale's
        self._command = IDLE  # the present command (the drive request is given each new one)
        self._new_recording()
        self.recording = False
        self._log_rate_rows = True
        # callables returning extra named floats for each recorded row (e.g. a driver's errors)
        self.signal_hooks: list[Callable[[], dict[str, float]]] = []
        self.body: VehicleBody | None = None
        self._shapes = ShapeCache(self.client)
        self._stepped = False  # a substep has run (the first recorded row needs its loads)
        self._build_vehicle(vehicle)
        self.reset()

    @property
    def command(self) -> DriveCommand:
        """The present drive command; setting it gives it to the drive request element."""
        return self._command

    @command.setter
    def command(self, command: DriveCommand) -> None:
        self._command = command
        self._request.command = command

    # ------------------------------------------------------------------ setup
    def _build_vehicle(self, vehicle: VehicleConfig) -> None:
        """Build the multibody, the ground model and the force elements of ``vehicle``."""
        self.vehicle_cfg = vehicle
        self.cfg = cfg = effect_library.configured(vehicle)
        self.power: PowerSystem | None = None
        if cfg.power is not None:
            self.power = PowerSystem(
                cfg.power,
                gear_ratio=cfg.drive.gear_ratio,
                brake_max_torque_nm=cfg.drive.max_brake_torque,
            )
        extra = self.power.reflected_inertia_kg_m2 if self.power is not None else 0.0
        effects = effect_library.active(vehicle)
        split = None
        for cls, params in effects:
            structure = cls.structure(params)
            if structure is not None:
                split = ChassisSplit(**structure)
        self.body = body = build_vehicle(self.client, cfg, extra, split, self._shapes)
        n = WHEELS.count
        joint_names = tuple(f"arm_{w}" for w in WHEELS) + tuple(f"spin_{w}" for w in WHEELS)
        parents, couple_parent = [-1], None
        if body.twist_joint is not None:
            joint_names += ("twist",)
            parents.append(body.twist_joint)
            couple_parent = body.on_front.astype(np.int64)
        self._joints = list(body.all_joints)
        self._wheels = list(body.wheel_joints)
        self.st = st = SubstepState(joint_names, self.dt)
        lengths = [cfg.roadarms[name].length for name in WHEELS]
        self._read = Direct(query_kernel)
        self._chain = chain_geometry(
            body.pivots, body.cg, body.arm_dirs, lengths, np.arange(n), np.arange(n, 2 * n),
            body.on_front, 2 * n, body.axis_point,
        )  # fmt: skip
        self.loads = Loads(
            self.client, body.body, self._joints, self._wheels, np.arange(n),
            np.arange(n, 2 * n), parents, couple_parent,
        )  # fmt: skip
        self.ledger = EnergyLedger(len(self._joints), n)
        self.static_wheel_load = cfg.total_mass * self.sim_cfg.gravity / n  # N, a wheel's share
        self.tires = Tires(cfg.tire)
        self.suspension = Suspension(cfg, body.arm_dirs)
        self._request = DriveRequest(cfg.drive, self._command)
        core: list[ForceElement] = [
            self.tires,
            self.suspension,
            self._request,
            Drivetrain(cfg, self.power),
        ]
        if cfg.aero.cd_a > 0.0:
            core.append(AeroDrag(cfg.aero, body.cg))
        extra_elements = [cls(params, cfg) for cls, params in effects]
        order = {stage: k for k, stage in enumerate(STAGES)}
        self.elements = sorted(core + extra_elements, key=lambda e: order[e.stage])
        build = Build(
            cfg, self.sim_cfg, body, self.loads, self.ledger, st, self._scale_soil_strength
        )
        self._new_ground_model(1.0)
        for element in self.elements:
            element.bind(build)
        self._after = [e for e in self.elements if type(e).overrides("after_step")]
        # the core elements alone: their chain in one compiled call (skidsteer_env.core_step)
        self._core = CoreStep.of(self.elements, st, self.loads, self.ledger)
        self.log_every = max(1, round(1.0 / (self.sim_cfg.log_rate * self.dt)))
        self._ground_surface()

    def close(self) -> None:
        """Disconnect this simulator's own PyBullet world (:mod:`skidsteer_env.worlds`)."""
        disconnect(self, self.client)
        self.client = None

    def _copy_refusal(self) -> str:
        return (
            f"a Simulator cannot be copied or pickled: its PyBullet world (client {self.client}) "
            "lives in this process, and a copy would share it. Make another with the same "
            "arguments instead: Simulator(sim.vehicle_cfg, sim.sim_cfg, terrain=sim.terrain)"
        )

    def __enter__(self) -> Simulator:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def __del__(self) -> None:
        with contextlib.suppress(Exception):
            self.close()

    def set_vehicle(
        self,
        vehicle: VehicleConfig | str,
        overrides: Mapping[str, Any] | Iterable[str] | None = None,
    ) -> None:
        """Replace the vehicle (a config, name or path, with overrides): its multibody and
        elements are rebuilt in the same PyBullet world (the terrain stays, the shapes are
        reused), then :meth:`reset` places it at the origin."""
        if isinstance(vehicle, VehicleConfig):
            vehicle = with_overrides(vehicle, overrides) if overrides else vehicle
        else:
            vehicle = load_vehicle(vehicle, overrides)
        strength = self.ground_model.soil_strength / self.soil_strength_scale
        pb.removeBody(self.body.body, physicsClientId=self.client)
        self.soil_strength_scale = 1.0
        self._build_vehicle(vehicle)
        self.set_soil_strength(strength)
        self.reset()

    def set_terrain(self, terrain: Terrain | Surface | str | None) -> None:
        """Replace the ground (its PyBullet body is removed, so repeated swaps do not grow the
        world); takes effect from the next :meth:`reset`."""
        pb.removeBody(self.ground, physicsClientId=self.client)
        self.terrain = as_terrain(terrain)
        self.surface = self.terrain.surface
        self._ground_surface()
        self.ground = self.terrain.build_pybullet(self.client)
        self._tile = self.terrain.ground_tile(self.client)
        strength = self.ground_model.soil_strength  # a new ground keeps the soil strength
        self._new_ground_model(strength)

    def _scale_soil_strength(self, factor: float) -> None:
        """The soil_strength effect's factor: the soils' strength the library's times it."""
        self.soil_strength_scale = factor
        self.set_soil_strength(1.0)

    def restart_clock(self) -> None:
        """Count the simulated time (and a recording's time axis) from 0 from here on."""
        self.time = 0.0
        self.st.time = 0.0

    def set_soil_strength(self, strength: float) -> None:
        """Scale the cohesion and Bekker moduli of every soft soil under the vehicle by
        ``strength`` (1: the library soils, times the ``soil_strength`` effect's factor if the
        vehicle has one); takes effect from the next substep."""
        strength = strength * self.soil_strength_scale
        if strength != self.ground_model.soil_strength:
            self._new_ground_model(strength)

    def lift(self, dz: float) -> None:
        """Move the vehicle ``dz`` m up (down if negative) as it stands, its tire states reset:
        a drop test's start."""
        com, quat = pb.getBasePositionAndOrientation(self.body.body, physicsClientId=self.client)
        pb.resetBasePositionAndOrientation(self.body.body, [com[0], com[1], com[2] + dz], quat,
                                           physicsClientId=self.client)  # fmt: skip
        self.tires.reset()

    def set_friction_scale(self, scale: float) -> None:
        """Scale the hard-ground friction of every soil by ``scale`` (1: the library's); kept
        through later soil-strength and terrain changes; takes effect from the next substep."""
        self.friction_scale = float(scale)
        self.ground_model.scale_friction(self.friction_scale)

    def _new_ground_model(self, strength: float) -> None:
        """The ground model of the present terrain at soil ``strength``, with the friction
        scale, attached to the substep's records."""
        self.ground_model = GroundModel(self.terrain, self.cfg.tire, soil_strength=strength)
        self._read_args = None  # the fused read holds the ground model's arrays
        if self.friction_scale != 1.0:
            self.ground_model.scale_friction(self.friction_scale)
        self._attach_ground()

    def _ground_surface(self) -> None:
        """The surface's query of the substep: its kernel called past numba's dispatch (the
        arguments keep their types), or its method; a uniform surface's answer is kept."""
        self._ground_known = False
        found = self.surface.ground_kernel()
        self._ground_call = None if found is None else Direct(found[0])
        self._ground_args = () if found is None else found[1]
        self._envelope = envelope_for(self.cfg.tire, self.surface)
        # the full query and the core elements' chain in one compiled call (CoreStep.step) where
        # no Python comes between PyBullet's answers and the soil weights' test: no envelope, and
        # the ground a height map or a plane answered once (_ground_known)
        self._grid = found[1] if found is not None and found[0] is height_normal_kernel else None
        self._read_args = None  # read_arguments(), made when first needed
        self._set_fused()

    def run_elements_one_by_one(self) -> None:
        """From now on run the force elements one by one (the element loop, bit for bit the
        compiled core step), so that a wrapper of an element's calls takes effect."""
        self._core = None
        self._set_fused()

    def _set_fused(self) -> None:
        """Whether a substep takes the fused call (:meth:`_fused_substeps`)."""
        known = self._grid is not None or (self._ground_call is None and self._ground_known)
        self._fused = self._core is not None and self._envelope is None and known

    def _attach_ground(self) -> None:
        """Point the tires at the ground model's soil tables and the ground model at the
        substep's ground record."""
        ground = self.ground_model
        if ground.tables is not None:
            self.tires.set_soil_tables(ground.tables)
        ground.attach(self.st.ground)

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
        # the PyBullet ground holds a tile of the terrain around the vehicle (chassis contact)
        self.terrain.follow(self.client, x, y, recentre=True)
        for element in self.elements:
            element.reset()
        self.command = IDLE
        self.restart_clock()
        self.substeps = 0
        self._new_recording()
        self._yaw_last = (0.0, 0.0)
        self._velocity = self._prev_velocity = None  # getBaseVelocity's (lin, ang)
        self._query(GEOMETRY)
        self.reset_energy()
        return self.state

    # ------------------------------------------------------------------ stepping
    def step(self, command: DriveCommand | None = None, n: int = 1) -> VehicleState:
        """Advance ``n`` substeps holding ``command`` (default: the last command)."""
        if command is not None:
            self.command = command
        if self._fused and not self.recording:
            self._fused_substeps(n)
        else:
            for _ in range(n):
                self._substep()
        return self.state

    def advance(self) -> None:
        """One substep with the present :attr:`command` (without building the state)."""
        self._substep()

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
        if stop is None and not callable(controller) and self._fused and not self.recording:
            # nothing between the substeps can change the command: it is set once
            if isinstance(controller, DriveCommand) and steps > 0:
                self.command = controller
            self._fused_substeps(steps)
            return self.state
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
        self.restart_clock()
        self.substeps = 0
        return self.state

    def _stored(self) -> dict[str, float]:
        """Energy (J) every element stores in the present state, by account."""
        self._query(GEOMETRY)
        stored: dict[str, float] = {}
        for element in self.elements:
            stored |= element.stored_energy(self.st)
        return stored

    def reset_energy(self) -> None:
        """Start the energy ledgers (vehicle and power system) from the current state."""
        mech = mechanical_energy(self.client, self.body.body, self.sim_cfg.gravity)
        self.ledger.reset(mech, self._stored())
        self._power_energy0 = self.power.energy() if self.power is not None else None

    def energy(self) -> dict:
        """Where the energy went since the ledger started (the summaries' ``energy`` block)."""
        self._query()
        self._close_step()
        mech = mechanical_energy(self.client, self.body.body, self.sim_cfg.gravity)
        power = None
        if self.power is not None:
            power = _ledger_difference(self.power.energy(), self._power_energy0)
        return self.ledger.summary(mech, self._stored(), power)

    def _query(self, ground: int = NO_GROUND) -> None:
        """One batched PyBullet read of everything a substep needs (the hot path), and the
        ground under the wheels (``GEOMETRY``: height and normal; ``FULL``: also the soils)."""
        st = self.st
        pose, velocity, joints = self._pybullet_read()
        # PyBullet's tuples into the records, and the wheel centres and velocities from the
        # chain's kinematics (what getLinkStates with computeForwardKinematics=1 returns, for a
        # fraction of its cost), in one compiled call
        self._read.call(id(pose), id(velocity), id(joints), st.chassis, st.joints, self._chain,
                        st.wheels)  # fmt: skip
        if ground:
            x, y = st.centre_x, st.centre_y
            if self._ground_call is not None:
                self._ground_call.call(*self._ground_args, x, y, st.ground_height,
                                       st.ground_normal)  # fmt: skip
            elif not self._ground_known:
                self.surface.fill_height_and_normal(x, y, st.ground_height, st.ground_normal)
                self._ground_known = self.surface.uniform  # a flat plane answers once
                self._set_fused()
            if self._envelope is not None:  # tire.contact: envelope
                self._envelope.apply(st.wheels, st.ground)
            if ground == FULL:
                self.ground_model.update(x, y)
                self._follow(pose[0])
        self._state = None

    def _pybullet_read(self) -> tuple[tuple, tuple, tuple]:
        """PyBullet's answers of a substep's read: (com, quat), (lin, ang) and the joint states
        (kept: the state's velocities are built from them)."""
        # (positional client ids: PyBullet parses keywords at ~0.5 us a call)
        body, cid = self.body.body, self.client
        self._pose = pose = pb.getBasePositionAndOrientation(body, cid)
        self._prev_velocity = self._velocity
        self._velocity = velocity = pb.getBaseVelocity(body, cid)
        joints = pb.getJointStates(body, self._joints, cid)
        # PyBullet keeps each link's world transform from before the last step until forward
        # kinematics runs; applyExternalForce maps world points and forces through it, so a
        # stale transform (a wheel spun by w dt since) puts every tire force in the wrong place.
        # One link's query with computeForwardKinematics=1 refreshes the whole body.
        pb.getLinkState(body, self._wheels[0], 0, 1, cid)  # computeForwardKinematics=1
        return pose, velocity, joints

    def _follow(self, com: tuple[float, float, float]) -> None:
        """Keep the PyBullet ground under the chassis CG ``com`` (:meth:`Terrain.follow`, with
        the tile's own no-move test first: most substeps it stays)."""
        tile = self._tile
        if tile is not None:
            (cx, cy), (rx, ry) = tile.centre, tile.reach
            if not (abs(com[0] - cx) <= rx and abs(com[1] - cy) <= ry):
                tile.follow(com[0], com[1])

    @property
    def state(self) -> VehicleState:
        """Kinematic state at the current time (built on demand from the last query)."""
        if self._state is None:
            self._state = self._make_state()
        return self._state

    @property
    def substep_state(self) -> SubstepState:
        """The named state the force elements read (:mod:`skidsteer_env.elements.state`)."""
        return self.st

    @property
    def tire_loads(self) -> np.ndarray:
        """The tires' normal loads of the last substep, N (6,): ``tire_out.fz`` without the
        record array's attribute lookup."""
        return self.tires.fz

    @property
    def tire_out(self) -> np.recarray:
        """The tires' results of the last substep (``.fz``, ``.slip_x``, ...; see
        :data:`~skidsteer_env.vehicle.tire.TIRE_OUT`)."""
        return self.tires.view

    def _make_state(self) -> VehicleState:
        st, buf = self.st, np.empty(STATE_SIZE)
        prev = self._prev_velocity
        euler = pb.getEulerFromQuaternion(self._pose[1])  # (the quaternion's floats, as read)
        _STATE.call(st.chassis, st.joints, id(self._velocity), 0 if prev is None else id(prev),
                    id(euler), self.body.cg, buf)  # fmt: skip
        return VehicleState(
            time=self.time,
            position=buf[42:45],
            rotation=buf[:9].reshape(3, 3),
            rpy=buf[9:12],
            velocity_body=buf[12:15],
            omega_body=buf[15:18],
            arm_angle=buf[18:24],
            arm_rate=buf[24:30],
            wheel_speed=buf[30:36],
            velocity=buf[36:39],
            previous_velocity=None if prev is None else buf[39:42],
            time_step=self.dt,
        )

    def _close_step(self) -> None:
        """Book the last substep's work with the velocities after it (a fresh query)."""
        st = self.st
        if self.ledger.open:
            close_step(self.ledger.record, self.loads.record, st.joints, st.wheels, st.chassis,
                       self.dt)  # fmt: skip
            self.ledger.open = False
            for element in self._after:
                element.after_step(st)

    def _substep(self) -> None:
        if self.recording:
            self.command_log.note(self.time, self.command)
        if self._fused:
            self._fused_substeps(1)
        else:
            self._element_substep()
        if self.recording and self._log_rate_rows and self.substeps % self.log_every == 0:
            self._query()
            self._record()

    def _fused_substeps(self, n: int) -> None:
        """``n`` substeps of the fused path: PyBullet's reads, the read and the core chain in
        one call (:meth:`CoreStep.step`; its kernel books the drivetrain's after_step), the
        loads, the step; with nothing between the substeps (no recording, no callback), what
        every substep reads is looked up once."""
        if n <= 0:
            return
        body, cid, joint_ids, wheel = self.body.body, self.client, self._joints, self._wheels[0]
        st, core, loads, ledger, dt, tile = (self.st, self._core, self.loads, self.ledger,
                                             self.dt, self._tile)  # fmt: skip
        if self._read_args is None:
            self._read_args = read_arguments(st, self._chain, self._grid, self.ground_model)
        read, self._state = self._read_args, None
        base_pose, base_velocity, joint_states, link_state, step_simulation = (
            pb.getBasePositionAndOrientation, pb.getBaseVelocity, pb.getJointStates,
            pb.getLinkState, pb.stepSimulation,
        )  # fmt: skip
        step, push = core.step, loads.push
        # (nothing in the loop reads the clock or the kept answers: they are stored after it)
        time, velocity = self.time, self._velocity
        for _ in range(n):
            # (the reads of _pybullet_read, and the state's velocities kept as it keeps them)
            pose = base_pose(body, cid)
            previous, velocity = velocity, base_velocity(body, cid)
            joints = joint_states(body, joint_ids, cid)
            link_state(body, wheel, 0, 1, cid)  # computeForwardKinematics=1
            close = ledger.open
            if step(id(pose), id(velocity), id(joints), read, close):
                self.ground_model.update(st.centre_x, st.centre_y)  # the soil weights are due
                core.run(close)
            if tile is not None:
                self._follow(pose[0])
            push()
            ledger.open = True
            step_simulation(cid)
            time += dt
        self._pose, self._prev_velocity, self._velocity = pose, previous, velocity
        self.time = st.time = time
        self.substeps += n
        self._stepped = True

    def _element_substep(self) -> None:
        """A substep where Python comes between PyBullet's answers and the force elements (an
        envelope, a ground not yet answered, an element outside the core)."""
        st, core = self.st, self._core
        self._query(FULL)
        if core is not None:
            core.run(self.ledger.open)
            self.loads.push()
        else:
            self._close_step()
            for element in self.elements:
                element.compute(st)
            self.loads.apply(st.wheels)
            open_step(self.ledger.record, self.loads.record, st.joints, st.wheels, st.chassis)
        self.ledger.open = True
        pb.stepSimulation(self.client)
        self._stepped = True
        self.time += self.dt
        st.time = self.time
        self.substeps += 1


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
