"""``SkidSteer/CourseFollowing-v0``: drive a course, fast, on the path, cheaply.

The agent commands the wheel torques of the six-wheeled skid-steered vehicle (through its hybrid
power system) at ``control_rate`` Hz while the physics runs at the simulator's 4 ms step. The
course is a built-in military course, a course file, or ``"random"``: a new procedural course
each episode (training courses are procedural; the military ones are for evaluation).

Observation (float32 Box, each entry scaled to about [-1, 1], clipped to [-10, 10]):

| index | quantity | scale |
|---|---|---|
| 0, 1 | body-frame velocity forward, left | / 25 m/s, / 5 m/s |
| 2 | yaw rate | / 1 rad/s |
| 3, 4 | roll, pitch | / 0.5 rad |
| 5, 6 | roll rate, pitch rate | / 1 rad/s |
| 7 | lateral error (+ left of the path) | / 5 m |
| 8 | heading error | / pi |
| 9-18 | look-ahead path points at 5, 10, 15, 20, 25 m, body frame (x, y) | / 30 m |
| 19 | speed target where the vehicle is (course or option profile, or target_speed) | / 25 m/s |
| 20-25 | wheel speeds LF..RR | / 60 rad/s |
| 26 | battery state of charge | 0..1 |
| 27, 28 | ``action_type="residual"`` only: the navigator's left, right torque this step | / max |
| then | ``observation_extras``, in the order given: ``"previous_action"`` (the last action, as \
many entries as the action; zeros at the start), ``"speed_ahead"`` (the speed target at the 5 \
look-ahead points), ``"error_integrals"`` (the time integrals of the speed error, target less \
the speed along the path, and of the lateral error, each clamped to +-limit) | 1, / 25 m/s, \
/ 10 m and / 5 m s (the limits) |

``error_integrals`` give a policy what the integral terms of a PI controller act on (the
navigator integrates its speed and yaw-rate errors): a feed-forward network of the current
state alone cannot remove a steady error whose cause it does not observe (a grade, soft soil,
a mass other than the nominal; Astrom and Murray 2008, "Feedback Systems", Ch. 10). They
start at zero at each reset and, as the other extras, are free of ``observation_noise``.

Mirror symmetry: the vehicle and the task are symmetric about the vehicle's x-z plane, so
the mirror image of a state is as valid a state, and the navigator's action there is the mirror
of its action (:meth:`CourseFollowingEnv.mirror_maps`: lateral velocity, yaw and roll rates,
roll, the lateral and heading errors, the look-ahead points' y and the lateral error integral
change sign; left and right wheels, torques and actions swap). Imitation can double its labels
with it (``agents.imitation``: Yu, Turk and Liu 2018, "Learning Symmetric and Low-Energy
Locomotion", use the same symmetry to train policies without a left-right bias).

``observation_noise`` (default 0): Gaussian noise of that standard deviation (in the scaled units
above) on entries 0-26, the sensed ones, drawn from a generator seeded at each reset (the same
seed, the same noise); the navigator and the residual's navigator torques read the simulator
state and never see it.

Action (Box [-1, 1]): ``action_type="sides"`` (default) two values, left and right torque, the
same on the three wheels of a side; ``"six"`` one per wheel (LF LM LR RF RM RR). A value times
``max_wheel_torque`` is the wheel torque requested of the motors (negative: braking, which the
power system regenerates). ``"residual"``: two values added, times ``residual_scale *
max_wheel_torque``, to the left and right torques of the waypoint navigator (residual policy
learning, Silver et al. 2018, arXiv:1812.06298: the agent starts from the classical controller
and learns corrections to it; a zero action drives exactly as the navigator does).

Reward per step, each term in ``info["reward_terms"]`` (weights are options):

| term | value |
|---|---|
| progress | w * distance gained along the path / (speed target * step time), at most w |
| cross_track | -w * abs(lateral error) / 1 m |
| cross_track_per_metre | -w * abs(lateral error) / 1 m * (progress's fraction, if positive) |
| heading | -w * abs(heading error) / 1 rad |
| energy | -w * electrical energy drawn from the bus this step / 100 kJ |
| attitude | -w * (roll and pitch beyond 15 deg, in rad) |
| action_rate | -w * squared change of the action |
| overspeed | -w * (speed along the path over the speed target) / speed target, 0 at or under it |
| underspeed | -w * (speed target less the speed along the path) / speed target, 0 at or over it |
| terminal | +w on completing the course, -w on rollover, stuck or leaving the course |

progress's fraction is the distance gained over speed target * step time, at most 1: charged
per metre, the lateral error sums to the same over a stretch at any speed under the target.

Conditions drawn at each reset (``randomise``, ``start_perturbation``) are in the reset's
``info["conditions"]``: chassis mass (kg), CG height offset (m), soil strength and hard-ground
friction factors, speed-target scale, start lateral offset (m), heading offset (deg), speed
(m/s) and state of charge. ``set_difficulty(high, low)`` sets the range procedural courses draw
their difficulty from at the next resets (a curriculum's hook; default ``[0,
random_difficulty]``).

``terminated``: course complete, rollover, stuck, left the course, or ``numerical failure``
(the state went non-finite or unphysical, ``skidsteer_env.health``: the reward is the terminal
penalty, the observation zeros, ``info["failure"]`` says what, and the next reset builds a fresh
world). ``truncated``: the ``max_episode_time`` limit only. Options are checked when the
environment is made (``envs.options``); a non-finite action raises ``ValueError`` before it
reaches the physics.
"""

