"""``SkidSteer/CourseFollowing-v0``: drive a course, fast, on the path, cheaply.

## Description
The agent commands the wheel torques of the six-wheeled skid-steered vehicle (through its hybrid
power system) at ``control_rate`` Hz while the physics runs at the simulator's 4 ms step. The
course is a built-in military course, a course file, or ``"random"``: a new procedural course
each episode (training courses are procedural; the military ones are for evaluation). The
environment is made of parts: its observation blocks (``envs.observations``), action type
(``envs.actions``), reward terms (``envs.rewards``) and the task that tracks the vehicle along
the path and says when an episode ends (``envs.task``).

## Action space
Box [-1, 1] (``envs.actions``): ``action_type="sides"`` (default) two values, left and right
torque, the same on the three wheels of a side; ``"six"`` one per wheel (LF LM LR RF RM RR). A
value times ``max_wheel_torque`` is the wheel torque requested of the motors (negative:
braking, which the power system regenerates). ``"residual"``: two values added, times
``residual_scale * max_wheel_torque``, to the left and right torques of the waypoint navigator
(residual policy learning, Silver et al. 2018, arXiv:1812.06298: the agent starts from the
classical controller and learns corrections to it; a zero action drives exactly as the
navigator does). ``torque_time_constant`` (s, default 0: none) puts a first-order lag between
the torques an action asks for and those the motors are asked, as the navigator smooths its
own (``NavigatorConfig.torque_time_constant``, 0.05 s): a feed-forward policy cannot low-pass
what it reads, and under sensor noise its step-to-step torque changes cost energy.
``slip_limit`` (default None: off) then cuts each wheel's torque where its slip speed passes the
slip ratio ``slip_limit`` plus ``slip_speed_floor`` m/s, by ``slip_gain`` x ``max_wheel_torque``
per m/s of excess (``control.traction``; the navigator's traction control, per wheel as in-hub
motor controllers do it): on a soft grade under a power limit a spinning wheel otherwise draws
the power the others need.

## Observation space
float32 Box, each entry scaled to about [-1, 1] and clipped to [-10, 10], made of blocks
(``env.observation_structure``: block name -> entries, in order). Always:

| entries | block | quantity | scale | mirror |
|---|---|---|---|---|
| 0-1 | `velocity` | body-frame velocity forward, left | / 25, 5 m/s | + - |
| 2 | `yaw_rate` | yaw rate | / 1 rad/s | - |
| 3-4 | `attitude` | roll, pitch | / 0.5 rad | - + |
| 5-6 | `attitude_rate` | roll rate, pitch rate | / 1 rad/s | - + |
| 7 | `cross_track` | lateral error (+ left of the path) | / 5 m | - |
| 8 | `heading_error` | heading error | / pi rad | - |
| 9-18 | `look_ahead` | the path 5, 10, 15, 20, 25 m ahead, body-frame x, y | / 30 m | (+ -) x 5 |
| 19 | `speed_target` | speed target where the vehicle is | / 25 m/s | + |
| 20-25 | `wheel_speeds` | wheel speeds LF..RR | / 60 rad/s | swap |
| 26 | `soc` | battery state of charge (0..1) | 1 | + |

then, with ``action_type="residual"``, the navigator's torques, and the ``observation_extras``
in the order given:

| entries | block | quantity | scale | mirror |
|---|---|---|---|---|
| +2 | `navigator_torque` | the navigator's torques now, left, right | / max_wheel_torque | \
swap |
| +2 | `previous_action` | the last action (0 at the start); 6 entries with six | 1 | swap |
| +5 | `speed_ahead` | the speed target at the look-ahead points | / 25 m/s | + |
| +2 | `error_integrals` | speed and lateral error integrals (below) | / 10 m/s s, 5 m s | + - |
| +1 | `noise_std` | the episode's observation-noise std | / 0.1 | + |

The speed target is the course's or the ``speed_profile`` option's profile, or
``target_speed``. ``error_integrals`` are the time integrals of the speed error (target less the
speed along the path) and of the lateral error, each clamped to +-its scale: what the integral
terms of a PI controller act on (the navigator integrates its speed and yaw-rate errors); a
feed-forward network of the current state alone cannot remove a steady error whose cause it does
not observe (a grade, soft soil, a mass other than the nominal; Astrom and Murray 2008,
"Feedback Systems", Ch. 10). They start at zero at each reset. ``noise_std`` is what the
sensors' data sheet says of this episode's noise (the ``observation_noise`` std, below), not a
reading: a policy can weigh its observation by it.

``observation_noise`` (default 0): Gaussian noise of that standard deviation (in the scaled units
above) on entries 0-26, the sensed ones, drawn from a generator seeded at each reset (the same
seed, the same noise); ``randomise.observation_noise`` adds a draw in [0, its value] to the std at
each reset, or nothing in a share ``randomise.noise_free_fraction`` of the episodes
(``info["conditions"]["observation_noise"]`` is the episode's). The extras read the
simulator and never see it. The same noise reaches the classical controllers: the navigator
inside the ``residual`` action and the trackers run as policies (``agents.NavigatorPolicy``)
read ``sensed_state``, the vehicle state with noise of that std times each sensed block's scale,
in physical units (position at the cross-track scale, 0.25 m for a std of 0.05; yaw at the
heading error's), drawn from a stream of its own. ``sensor_noise`` gives those stds and
``estimated_state`` the sensed states through a Kalman filter told of them
(``control.estimator``; one filter per episode, one update per step): a tracker run as a policy
reads it, the residual's navigator (by default) the sensed state unfiltered.
``state_estimator=True`` puts the same estimate in front of the observation and of the
residual's navigator: under noise, entries 0-26 are then read from it (its place on the path
found anew; the state of charge through a filter of its own) instead of carrying the noise raw.

Mirror symmetry: the vehicle and the task are symmetric about the vehicle's x-z plane, so the
mirror image of a state is as valid a state, and the navigator's action there is the mirror of
its action (:meth:`CourseFollowingEnv.mirror_maps`, from the blocks' mirror column: ``-``
changes sign, ``swap`` exchanges left and right; actions swap sides). Imitation can double its
labels with it (``agents.imitation``: Yu, Turk and Liu 2018, "Learning Symmetric and Low-Energy
Locomotion", use the same symmetry to train policies without a left-right bias).

## Rewards
Per step, the sum of the terms (``envs.rewards``), each in ``info["reward_terms"]``; ``w`` is
the term's weight, the ``reward`` option's field of the same name:

| term | value |
|---|---|
| `progress` | w x the distance gained / (speed target x step time), at most w. |
| `cross_track` | -w x abs(lateral error) / 1 m. |
| `cross_track_per_metre` | -w x abs(lateral error) / 1 m x (progress's fraction, if \
positive). |
| `heading` | -w x abs(heading error) / 1 rad. |
| `energy` | -w x the electrical energy drawn from the bus this step / 100 kJ. |
| `attitude` | -w x (roll and pitch beyond 15 deg, in rad). |
| `action_rate` | -w x the squared change of the action. |
| `overspeed` | -w x (speed along the path over the speed target) / speed target, 0 at or \
under it. |
| `underspeed` | -w x (speed target less the speed along the path) / speed target, 0 at or \
over it. |
| `terminal` | +w on completing the course, -w on any other end the task terminates \
(rollover, stuck, left the course, numerical failure), 0 while it goes on or at the time limit. |

progress's fraction is the distance gained over speed target * step time, at most 1: charged
per metre, the lateral error sums to the same over a stretch at any speed under the target.

## Starting state
The course's start pose at rest; conditions drawn at each reset (``randomise``,
``start_perturbation``) are in the reset's ``info["conditions"]``: chassis mass (kg), CG height
offset (m), soil strength and hard-ground friction factors, speed-target scale, start lateral
offset (m), heading offset (deg), speed (m/s) and state of charge. ``set_difficulty(high, low)``
sets the range procedural courses draw their difficulty from at the next resets (a curriculum's
hook; default ``[0, random_difficulty]``).

## Episode end
``terminated`` (``envs.task``): course complete, rollover, stuck, left the course, or
``numerical failure`` (the state went non-finite or unphysical, ``skidsteer_env.health``: the
reward is the terminal penalty, the observation zeros, ``info["failure"]`` says what, and the
next reset builds a fresh world). ``truncated``: the ``max_episode_time`` limit only.

## Arguments
Keyword arguments of ``gym.make`` (``envs.options.CourseFollowingConfig``: each with its
default, range and meaning), checked when the environment is made; a non-finite action raises
``ValueError`` before it reaches the physics. ``info`` holds ``reward_terms``, ``outcome`` (why
the episode ended, else None), ``progress_m``, ``target_length_m``, ``cross_track_m``,
``heading_error_rad``, ``speed_m_s``, ``target_speed_m_s``, ``roll_deg``, ``pitch_deg``,
``bus_energy_kwh``, ``time_s`` and ``course``.

## Version history
* v0: the environment as it is (options added since its first release are off by default and
  change no earlier episode; the environment's parts are its code's layout, not a change of
  behaviour). One change of behaviour, under ``observation_noise`` only: the residual's
  navigator reads the sensed state (before 2026-12-24 it read the true one).
"""

