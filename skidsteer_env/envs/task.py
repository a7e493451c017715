"""The course-following task: where the vehicle is on the path (progress, lateral and heading
errors, the speed target there, the error integrals), when an episode ends, and what a step
earns. ``CourseFollowing-v0`` asks it after every step; it reads the simulator and never acts
on it, so a driver other than the environment can ask it the same (make it after
``Simulator.reset``, call :meth:`CourseTask.start`, then :meth:`CourseTask.step` after each
control step).

Ends: the same as ``skidsteer run``'s (``scenarios.course_run.RunMonitor``): completed (within
0.5 m of ``target_length``), rollover, left the course, stuck, each terminating the episode; the
time limit truncates it. A state gone non-finite or unphysical (``skidsteer_env.health``)
terminates it as a ``numerical failure`` before anything else is read.
"""

from __future__ import annotations

import math
from typing import Any, NamedTuple

import numpy as np

from skidsteer_env.control.navigator import Navigator, TrackingErrors
from skidsteer_env.control.path import Path, wrap_angle
from skidsteer_env.envs.rewards import Reward, StepMeasures
from skidsteer_env.health import state_problem
from skidsteer_env.kernel import Direct, kernel
from skidsteer_env.scenarios.course_run import RunMonitor

NUMERICAL_FAILURE = "numerical failure"
TIME_LIMIT = "time limit"
SPEED_RANGE_M_S = (0.5, 25.0)  # speed targets are kept within this
INTEGRAL_LIMITS = (10.0, 5.0)  # the error integrals' clamps: speed (m/s) x s, lateral (m) x s


class StepOutcome(NamedTuple):
    """What a step earned and whether it ended the episode."""

    terms: dict[str, float]  # the reward terms (``envs.rewards``)
    reward: float  # their sum
    terminated: bool
    truncated: bool
    reason: str | None  # why it ended (``RunMonitor.reason``, or NUMERICAL_FAILURE), else None
    problem: str | None = None  # a numerical failure: what was unphysical


def episode_path(path: Path, scale: float, target_speed: float | None,
                 speed_profile: Any = None) -> Path:  # fmt: skip
    """The course ``path`` with an episode's speed profile (m/s per waypoint: the course's, or
    ``speed_profile`` ((s m, v m/s), ...) if given, scaled by ``scale`` and kept within
    :data:`SPEED_RANGE_M_S`), or with none when ``target_speed`` holds everywhere."""
    if target_speed is not None:
        return Path(path.points)
    speeds = path.speeds
    if speed_profile is not None:
        s_v = np.asarray(speed_profile, dtype=float)
        speeds = np.interp(path.s, s_v[:, 0], s_v[:, 1])
    if speeds is None:
        return Path(path.points)
    return Path(path.points, np.clip(speeds * scale, *SPEED_RANGE_M_S))


