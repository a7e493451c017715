"""The options of ``SkidSteer/CourseFollowing-v0`` (its keyword arguments), checked when the
environment is made: every value is checked for type, finiteness and range there, with a message
naming the option and what is allowed (a :class:`~skidsteer_env.errors.ConfigError`, which is a
``ValueError``), so that nothing fails later, mid-training, at a ``reset``.
"""

from __future__ import annotations

import math
import os
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field, fields
from numbers import Real
from typing import Any

import numpy as np

from skidsteer_env.config.course import MAX_SPEED_M_S
from skidsteer_env.config.vehicle import VehicleConfig
from skidsteer_env.errors import ConfigError

SOURCE = "SkidSteer/CourseFollowing-v0"
ACTION_TYPES = ("sides", "six", "residual")
MIN_DISTANCE_M = 10.0  # two vehicle lengths: a shorter stretch is no episode
MAX_DISTANCE_M = 100_000.0
MAX_EPISODE_TIME_S = 86_400.0
RANDOM_LENGTH_M = (50.0, 5000.0)  # procedural course lengths the environment accepts
MAX_REWARD_WEIGHT = 1000.0
MAX_RANDOMISATION = 0.9
RENDER_SIZE = (16, 4096)  # pixels, each side
MAX_OBSERVATION_NOISE = 1.0  # standard deviation, in the observation's scaled units
OBSERVATION_EXTRAS = ("previous_action", "speed_ahead", "error_integrals")  # optional entries


@dataclass(frozen=True)
class RewardWeights:
    """Weights of the reward terms (see the environment's docstring); each in [0, 1000]."""

    progress: float = 1.0
    cross_track: float = 0.5
    # 0 by default, as overspeed. The per-step cross_track sums to w x mean |e| x time / step,
    # so driving faster cuts it; charged per metre of capped progress, |e| sums to w x (integral
    # of |e| ds) / (target x step time) at any speed, as the benchmark's tracking figure does.
    cross_track_per_metre: float = 0.0
    heading: float = 0.3
    energy: float = 0.05
    attitude: float = 1.0
    action_rate: float = 0.05
    # 0 by default: the shipped policies were trained without it. The capped progress alone
    # leaves speeding free (a pure PPO drove 6 m/s for a 3 m/s target): TRAINING.md.
    overspeed: float = 0.0
    # 0 by default, as overspeed. Under the target the capped progress sums to the distance over
    # (target x step time) at any speed: driving slowly costs only the discount (TRAINING.md).
    underspeed: float = 0.0
    terminal: float = 20.0

    def __post_init__(self) -> None:
        for f in fields(self):
            number(f"reward.{f.name}", getattr(self, f.name), 0.0, MAX_REWARD_WEIGHT)


@dataclass(frozen=True)
class Randomisation:
    """Domain randomisation, relative half-widths drawn uniformly at each reset, in [0, 0.9]."""

    mass: float = 0.0  # chassis mass
    cg_height: float = 0.0  # m, CG height offset
    friction: float = 0.0  # hard-ground friction scale
    soil: float = 0.0  # soft-soil strength (cohesion, Bekker moduli), in 5 levels (cached tables)
    speed: float = 0.0  # speed target
    soc: float = 0.0  # battery state of charge at the start, about the pack's initial_soc

    def __post_init__(self) -> None:
        for f in fields(self):
            number(f"randomise.{f.name}", getattr(self, f.name), 0.0, MAX_RANDOMISATION)


@dataclass(frozen=True)
class StartPerturbation:
    """The start pose and speed drawn at each reset (uniformly; all 0: the course's start at
    rest). The draws follow every other draw of the reset, so switching them on leaves the
    episode's course, vehicle and soil as they were."""

    lateral_m: float = 0.0  # m, offset across the path, drawn in [-lateral_m, lateral_m]
    heading_deg: float = 0.0  # deg, yaw offset, drawn in [-heading_deg, heading_deg]
    speed_m_s: float = 0.0  # m/s, forward speed at the start, drawn in [0, speed_m_s]

    def __post_init__(self) -> None:
        number("start_perturbation.lateral_m", self.lateral_m, 0.0, 5.0, unit="m")
        number("start_perturbation.heading_deg", self.heading_deg, 0.0, 30.0, unit="deg")
        number("start_perturbation.speed_m_s", self.speed_m_s, 0.0, 5.0, unit="m/s")

    @property
    def active(self) -> bool:
        """Whether any start value is perturbed."""
        return bool(self.lateral_m or self.heading_deg or self.speed_m_s)