from __future__ import annotations

import math
from typing import Any

import gymnasium as gym
import numpy as np

from skidsteer_env.config import SimConfig, load_vehicle, with_overrides
from skidsteer_env.config.vehicle import VehicleConfig
from skidsteer_env.control.estimator import SOC_DRIFT, RandomWalkFilter, StateEstimator
from skidsteer_env.control.navigator import Navigator
from skidsteer_env.control.traction import side_ground_speeds, slip_limited
from skidsteer_env.courses import load_course
from skidsteer_env.courses.course import Course
from skidsteer_env.courses.procedural import random_course
from skidsteer_env.effects.torque_lag import lag
from skidsteer_env.envs.actions import ActionType, make_action_type
from skidsteer_env.envs.observations import (
    LOOKAHEAD_M,
    OBSERVATION_LIMIT,
    SENSED_SIZE,
    EstimatedView,
    ObservationLayout,
    sensed_state,
    sensor_std,
)
from skidsteer_env.envs.options import (
    ACTION_TYPES,
    CourseFollowingConfig,
    Randomisation,
    RewardWeights,
    StartPerturbation,
    number,
)
from skidsteer_env.envs.task import NUMERICAL_FAILURE, CourseTask, episode_path
from skidsteer_env.errors import ConfigError
from skidsteer_env.memory import trim_heap
from skidsteer_env.scenarios.course_run import course_terrain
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
    "LOOKAHEAD_M",
    "NUMERICAL_FAILURE",
    "OBS_SIZE",
    "mirror_maps",
    "observation_structure",
]
OBS_SIZE = SENSED_SIZE  # the sensed entries, 27: then the residual's, then observation_extras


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
        self.action_type: ActionType = make_action_type(cfg.action_type, cfg.residual_scale)
        self.residual = cfg.action_type == "residual"
        self.observation_layout = ObservationLayout(self.action_type, cfg.observation_extras)
        self.observation_structure = self.observation_layout.structure
        self.action_space = self.action_type.space
        limit, n_obs = OBSERVATION_LIMIT, self.observation_layout.size
        self.observation_space = gym.spaces.Box(-limit, limit, shape=(n_obs,), dtype=np.float32)
        self._fixed_course: Course | None = None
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
        self.task: CourseTask | None = None
        self.difficulty_range = (0.0, cfg.random_difficulty)
        self.conditions: dict[str, float] = {}
        self._noise_rng: np.random.Generator | None = None
        self._sensed_rng: np.random.Generator | None = None
        self._noise_std = 0.0
        self._sensed: Any = None  # this step's sensed state, drawn when first asked for
        self._estimator: StateEstimator | None = None  # under noise, made when first asked for
        self._estimated: Any = None  # this step's estimate
        self._soc_filter: RandomWalkFilter | None = None  # with state_estimator under noise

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
        self.path = episode_path(course.path, scale, cfg.target_speed, cfg.speed_profile)
        self.target_length = min(course.length_m, cfg.max_distance or math.inf)
        sim_seed = int(rng.integers(0, 2**31 - 1))
        # the draws below come after every earlier one: off, they leave the episode unchanged
        x, y, yaw, speed = self._start_pose(course, rng)
        self.sim.reset(seed=sim_seed, x=x, y=y, yaw=yaw, speed=speed)
        self._start_soc(rng)
        self.conditions["speed_scale"] = scale
        self._start_noise(rng)
        self._substeps = max(1, round(1.0 / (cfg.control_rate * self.sim.dt)))
        self.previous_action = np.zeros(self.action_space.shape, dtype=np.float32)
        self._torque = np.zeros(WHEELS.count)  # the lag's state: the torques applied, N m
        tau = cfg.torque_time_constant  # the lag's decay over one (fixed) step, or None
        self._torque_decay = math.exp(-self.step_time / tau) if tau > 0.0 else None
        self.navigator = Navigator(self.path, self.sim.cfg, speed=self.target_speed)
        self.task = CourseTask(self.navigator, self.target_speed, self.target_length,
                               cfg.max_episode_time, cfg.reward)  # fmt: skip
        self.task.start(self.sim.state)
        self.episode_time = 0.0
        self._plan()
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

    def _start_noise(self, rng: np.random.Generator) -> None:
        """This episode's observation-noise std (``observation_noise``, plus a draw in
        [0, ``randomise.observation_noise``]) and the generator of its noise."""
        cfg = self.config
        std = cfg.observation_noise
        randomise = cfg.randomise
        if randomise.observation_noise:
            # the noise-free coin is drawn only when asked for, so older draws keep their order
            p_free = randomise.noise_free_fraction
            noise_free = bool(p_free) and rng.uniform() < p_free
            draw = float(rng.uniform(0.0, 1.0))
            std += 0.0 if noise_free else draw * randomise.observation_noise
        self._noise_std = float(std)
        self._noise_rng = self._sensed_rng = self._estimator = self._soc_filter = None
        self._estimated = None
        if std > 0.0:
            seed = int(rng.integers(0, 2**31 - 1))
            self._noise_rng = np.random.default_rng(seed)
            self._sensed_rng = np.random.default_rng([seed, 1])  # the controllers' own stream
            if cfg.state_estimator:
                soc = self.sim.power.battery.soc if self.sim.power is not None else 1.0
                self._soc_filter = RandomWalkFilter(np.array([soc]), np.array([std]), SOC_DRIFT)
        self.conditions["observation_noise"] = self._noise_std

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
            self.sim.set_friction_scale(friction)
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
        sim, act = self.sim, self.action_type
        a = act.checked(action)
        torque = self._traction_limited(
            self._lagged(act.wheel_torque(a, sim.cfg.drive.max_wheel_torque))
        )
        sim.step(DriveCommand(wheel_torque=torque), self._substeps)
        step_time = self._substeps * sim.dt
        self.episode_time += step_time
        out = self.task.step(sim, a, self.previous_action, step_time)
        if out.problem is not None:  # the world keeps no state of its failure: a fresh one
            self._failed = True
            info = self._info(out.terms, NUMERICAL_FAILURE) | {"failure": out.problem}
            obs = np.zeros(self.observation_space.shape, dtype=np.float32)
            return obs, out.reward, True, False, info
        self.previous_action = a
        info = self._info(out.terms, out.reason)
        if out.reason is None:
            self._plan()
        if self.render_mode == "human":
            self.render()
        return self._observation(), out.reward, out.terminated, out.truncated, info

    def _plan(self) -> None:
        """The action type's preparation for the next action, where it has one (the residual's
        navigator torques, from the sensed state or with ``state_estimator`` the estimate;
        asking for the sensed state draws its noise)."""
        if self.action_type.plans:
            state = self.estimated_state if self.config.state_estimator else self.sensed_state
            self.action_type.plan(self.task, state, self.step_time)

    @property
    def sensed_state(self) -> Any:
        """The vehicle's state as a controller's sensors give it this step: the simulator's
        without observation noise; with it, a copy with the same noise in physical units
        (:func:`~skidsteer_env.envs.observations.sensed_state`), one draw per step."""
        if self._sensed_rng is None:
            return self.sim.state
        if self._sensed is None or self._sensed[0] is not self.sim.state:
            state = self.sim.state
            self._sensed = (state, sensed_state(state, self._sensed_rng, self._noise_std))
        return self._sensed[1]

    @property
    def estimated_state(self) -> Any:
        """The vehicle's state as a Kalman filter of the sensed states gives it
        (:class:`~skidsteer_env.control.estimator.StateEstimator`, told of ``sensor_noise``):
        the simulator's without observation noise. One filter per episode, updated once per
        step, whoever asks (the filtered observation, a tracker run as a policy)."""
        if self._sensed_rng is None:
            return self.sim.state
        if self._estimated is None or self._estimated[0] is not self.sim.state:
            if self._estimator is None:
                self._estimator = StateEstimator(self.sensor_noise)
            state = self.sim.state
            self._estimated = (state, self._estimator.estimate(self.sensed_state))
        return self._estimated[1]

    @property
    def noise_std(self) -> float:
        """This episode's observation-noise std, in the observation's scaled units (0: none)."""
        return self._noise_std

    @property
    def sensor_noise(self) -> dict[str, np.ndarray] | None:
        """This episode's sensor noise std by sensed block, in physical units
        (:func:`~skidsteer_env.envs.observations.sensor_std`), or None without noise: what a
        state estimator is told of its sensors."""
        return sensor_std(self._noise_std) if self._noise_std > 0.0 else None

    def _lagged(self, torque: np.ndarray) -> np.ndarray:
        """The wheel torques (6,) N m applied this step for the ``torque`` asked: through the
        first-order lag ``torque_time_constant`` (exact over a step held constant: the
        ``torque_lag`` effect's kernel), or as asked without one."""
        if self._torque_decay is None:
            return torque
        lag(torque, self._torque_decay, self._torque)
        return self._torque.copy()

    def _traction_limited(self, torque: np.ndarray) -> np.ndarray:
        """The wheel torques (6,) N m after ``slip_limit``'s traction control, each wheel's slip
        speed against its side's ground speed (v -+ r b / 2), or ``torque`` without it."""
        cfg = self.config
        if cfg.slip_limit is None:
            return torque
        state = self.sim.state
        ground = side_ground_speeds(state, self.navigator.track)[WHEELS.side]
        slip = state.wheel_speed * self.sim.cfg.tire.radius - ground
        gain = cfg.slip_gain * self.sim.cfg.drive.max_wheel_torque
        return slip_limited(torque, slip, ground, cfg.slip_limit, gain, cfg.slip_speed_floor)

    @property
    def step_time(self) -> float:
        """Seconds of simulated time per environment step (whole physics substeps)."""
        return self._substeps * self.sim.dt

    @property
    def speed_target(self) -> float:
        """The speed target (m/s) where the vehicle is on the path."""
        return self.task.speed_target

    def _observation(self) -> np.ndarray:
        """The observation (module docstring), float32 (n_obs,)."""
        if self._soc_filter is None:  # no state_estimator option, or no noise
            return self.observation_layout.observe(self, self._noise_rng, self._noise_std)
        state = self.estimated_state
        soc = None
        if self.sim.power is not None:  # the gauge's noise, filtered as a slow random walk
            gauge = self.sim.power.battery.soc + self._noise_rng.normal(0.0, self._noise_std)
            self._soc_filter.predict(self.step_time)
            self._soc_filter.update(np.array([gauge]))
            soc = float(self._soc_filter.x[0])
        view = EstimatedView(self, state, soc)
        return self.observation_layout.observe(self, None, 0.0, sensed=view)

    def mirror_maps(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """This environment's :func:`mirror_maps` (its action type and observation extras)."""
        return self.observation_layout.mirror_maps()

    def _info(self, terms: dict[str, float], outcome: str | None = None) -> dict[str, Any]:
        course = self.course.id if self.course is not None else None
        return self.task.info(self.sim.state, terms, outcome, self.episode_time, course)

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


def _layout(action_type: str, observation_extras: tuple[str, ...] | list[str]) -> ObservationLayout:
    return ObservationLayout(make_action_type(action_type), observation_extras)


def mirror_maps(
    action_type: str = "sides", observation_extras: tuple[str, ...] | list[str] = ()
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The left-right mirror image of an observation and an action of the environment made
    with ``action_type`` and ``observation_extras``: ``obs[..., perm] * sign`` and
    ``action[..., action_perm]`` (see "Mirror symmetry" in the module docs). Shapes (n_obs,),
    (n_obs,), (n_act,)."""
    return _layout(action_type, observation_extras).mirror_maps()


def observation_structure(
    action_type: str = "sides", observation_extras: tuple[str, ...] | list[str] = ()
) -> dict[str, int]:
    """The observation's blocks (name -> entries, in order) of the environment made with
    ``action_type`` and ``observation_extras``."""
    return _layout(action_type, observation_extras).structure