class CourseTask:
    """Follow ``navigator.path`` to ``target_length`` m within ``time_limit`` s at the speed
    target (the path's profile, ``target_speed`` where it has none), earning the reward terms
    weighted by ``weights`` (:class:`~skidsteer_env.envs.options.RewardWeights`).

    The errors are the navigator's (``navigator.errors``): the navigator's own commands and
    :class:`RunMonitor` read them where the task writes them."""

    def __init__(self, navigator: Navigator, target_speed: float, target_length: float,
                 time_limit: float, weights: Any) -> None:  # fmt: skip
        self.navigator, self.path = navigator, navigator.path
        self.target_speed, self.target_length = target_speed, target_length
        self.reward = Reward(weights)
        self.monitor = RunMonitor(navigator, target_length, time_limit, check_every=None)
        self.integrals = np.zeros(2)  # speed error (m/s) x s, lateral error (m) x s
        self.bus_energy_j = 0.0  # drawn from the bus since the start
        self._target_at = (math.nan, math.nan)  # (s m, speed target m/s there)
        self._s_prev = 0.0

    @property
    def errors(self) -> TrackingErrors:
        return self.navigator.errors

    @property
    def speed_target(self) -> float:
        """The speed target (m/s) where the vehicle is on the path (looked up once for each
        place: a step asks for it several times)."""
        s = self.errors.s
        if s != self._target_at[0]:  # (NaN at the start of an episode)
            self._target_at = (s, self.path.speed_at(s, self.target_speed))
        return self._target_at[1]

    def start(self, state: Any) -> None:
        """Begin the episode from the vehicle ``state`` (a :class:`VehicleState`): progress is
        counted from where it is now."""
        self.locate(state)
        self._s_prev = self.errors.s

    def locate(self, state: Any) -> None:
        """Locate the vehicle ``state`` on the path: the errors and the speed target there."""
        e, position = self.navigator.errors, state.position
        x, y, _ = position.tolist()
        proj = self.navigator.locate(x, y)
        e.s, e.cross_track = proj.s, proj.lateral
        e.heading = wrap_angle(state.rpy.item(2) - proj.heading)
        e.speed_target = self.speed_target

    def step(self, sim: Any, action: np.ndarray, previous: np.ndarray, dt: float) -> StepOutcome:
        """The outcome of a control step of ``dt`` s that applied ``action`` after ``previous``
        (as the policy gave them) and left the simulator ``sim`` where it is now."""
        problem = state_problem(sim)
        if problem is not None:
            terms = self.reward.failure()
            return StepOutcome(terms, float(terms["terminal"]), True, False, NUMERICAL_FAILURE,
                               problem)  # fmt: skip
        power, st = sim.power, sim.state
        energy_j = max(power.bus_power_w if power is not None else 0.0, 0.0) * dt
        self.bus_energy_j += energy_j
        self.locate(st)
        e = self.navigator.errors
        s, rpy, target = e.s, st.rpy, e.speed_target  # (as locate left them)
        gained = s - self._s_prev
        change = squared_change(action, previous)
        m = StepMeasures(gained, target * dt, abs(e.cross_track), abs(e.heading), energy_j,
                         rpy.item(0), rpy.item(1), change)  # fmt: skip
        self._s_prev = s
        self._integrate(gained, dt, target, e.cross_track)
        monitor = self.monitor
        ended = monitor(sim)
        truncated = ended and monitor.reason == TIME_LIMIT
        terminated = ended and not truncated
        terms = self.reward(m, monitor.reason if terminated else None)
        reason = monitor.reason if ended else None
        return StepOutcome(terms, float(sum(terms.values())), terminated, truncated, reason)

    def _integrate(self, gained: float, dt: float, target: float, lateral: float) -> None:
        """Add a step of ``dt`` s that gained ``gained`` m at the speed target ``target`` m/s
        and the lateral error ``lateral`` m to the error integrals (speed error, m/s x s;
        lateral error, m x s), each clamped to +-its limit."""
        (speed_limit, lateral_limit), integrals = INTEGRAL_LIMITS, self.integrals
        speed = integrals.item(0) + (target - gained / dt) * dt
        lateral = integrals.item(1) + lateral * dt
        integrals[0] = min(max(speed, -speed_limit), speed_limit)
        integrals[1] = min(max(lateral, -lateral_limit), lateral_limit)

    def info(self, state: Any, terms: dict[str, float], reason: str | None, time_s: float,
             course: str | None) -> dict[str, Any]:  # fmt: skip
        """The step's ``info`` (the environment's docstring) for the vehicle ``state``."""
        e, (roll, pitch, _) = self.errors, state.rpy.tolist()
        return {
            "reward_terms": terms,
            "outcome": reason,
            "progress_m": e.s,
            "target_length_m": self.target_length,
            "cross_track_m": e.cross_track,
            "heading_error_rad": e.heading,
            "speed_m_s": state.speed,
            "target_speed_m_s": self.speed_target,
            "roll_deg": math.degrees(roll),
            "pitch_deg": math.degrees(pitch),
            "bus_energy_kwh": self.bus_energy_j / 3.6e6,
            "time_s": time_s,
            "course": course,
        }


def squared_change(action: np.ndarray, previous: np.ndarray) -> float:
    """The sum of the squared changes from the action ``previous`` to ``action`` (float32
    (size,) each, as the policy gave them): ``np.add.reduce((action - previous) ** 2)`` in
    float32, to the last bit. numpy sums fewer than 8 entries in order, as the kernel does;
    longer vectors, which numpy sums pairwise, are left to numpy."""
    if _small_f32(action) and _small_f32(previous):
        return _SQUARED_CHANGE.call(action, previous)
    return float(np.add.reduce((action - previous) ** 2))


@kernel
def _squared_change(action, previous):
    """:func:`squared_change` of two float32 vectors of fewer than 8 entries."""
    total = np.float32(0.0)
    for i in range(action.shape[0]):
        d = action[i] - previous[i]
        total += d * d
    return total


def _small_f32(a: np.ndarray) -> bool:
    """``a`` a contiguous float32 vector of fewer than 8 entries (the type of the
    :data:`_SQUARED_CHANGE` calls)."""
    return a.dtype == np.float32 and a.ndim == 1 and a.shape[0] < 8 and a.flags.c_contiguous


_SQUARED_CHANGE = Direct(_squared_change)  # (past numba's dispatch: the types are checked)