from __future__ import annotations

import math
from typing import Any

import gymnasium as gym
import numpy as np

from skidsteer_env.config import SimConfig, load_vehicle, with_overrides
from skidsteer_env.config.vehicle import VehicleConfig
from skidsteer_env.control.navigator import Navigator
from skidsteer_env.control.path import Path, wrap_angle
from skidsteer_env.courses import load_course
from skidsteer_env.courses.course import Course
from skidsteer_env.courses.procedural import random_course
from skidsteer_env.envs.options import (
    ACTION_TYPES,
    CourseFollowingConfig,
    Randomisation,
    RewardWeights,
    StartPerturbation,
    number,
)
from skidsteer_env.errors import ConfigError
from skidsteer_env.health import state_problem
from skidsteer_env.memory import trim_heap
from skidsteer_env.scenarios.course_run import RunMonitor, course_terrain
from skidsteer_env.sim import Simulator
from skidsteer_env.terrain.composite import Terrain
from skidsteer_env.vehicle.drive import DriveCommand
from skidsteer_env.wheels import WHEELS
from skidsteer_env.worlds import HoldsWorld

__all__ = [
    "ACTION_TYPES",
    "CourseFollowingConfig",
    "CourseFollowingEnv",
    "Randomisation",
    "RewardWeights",
    "StartPerturbation",
]
LOOKAHEAD_M = (5.0, 10.0, 15.0, 20.0, 25.0)
OBS_SIZE = 27  # 29 with action_type="residual", more with observation_extras
SENSED = slice(0, OBS_SIZE)  # the entries observation noise applies to
NUMERICAL_FAILURE = "numerical failure"
INTEGRAL_LIMITS = np.array([10.0, 5.0])  # speed error (m/s) x s, lateral error (m) x s
_INTEGRAL_LIMITS = tuple(INTEGRAL_LIMITS.tolist())  # the same, as floats for the step
_ATTITUDE_FREE = math.radians(15.0)  # roll or pitch the attitude term lets pass, rad
REWARD_TERMS = (
    "progress", "cross_track", "cross_track_per_metre", "heading", "energy", "attitude",
    "action_rate", "overspeed", "underspeed",
)  # fmt: skip