@dataclass(frozen=True)
class CourseFollowingConfig:
    """Everything an episode is made of; the environment's keyword arguments (checked here)."""

    course: str = "random"  # course id, course file, or "random" (procedural, per episode)
    target_speed: float | None = None  # m/s, everywhere; None: the course's speed profile
    speed_profile: tuple[tuple[float, float], ...] | None = None  # ((s m, v m/s), ...), linear
    terrain: str | None = None  # cover the course with one soil
    vehicle: str | VehicleConfig = "prototype"
    overrides: dict[str, Any] = field(default_factory=dict)
    control_rate: float = 20.0  # Hz: the navigator's rate, so baseline and agents act alike
    action_type: str = "sides"  # "sides", "six" or "residual" (on top of the navigator)
    residual_scale: float = 0.2  # residual actions: fraction of the maximum wheel torque
    reward: RewardWeights = field(default_factory=RewardWeights)
    randomise: Randomisation = field(default_factory=Randomisation)
    max_episode_time: float = 120.0  # s
    max_distance: float | None = None  # m: the episode covers only this much of the course
    random_difficulty: float = 0.5  # procedural courses: difficulty drawn in [0, this]
    random_length: float = 300.0  # m
    start_perturbation: StartPerturbation = field(default_factory=StartPerturbation)
    observation_noise: float = 0.0  # std of Gaussian noise on each scaled observation entry
    observation_extras: tuple[str, ...] = ()  # entries appended to the observation, in order
    render_width: int = 320
    render_height: int = 240
    render_camera: str = "chase"  # chase, side, top or free (skidsteer_env.view.cameras)

    @classmethod
    def from_kwargs(cls, kwargs: Mapping[str, Any]) -> CourseFollowingConfig:
        """The checked options from keyword arguments (``reward``/``randomise`` may be dicts)."""
        names = [f.name for f in fields(cls)]
        unknown = sorted(set(kwargs) - set(names))
        if unknown:
            raise TypeError(f"unknown options {unknown}; allowed: {', '.join(names)}")
        data = dict(kwargs)
        for key, section in SECTIONS.items():
            data[key] = _section(key, section, data.get(key, section()))
        if "observation_extras" in data:
            data["observation_extras"] = _extras(data["observation_extras"])
        return cls(**data)

    def __post_init__(self) -> None:
        self._check_course()
        number("control_rate", self.control_rate, 0.5, 100.0, unit="Hz")
        if self.action_type not in ACTION_TYPES:
            raise ConfigError(
                SOURCE, "action_type", repr(self.action_type), ", ".join(ACTION_TYPES)
            )
        number("residual_scale", self.residual_scale, 0.0, 2.0, lo_open=True)
        number("max_episode_time", self.max_episode_time, 0.0, MAX_EPISODE_TIME_S, True, "s")
        if self.max_distance is not None:
            number("max_distance", self.max_distance, MIN_DISTANCE_M, MAX_DISTANCE_M, unit="m")
        number("random_difficulty", self.random_difficulty, 0.0, 1.0)
        number("random_length", self.random_length, *RANDOM_LENGTH_M, unit="m")
        for key in ("render_width", "render_height"):
            whole_number(key, getattr(self, key), *RENDER_SIZE)
        from skidsteer_env.view.cameras import CAMERAS

        if self.render_camera not in CAMERAS:
            raise ConfigError(SOURCE, "render_camera", _got(self.render_camera), ", ".join(CAMERAS))
        if self.target_speed is not None:
            number("target_speed", self.target_speed, 0.0, MAX_SPEED_M_S, True, "m/s")
        if self.speed_profile is not None:
            check_profile(self.speed_profile)
        number("observation_noise", self.observation_noise, 0.0, MAX_OBSERVATION_NOISE)
        _extras(self.observation_extras)

    def _check_course(self) -> None:
        """Types of the course, vehicle, terrain and overrides (their content is checked when
        they are loaded, at construction too)."""
        if not isinstance(self.course, (str, os.PathLike)):
            raise ConfigError(
                SOURCE, "course", _got(self.course), "a course id, a course file or 'random'"
            )
        if not isinstance(self.vehicle, (str, os.PathLike, VehicleConfig)):
            raise ConfigError(
                SOURCE,
                "vehicle",
                _got(self.vehicle),
                "a vehicle name, a YAML path or a VehicleConfig",
            )
        if self.terrain is not None:
            if not isinstance(self.terrain, str):
                raise ConfigError(
                    SOURCE,
                    "terrain",
                    _got(self.terrain),
                    "None or a soil name (skidsteer terrains)",
                )
            from skidsteer_env.terrain.ground import as_terrain

            as_terrain(self.terrain)  # an unknown soil fails here, with the library's names
        if not isinstance(self.overrides, (Mapping, Iterable)) or isinstance(self.overrides, str):
            allowed = '{"chassis.mass": 9500} or ["KEY=VALUE", ...]'
            raise ConfigError(SOURCE, "overrides", _got(self.overrides), allowed)