class CourseFollowingEnv(HoldsWorld, gym.Env):
    """Course following with the six-wheeled skid-steered hybrid vehicle (see module docs).

    Copies and pickles are refused (TypeError) once ``reset`` has built a PyBullet world, until
    ``close``: the world lives in this process and a copy would share it. Make another
    environment with the same options instead (vector environments take constructors).
    """

    metadata = {"render_modes": ["rgb_array", "human"], "render_fps": 20}

    def __init__(self, render_mode: str | None = None, **kwargs: Any) -> None:
        self.config = cfg = CourseFollowingConfig.from_kwargs(kwargs)  # every option checked
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            allowed = ", ".join(["None", *self.metadata["render_modes"]])
            raise ConfigError(
                "SkidSteer/CourseFollowing-v0", "render_mode", repr(render_mode), allowed
            )
        self.render_mode = render_mode
        self.metadata = dict(self.metadata, render_fps=cfg.control_rate)
        base = cfg.vehicle if isinstance(cfg.vehicle, VehicleConfig) else load_vehicle(cfg.vehicle)
        self.base_vehicle = with_overrides(base, cfg.overrides) if cfg.overrides else base
        self.residual = cfg.action_type == "residual"
        n_act = _action_size(cfg.action_type)
        n_obs = _observation_size(cfg.action_type, cfg.observation_extras)
        self.action_space = gym.spaces.Box(-1.0, 1.0, shape=(n_act,), dtype=np.float32)
        self.observation_space = gym.spaces.Box(-10.0, 10.0, shape=(n_obs,), dtype=np.float32)
        self._fixed_course: Course | None = None
        self._lookahead = np.array(LOOKAHEAD_M)
        self._rotation = np.empty((2, 2))  # the look-ahead's world-to-body rotation
        if cfg.course != "random":
            course = load_course(cfg.course)
            if cfg.max_distance is not None:
                course = course.stretch(cfg.max_distance + 20.0)
            self._fixed_course = course
        self.sim: Simulator | None = None
        self._scene = None  # the render scene (skidsteer_env.view), made at the first render
        self._camera = None  # its camera (render_camera)
        self._scene_course: Course | None = None  # the course and vehicle geometry it was
        self._scene_shape: str | None = None  # made for
        self._vehicle_key: tuple | None = None
        self._failed = False  # a numerical failure: the next reset builds a fresh world
        self.course: Course | None = None
        self.difficulty_range = (0.0, cfg.random_difficulty)
        self.conditions: dict[str, float] = {}
        self._noise_rng: np.random.Generator | None = None

    def set_difficulty(self, high: float, low: float = 0.0) -> None:
        """Procedural courses draw their difficulty uniformly in [low, high] (both in [0, 1])
        from the next reset on: the hook of a curriculum (``agents.curriculum``)."""
        high = number("set_difficulty.high", high, 0.0, 1.0)
        low = number("set_difficulty.low", low, 0.0, high)
        self.difficulty_range = (low, high)

    # ------------------------------------------------------------------ episode
    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        cfg, rng = self.config, self.np_random
        course = self._fixed_course or random_course(
            int(rng.integers(0, 2**31 - 1)),
            float(rng.uniform(*self.difficulty_range)),
            cfg.random_length,
        )
        self._build(course, rng)
        scale = 1.0
        if cfg.randomise.speed:
            scale += rng.uniform(-1.0, 1.0) * cfg.randomise.speed
        self.target_speed = float(min(max((cfg.target_speed or course.default_speed) * scale,
                                          0.5), 25.0))  # fmt: skip
        self.path = self._speed_path(course.path, scale)
        self._target_at = (math.nan, math.nan)  # (s m, speed target m/s there)
        self.target_length = min(course.length_m, cfg.max_distance or math.inf)
        self.navigator = Navigator(self.path, self.sim.cfg, speed=self.target_speed)
        sim_seed = int(rng.integers(0, 2**31 - 1))
        # the draws below come after every earlier one: off, they leave the episode unchanged
        x, y, yaw, speed = self._start_pose(course, rng)
        self.sim.reset(seed=sim_seed, x=x, y=y, yaw=yaw, speed=speed)
        self._start_soc(rng)
        self.conditions["speed_scale"] = scale
        self._noise_rng = None
        if cfg.observation_noise > 0.0:
            self._noise_rng = np.random.default_rng(int(rng.integers(0, 2**31 - 1)))
        self._substeps = max(1, round(1.0 / (cfg.control_rate * self.sim.dt)))
        self._prev_action = np.zeros(self.action_space.shape, dtype=np.float32)
        self._integrals = np.zeros(2)
        self.monitor = RunMonitor(
            self.navigator, self.target_length, cfg.max_episode_time, check_every=None
        )  # the step checks the state itself, before the reward
        self._bus_energy = 0.0
        self._update_tracking()
        self._s_prev = self.navigator.errors.s
        self.episode_time = 0.0
        self._base_torque = self._navigator_torque()
        return self._observation(), self._info({}) | {"conditions": dict(self.conditions)}

    def _start_pose(
        self, course: Course, rng: np.random.Generator
    ) -> tuple[float, float, float, float]:
        """(x m, y m, yaw rad, speed m/s) at the start: the course's, perturbed as the
        ``start_perturbation`` option says (offset across the path, yaw, forward speed)."""
        x, y, yaw = course.start_pose()
        p, lateral, dyaw, speed = self.config.start_perturbation, 0.0, 0.0, 0.0
        if p.active:
            lateral = float(rng.uniform(-1.0, 1.0)) * p.lateral_m
            dyaw = float(rng.uniform(-1.0, 1.0)) * p.heading_deg
            speed = float(rng.uniform(0.0, 1.0)) * p.speed_m_s
        self.conditions |= {"start_lateral_m": lateral, "start_heading_deg": dyaw,
                            "start_speed_m_s": speed}  # fmt: skip
        x, y = x - math.sin(yaw) * lateral, y + math.cos(yaw) * lateral  # + left of the path
        return x, y, yaw + math.radians(dyaw), speed

    def _start_soc(self, rng: np.random.Generator) -> None:
        """The battery's state of charge at the start: the pack's ``initial_soc``, or drawn
        about it (``randomise.soc``, relative, kept within [0.1, 0.95])."""
        power = self.sim.power
        if power is None:
            self.conditions["start_soc"] = math.nan
            return
        soc = power.battery.soc
        if self.config.randomise.soc:
            soc *= 1.0 + float(rng.uniform(-1.0, 1.0)) * self.config.randomise.soc
            soc = min(max(soc, 0.1), 0.95)
            power.reset(soc=soc)
            self.sim.reset_energy()  # the ledger starts from the drawn charge
        self.conditions["start_soc"] = float(soc)

    def _build(self, course: Course, rng: np.random.Generator) -> None:
        """Make the simulator for this episode's vehicle and course (reused when they repeat)."""
        rand = self.config.randomise
        vehicle = self.base_vehicle
        changes: dict[str, Any] = {}
        soil, friction = 1.0, 1.0
        if rand.mass:
            changes["chassis.mass"] = vehicle.chassis.mass * (1 + rng.uniform(-1, 1) * rand.mass)
        if rand.cg_height:
            cg = list(vehicle.chassis.cg)
            cg[2] += rng.uniform(-1, 1) * rand.cg_height
            changes["chassis.cg"] = cg
        if changes:
            vehicle = with_overrides(vehicle, changes)
        key = tuple(sorted((k, str(v)) for k, v in changes.items()))
        terrain = course_terrain(course, self.config.terrain)
        if self.sim is None or self._failed:  # a failed world keeps no state of its failure
            self._new_world(vehicle, terrain)
            self._failed = False
        else:
            if course is not self.course:
                self.sim.set_terrain(terrain)
            if key != self._vehicle_key:  # a new mass or CG: the body alone is rebuilt
                self.sim.set_vehicle(vehicle)
        self._vehicle_key = key
        if course is not self.course:
            self.course = course
            trim_heap()  # the last course's arrays are free now: give their pages back
        if rand.soil:
            level = rng.integers(-2, 3) / 2.0  # 5 levels: each soil table is built once
            soil = 1.0 + level * rand.soil
            self.sim.set_soil_strength(soil)
        if rand.friction:
            friction = 1.0 + rng.uniform(-1.0, 1.0) * rand.friction
            self.sim.ground_model.scale_friction(friction)
        cg = vehicle.chassis.cg[2] - self.base_vehicle.chassis.cg[2]
        self.conditions = {
            "mass_kg": float(vehicle.chassis.mass),
            "cg_height_offset_m": float(cg),
            "soil_strength": float(soil),
            "friction_scale": float(friction),
        }

    def _new_world(self, vehicle: VehicleConfig, terrain: Terrain) -> None:
        """A new simulator (the old one closed: PyBullet frees shapes only with their world)."""
        if self.sim is not None:
            self.sim.close()
        self.sim = Simulator(vehicle, SimConfig(), terrain=terrain)  # drawn by its own scene

    def step(self, action: np.ndarray):
        if self.sim is None:
            raise RuntimeError("call reset() before step()")
        sim = self.sim
        a = self._checked_action(action)
        sim.step(DriveCommand(wheel_torque=self._wheel_torque(a)), self._substeps)
        dt = self._substeps * sim.dt
        self.episode_time += dt
        problem = state_problem(sim)
        if problem is not None:
            return self._failure(problem)
        bus = sim.power.bus_power_w if sim.power is not None else 0.0
        energy_j = max(bus, 0.0) * dt
        self._bus_energy += energy_j
        self._update_tracking()
        gained = self.navigator.errors.s - self._s_prev
        terms = self._reward_terms(a, gained, energy_j, dt)
        self._s_prev = self.navigator.errors.s
        self._prev_action = a
        self._integrate_errors(gained, dt)
        # the same end conditions as ``skidsteer run`` (completed, rollover, left the course,
        # stuck), the time limit being a truncation
        ended = self.monitor(sim)
        truncated = ended and self.monitor.reason == "time limit"
        terminated = ended and not truncated
        outcome = self.monitor.reason if terminated else None
        w = self.config.reward
        if outcome == "completed":
            terms["terminal"] = w.terminal
        elif outcome is not None:
            terms["terminal"] = -w.terminal
        reward = float(sum(terms.values()))
        info = self._info(terms, self.monitor.reason if ended else None)
        if not ended:
            self._base_torque = self._navigator_torque()
        if self.render_mode == "human":
            self.render()
        return self._observation(), reward, terminated, truncated, info

    def _wheel_torque(self, a: np.ndarray) -> np.ndarray:
        """The wheel torques (6,) N m of the checked action ``a`` (module docstring: Action)."""
        max_torque = self.sim.cfg.drive.max_wheel_torque
        torque = a.astype(float) * max_torque
        if self.residual:
            torque = self._base_torque + self.config.residual_scale * torque
            torque = np.minimum(np.maximum(torque, -max_torque), max_torque)
        return torque[WHEELS.side] if a.shape[0] == 2 else torque

    def _reward_terms(
        self, a: np.ndarray, gained: float, energy_j: float, dt: float
    ) -> dict[str, float]:
        """The reward terms of a step (module docstring: Reward) that gained ``gained`` m along
        the path, drew ``energy_j`` J from the bus and lasted ``dt`` s; ``terminal`` 0."""
        e, st, w = self.navigator.errors, self.sim.state, self.config.reward
        # progress beyond the speed target earns nothing: the target is the task, not a floor
        planned = self.speed_target * dt  # m at the target
        progress_fraction = min(gained, planned) / planned
        advance = max(progress_fraction, 0.0)  # of a step at the target; 0 going back
        roll, pitch = float(st.rpy[0]), float(st.rpy[1])
        excess = max(abs(roll) - _ATTITUDE_FREE, 0) + max(abs(pitch) - _ATTITUDE_FREE, 0)
        cross = abs(e.cross_track)
        return {
            "progress": w.progress * progress_fraction,
            "cross_track": -w.cross_track * cross,
            "cross_track_per_metre": -w.cross_track_per_metre * cross * advance,
            "heading": -w.heading * abs(e.heading),
            "energy": -w.energy * energy_j / 1e5,
            "attitude": -w.attitude * excess,
            "action_rate": -w.action_rate * float(np.add.reduce((a - self._prev_action) ** 2)),
            "overspeed": -w.overspeed * max(gained - planned, 0.0) / planned,
            "underspeed": -w.underspeed * max(planned - gained, 0.0) / planned,
            "terminal": 0.0,
        }

    def _integrate_errors(self, gained: float, dt: float) -> None:
        """Add a step of ``dt`` s that gained ``gained`` m to the error integrals (speed error,
        m/s x s; lateral error, m x s), each clamped to +-its limit."""
        errors = (self.speed_target - gained / dt, self.navigator.errors.cross_track)
        for k, (error, limit) in enumerate(zip(errors, _INTEGRAL_LIMITS, strict=True)):
            self._integrals[k] = min(max(self._integrals[k] + error * dt, -limit), limit)

    def _checked_action(self, action: Any) -> np.ndarray:
        """The action as float32 of the action space's shape, clipped to [-1, 1]; a ValueError
        for a wrong size or a non-finite value (before anything reaches the physics)."""
        shape = self.action_space.shape
        try:
            a = np.asarray(action, dtype=np.float32)
        except (TypeError, ValueError):
            raise ValueError(
                f"action must be {shape[0]} numbers in [-1, 1], got {action!r}"
            ) from None
        if a.size != shape[0]:
            raise ValueError(f"action must be {shape[0]} numbers in [-1, 1], got shape {a.shape}")
        values = a.ravel().tolist()
        if not all(map(math.isfinite, values)):
            raise ValueError(f"action must be finite numbers in [-1, 1], got {values}")
        # np.clip's values for a fraction of its call (its Python dispatch)
        return np.minimum(np.maximum(a.reshape(shape), -1.0), 1.0)

    def _failure(self, problem: str):
        """The step that ends an episode whose state went non-finite or unphysical: terminated,
        outcome ``numerical failure`` (``info["failure"]`` says what), the terminal penalty as
        reward and a zero observation; the next reset builds a fresh world."""
        self._failed = True
        terms = dict.fromkeys(REWARD_TERMS, 0.0) | {"terminal": -self.config.reward.terminal}
        info = self._info(terms, NUMERICAL_FAILURE) | {"failure": problem}
        obs = np.zeros(self.observation_space.shape, dtype=np.float32)
        return obs, float(terms["terminal"]), True, False, info

    @property
    def step_time(self) -> float:
        """Seconds of simulated time per environment step (whole physics substeps)."""
        return self._substeps * self.sim.dt

    def _navigator_torque(self) -> np.ndarray:
        """Residual actions: the navigator's (left, right) wheel torques, N m, for this state."""
        if not self.residual:
            return np.zeros(2)
        cmd = self.navigator.command(self.sim.state, self.step_time)
        self.navigator.errors.speed_target = self.speed_target
        return WHEELS.side_values(cmd.wheel_torque)

    def _update_tracking(self) -> None:
        """Locate the vehicle on the path (the navigator's projection and errors)."""
        nav, st = self.navigator, self.sim.state
        proj = nav.locate(float(st.position[0]), float(st.position[1]))
        nav.errors.s = proj.s
        nav.errors.cross_track = proj.lateral
        nav.errors.heading = wrap_angle(float(st.rpy[2]) - proj.heading)
        nav.errors.speed_target = self.speed_target

    def _speed_path(self, path: Path, scale: float) -> Path:
        """The course path with this episode's speed profile (m/s per waypoint, or none when
        ``target_speed`` holds everywhere), scaled by ``scale``."""
        cfg = self.config
        if cfg.target_speed is not None:
            return Path(path.points)
        speeds = path.speeds
        if cfg.speed_profile is not None:
            s_v = np.asarray(cfg.speed_profile, dtype=float)
            speeds = np.interp(path.s, s_v[:, 0], s_v[:, 1])
        if speeds is None:
            return Path(path.points)
        return Path(path.points, np.clip(speeds * scale, 0.5, 25.0))

    @property
    def speed_target(self) -> float:
        """The speed target (m/s) where the vehicle is on the path (looked up once for each
        place: a step asks for it several times)."""
        s = self.navigator.errors.s
        if s != self._target_at[0]:  # (NaN at the start of an episode)
            self._target_at = (s, self.path.speed_at(s, self.target_speed))
        return self._target_at[1]

    # ------------------------------------------------------------------ observation
    def _observation(self) -> np.ndarray:
        """The observation (module docstring), float32 (n_obs,)."""
        st, e, power = self.sim.state, self.navigator.errors, self.sim.power
        obs = np.empty(self.observation_space.shape[0])  # filled in the documented order
        vb, om, rpy = st.velocity_body, st.omega_body, st.rpy
        obs[:9] = (vb[0] / 25.0, vb[1] / 5.0, om[2], rpy[0] / 0.5, rpy[1] / 0.5, om[0], om[1],
                   e.cross_track / 5.0, e.heading / math.pi)  # fmt: skip
        obs[9:19] = self._look_ahead(st, e.s)
        obs[19] = self.speed_target / 25.0
        np.divide(st.wheel_speed, 60.0, out=obs[20:26])
        obs[26] = power.battery.soc if power is not None else 1.0
        if self._noise_rng is not None:
            obs[SENSED] += self._noise_rng.normal(0.0, self.config.observation_noise, OBS_SIZE)
        n = OBS_SIZE
        if self.residual:
            obs[n : n + 2] = self._base_torque / self.sim.cfg.drive.max_wheel_torque
            n += 2
        for name in self.config.observation_extras:
            value = self._extra(name)
            obs[n : n + len(value)] = value
            n += len(value)
        # np.clip's values for a fraction of its call (its Python dispatch)
        np.minimum(np.maximum(obs, -10.0, out=obs), 10.0, out=obs)
        return obs.astype(np.float32)

    def _look_ahead(self, st: Any, s: float) -> np.ndarray:
        """The path at :data:`LOOKAHEAD_M` ahead of arc length ``s`` (m) as seen from the
        vehicle in state ``st``: (10,), x and y of each point in the body frame, / 30 m."""
        position = st.position
        rel = self.path.points_from(s, self._lookahead, float(position[0]), float(position[1]))
        yaw = float(st.rpy[2])
        cos, sin = math.cos(yaw), math.sin(yaw)
        rotation = self._rotation  # world to body frame, for (row) vectors on its left
        rotation[0, 0] = rotation[1, 1] = cos
        rotation[0, 1], rotation[1, 0] = -sin, sin
        return (rel @ rotation / 30.0).ravel()

    def _extra(self, name: str) -> np.ndarray:
        """An ``observation_extras`` entry, scaled (see the module docstring)."""
        if name == "previous_action":
            return self._prev_action.astype(float)
        if name == "error_integrals":
            return self._integrals / INTEGRAL_LIMITS
        s = self.navigator.errors.s + self._lookahead
        return self.path.speeds_at(s, self.target_speed) / 25.0

    def mirror_maps(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """This environment's :func:`mirror_maps` (its action type and observation extras)."""
        return mirror_maps(self.config.action_type, self.config.observation_extras)

    def _info(self, terms: dict[str, float], outcome: str | None = None) -> dict[str, Any]:
        e, st = self.navigator.errors, self.sim.state
        return {
            "reward_terms": terms,
            "outcome": outcome,
            "progress_m": e.s,
            "target_length_m": self.target_length,
            "cross_track_m": e.cross_track,
            "heading_error_rad": e.heading,
            "speed_m_s": st.speed,
            "target_speed_m_s": self.speed_target,
            "roll_deg": math.degrees(st.rpy[0]),
            "pitch_deg": math.degrees(st.rpy[1]),
            "bus_energy_kwh": self._bus_energy / 3.6e6,
            "time_s": self.episode_time,
            "course": self.course.id if self.course is not None else None,
        }

    # ------------------------------------------------------------------ rendering
    def render(self) -> np.ndarray | None:
        """The vehicle on the course seen by ``render_camera`` (default ``chase``): an RGB
        array (render_height, render_width, 3) uint8 for ``rgb_array``, the PyBullet GUI for
        ``human``. The scene (:mod:`skidsteer_env.view.scene`) lives in a PyBullet world of its
        own, made at the first render: the physics world never holds its meshes."""
        if self.render_mode is None or self.sim is None:
            return None
        from skidsteer_env.view.scene import pose_of

        scene = self._scene_for_episode()
        pose = pose_of(self.sim)
        if self.render_mode == "human":
            view = self._camera.view(pose.position, pose.heading, pose.time)
            scene.place(pose, view)
            from skidsteer_env.view.gui import follow_camera

            follow_camera(scene.client, view)
            return None
        return scene.render(pose, self._camera)

    def _scene_for_episode(self):
        """The render scene, made at the first render and kept in step with the episode's
        course (a new terrain view) and vehicle geometry (a new vehicle visual)."""
        from skidsteer_env.view.cameras import Camera
        from skidsteer_env.view.scene import Scene
        from skidsteer_env.view.terrain import TerrainView
        from skidsteer_env.view.vehicle import geometry_key

        cfg, sim = self.config, self.sim
        shape = geometry_key(sim.vehicle_cfg)
        if self._scene is None:
            self._camera = Camera(cfg.render_camera, cfg.render_width, cfg.render_height)
            gui = self.render_mode == "human"
            self._scene = Scene(sim.vehicle_cfg, sim.terrain, self.path.points, gui=gui)
        else:
            if self._scene_course is not self.course:
                self._scene.terrain = TerrainView(sim.terrain, self.path.points)
                self._scene.set_vehicle(sim.vehicle_cfg)
            elif shape != self._scene_shape:
                self._scene.set_vehicle(sim.vehicle_cfg)
        if self._scene_course is not self.course or self.episode_time == 0.0:
            self._camera.reset()
        self._scene_course, self._scene_shape = self.course, shape
        return self._scene

    def _copy_refusal(self) -> str | None:
        if getattr(self, "sim", None) is None and getattr(self, "_scene", None) is None:
            return None  # options and counters only: a copy is a real one
        return (
            "a reset CourseFollowingEnv cannot be copied or pickled: its PyBullet world lives "
            "in this process, and a copy would share it. Make another environment with the "
            "same options instead, gym.make(env.spec) or gym.make("
            "'SkidSteer/CourseFollowing-v0', **kwargs), and reset it with the same seed; "
            "vector environments take constructors, SubprocVecEnv([lambda: gym.make(...)])"
        )

    def close(self) -> None:
        if self._scene is not None:
            self._scene.close()
            self._scene = None
        if self.sim is not None:
            self.sim.close()
            self.sim = None


def mirror_maps(
    action_type: str = "sides", observation_extras: tuple[str, ...] | list[str] = ()
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The left-right mirror image of an observation and an action of the environment made
    with ``action_type`` and ``observation_extras``: ``obs[..., perm] * sign`` and
    ``action[..., action_perm]`` (see "Mirror symmetry" in the module docs). Shapes (n_obs,),
    (n_obs,), (n_act,)."""
    n_act = _action_size(action_type)
    action_perm = np.r_[3:6, 0:3] if n_act == 6 else np.array([1, 0])
    residual = action_type == "residual"
    extra = _extra_sizes(n_act)
    perm = list(range(_observation_size(action_type, observation_extras)))
    sign = np.ones(len(perm))
    lateral = [1, 2, 3, 5, 7, 8, *range(10, 19, 2)]  # v_y, r, roll, roll rate, errors, y
    sign[lateral] = -1.0
    perm[20:26] = [23, 24, 25, 20, 21, 22]  # wheel speeds, left and right sides swapped
    n = OBS_SIZE
    if residual:
        perm[n : n + 2] = [n + 1, n]
        n += 2
    for name in observation_extras:
        if name == "previous_action":
            perm[n : n + n_act] = list(n + action_perm)
        elif name == "error_integrals":  # speed, lateral
            sign[n + 1] = -1.0
        n += extra[name]
    return np.array(perm), sign, action_perm


def _observation_size(action_type: str, observation_extras: tuple[str, ...] | list[str]) -> int:
    """Entries of the observation with ``action_type`` and ``observation_extras``."""
    extra = _extra_sizes(_action_size(action_type))
    return OBS_SIZE + 2 * (action_type == "residual") + sum(extra[k] for k in observation_extras)


def _action_size(action_type: str) -> int:
    """Entries of the action: one per wheel for ``"six"``, one per side otherwise."""
    return 6 if action_type == "six" else 2


def _extra_sizes(n_act: int) -> dict[str, int]:
    """Entries of each ``observation_extras`` name, with ``n_act`` actions."""
    return {"previous_action": n_act, "speed_ahead": len(LOOKAHEAD_M), "error_integrals": 2}