SECTIONS: dict[str, type] = {
    "reward": RewardWeights,
    "randomise": Randomisation,
    "start_perturbation": StartPerturbation,
}


def _extras(value: Any) -> tuple[str, ...]:
    """``observation_extras`` as a tuple of known, distinct names (a ConfigError otherwise)."""
    allowed = "a list of distinct names from " + ", ".join(OBSERVATION_EXTRAS)
    if isinstance(value, str) or not isinstance(value, Iterable):
        raise ConfigError(SOURCE, "observation_extras", _got(value), allowed)
    names = tuple(value)
    if any(n not in OBSERVATION_EXTRAS for n in names) or len(set(names)) != len(names):
        raise ConfigError(SOURCE, "observation_extras", _got(value), allowed)
    return names


def _section(key: str, cls: type, value: Any) -> Any:
    """``reward`` or ``randomise`` from a mapping (unknown keys named) or an instance."""
    if isinstance(value, cls):
        return value
    if not isinstance(value, Mapping):
        raise ConfigError(SOURCE, key, _got(value), f"a mapping or a {cls.__name__}")
    known = [f.name for f in fields(cls)]
    unknown = sorted(set(value) - set(known))
    if unknown:
        raise ConfigError(SOURCE, f"{key}.{unknown[0]}", "unknown key", "keys " + ", ".join(known))
    return cls(**value)


def _got(value: Any) -> str:
    return f"got {value!r} ({type(value).__name__})"


def number(
    key: str, value: Any, lo: float, hi: float, lo_open: bool = False, unit: str = ""
) -> float:
    """``value`` as a float if it is a finite real number in [lo, hi] ((lo, hi] with
    ``lo_open``); else a ConfigError naming ``key`` and the range."""
    ok = isinstance(value, Real) and not isinstance(value, bool) and math.isfinite(value)
    ok = ok and (value > lo if lo_open else value >= lo) and value <= hi
    if not ok:
        op = ">" if lo_open else ">="
        allowed = f"a finite number {op} {lo:g} and <= {hi:g}" + (f" {unit}" if unit else "")
        raise ConfigError(SOURCE, key, _got(value), allowed)
    return float(value)


def whole_number(key: str, value: Any, lo: int, hi: int) -> int:
    """``value`` if it is an int in [lo, hi]; else a ConfigError naming ``key``."""
    if not (isinstance(value, (int, np.integer)) and not isinstance(value, bool)) or not (
        lo <= value <= hi
    ):
        raise ConfigError(SOURCE, key, _got(value), f"a whole number in [{lo}, {hi}]")
    return int(value)


def check_profile(profile: Any) -> None:
    """A speed profile is ((s m, v m/s), ...) with s increasing and v in (0, 25] m/s."""
    key = "speed_profile"
    try:
        s_v = np.asarray(profile, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ConfigError(SOURCE, key, f"not (s, v) pairs: {exc}", "((s m, v m/s), ...)") from None
    if s_v.ndim != 2 or s_v.shape[1] != 2 or len(s_v) < 1 or not np.all(np.isfinite(s_v)):
        raise ConfigError(SOURCE, key, "not finite (s, v) pairs", "((s m, v m/s), ...)")
    if np.any(np.diff(s_v[:, 0]) <= 0):
        raise ConfigError(SOURCE, key, "arc lengths s do not increase", "increasing s")
    if np.any(s_v[:, 1] <= 0) or np.any(s_v[:, 1] > MAX_SPEED_M_S):
        raise ConfigError(SOURCE, key, "a speed out of range", "speeds in (0, 25] m/s")
