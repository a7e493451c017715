"""The options of ``SkidSteer/CourseFollowing-v0`` (its keyword arguments), checked when the
environment is made: every value is checked for type, finiteness and range there, with a message
naming the option and what is allowed (a :class:`~skidsteer_env.errors.ConfigError`, which is a
``ValueError``), so that nothing fails later, mid-training, at a ``reset``.
"""

from __future__ import annotations

import math
import os
from collections.abc import Iterable, Mapping
from numbers import Real
from typing import Annotated, Any, ClassVar

import numpy as np
from pydantic import Field, PlainValidator

from skidsteer_env.config.base import KeyedValueError
from skidsteer_env.config.checked import (
    CheckedSection,
    Number,
    Whole,
    got,
    number_field,
    whole_field,
)
from skidsteer_env.config.course import MAX_SPEED_M_S
from skidsteer_env.config.vehicle import VehicleConfig
from skidsteer_env.envs.actions import ACTION_CLASSES
from skidsteer_env.envs.observations import OBSERVATION_EXTRAS
from skidsteer_env.errors import ConfigError

SOURCE = "SkidSteer/CourseFollowing-v0"
ACTION_TYPES = tuple(ACTION_CLASSES)  # sides, six, residual
MIN_DISTANCE_M = 10.0  # two vehicle lengths: a shorter stretch is no episode
MAX_DISTANCE_M = 100_000.0
MAX_EPISODE_TIME_S = 86_400.0
RANDOM_LENGTH_M = (50.0, 5000.0)  # procedural course lengths the environment accepts
MAX_REWARD_WEIGHT = 1000.0
MAX_RANDOMISATION = 0.9
RENDER_SIZE = (16, 4096)  # pixels, each side
MAX_OBSERVATION_NOISE = 1.0  # standard deviation, in the observation's scaled units


class OptionSection(CheckedSection):
    """A section of the environment's options: its errors name ``SOURCE``."""

    SOURCE: ClassVar[str] = SOURCE


def _weight(default: float, doc: str) -> Any:
    return number_field(default, 0.0, MAX_REWARD_WEIGHT, f"weight of the {doc} term")


def _half_width(doc: str) -> Any:
    return number_field(0.0, 0.0, MAX_RANDOMISATION, f"{doc}, relative half-width")


class RewardWeights(OptionSection):
    """Weights of the reward terms (see the environment's docstring); each in [0, 1000]."""

    KEY: ClassVar[str] = "reward"

    progress: Number = _weight(1.0, "progress (capped at the target speed)")
    cross_track: Number = _weight(0.5, "cross-track error, per step")
    # 0 by default, as overspeed. The per-step cross_track sums to w x mean |e| x time / step,
    # so driving faster cuts it; charged per metre of capped progress, |e| sums to w x (integral
    # of |e| ds) / (target x step time) at any speed, as the benchmark's tracking figure does.
    cross_track_per_metre: Number = _weight(0.0, "cross-track error, per metre of progress")
    heading: Number = _weight(0.3, "heading error")
    energy: Number = _weight(0.05, "energy drawn, per 100 kJ")
    attitude: Number = _weight(1.0, "roll and pitch beyond their limit")
    action_rate: Number = _weight(0.05, "action change")
    # 0 by default: the shipped policies were trained without it. The capped progress alone
    # leaves speeding free (a pure PPO drove 6 m/s for a 3 m/s target).
    overspeed: Number = _weight(0.0, "progress beyond the target speed's")
    # 0 by default, as overspeed. Under the target the capped progress sums to the distance over
    # (target x step time) at any speed: driving slowly costs only the discount.
    underspeed: Number = _weight(0.0, "progress short of the target speed's")
    terminal: Number = _weight(20.0, "episode's end (+ completed, - failed)")


class Randomisation(OptionSection):
    """Domain randomisation, drawn uniformly at each reset: relative half-widths in [0, 0.9], and
    an observation-noise std."""

    KEY: ClassVar[str] = "randomise"

    mass: Number = _half_width("chassis mass")
    cg_height: Number = _half_width("CG height offset (m per unit)")
    friction: Number = _half_width("hard-ground friction scale")
    # in 5 levels (cached tables)
    soil: Number = _half_width("soft-soil strength (cohesion, Bekker moduli)")
    speed: Number = _half_width("speed target")
    soc: Number = _half_width("battery state of charge at the start, about initial_soc")
    # absolute, not relative: the noise std is already in the observation's scaled units
    observation_noise: Number = number_field(
        0.0, 0.0, MAX_OBSERVATION_NOISE,
        "observation-noise std drawn in [0, this] and added to observation_noise",
    )  # fmt: skip
    # a policy trained almost always under noise stops tracking finely without it: a share of
    # noise-free episodes keeps both regimes in the training distribution
    noise_free_fraction: Number = number_field(
        0.0, 0.0, 1.0, "share of episodes whose randomised observation noise is 0"
    )


class StartPerturbation(OptionSection):
    """The start pose and speed drawn at each reset (uniformly; all 0: the course's start at
    rest). The draws follow every other draw of the reset, so switching them on leaves the
    episode's course, vehicle and soil as they were."""

    KEY: ClassVar[str] = "start_perturbation"

    lateral_m: Number = number_field(
        0.0, 0.0, 5.0, "offset across the path, drawn in [-lateral_m, lateral_m]", "m"
    )
    heading_deg: Number = number_field(
        0.0, 0.0, 30.0, "yaw offset, drawn in [-heading_deg, heading_deg]", "deg"
    )
    speed_m_s: Number = number_field(
        0.0, 0.0, 5.0, "forward speed at the start, drawn in [0, speed_m_s]", "m/s"
    )

    @property
    def active(self) -> bool:
        """Whether any start value is perturbed."""
        return bool(self.lateral_m or self.heading_deg or self.speed_m_s)


def _refuse(value: Any, allowed: str) -> KeyedValueError:
    return KeyedValueError("", got(value), allowed)


def _course(value: Any) -> str | os.PathLike:
    if not isinstance(value, (str, os.PathLike)):
        raise _refuse(value, "a course id, a course file or 'random'")
    return value


def _vehicle(value: Any) -> str | os.PathLike | VehicleConfig:
    if not isinstance(value, (str, os.PathLike, VehicleConfig)):
        raise _refuse(value, "a vehicle name, a YAML path or a VehicleConfig")
    return value


def _terrain(value: Any) -> str | None:
    """None or a known soil (an unknown one fails with the library's names)."""
    if value is None:
        return None
    if not isinstance(value, str):
        raise _refuse(value, "None or a soil name (skidsteer terrains)")
    from skidsteer_env.terrain.ground import as_terrain

    as_terrain(value)
    return value


def _overrides(value: Any) -> dict[str, Any] | tuple[str, ...]:
    if isinstance(value, Mapping):
        return dict(value)
    if isinstance(value, str) or not isinstance(value, Iterable):
        raise _refuse(value, '{"chassis.mass": 9500} or ["KEY=VALUE", ...]')
    return tuple(value)


def _action_type(value: Any) -> str:
    if value not in ACTION_TYPES:
        raise KeyedValueError("", repr(value), ", ".join(ACTION_TYPES))
    return value


def _camera(value: Any) -> str:
    from skidsteer_env.view.cameras import CAMERAS

    if value not in CAMERAS:
        raise _refuse(value, ", ".join(CAMERAS))
    return value


def _profile(value: Any) -> tuple[tuple[float, float], ...] | None:
    """None or ((s m, v m/s), ...) as checked by :func:`check_profile`."""
    if value is None:
        return None
    check_profile(value)
    return tuple((float(s), float(v)) for s, v in np.asarray(value, dtype=float))


class CourseFollowingConfig(OptionSection):
    """Everything an episode is made of; the environment's keyword arguments (checked here)."""

    course: Annotated[str | os.PathLike, PlainValidator(_course)] = Field(
        "random", description='course id, course file, or "random" (procedural, per episode)'
    )
    target_speed: Number | None = number_field(
        None, 0.0, MAX_SPEED_M_S, "speed target everywhere; None: the course's profile", "m/s",
        lo_open=True,
    )  # fmt: skip
    speed_profile: Annotated[tuple[tuple[float, float], ...] | None, PlainValidator(_profile)] = (
        Field(None, description="((s m, v m/s), ...), linear between the points")
    )
    terrain: Annotated[str | None, PlainValidator(_terrain)] = Field(
        None, description="cover the course with one soil"
    )
    vehicle: Annotated[str | os.PathLike | VehicleConfig, PlainValidator(_vehicle)] = Field(
        "prototype", description="vehicle name, YAML path or VehicleConfig"
    )
    overrides: Annotated[dict[str, Any] | tuple[str, ...], PlainValidator(_overrides)] = Field(
        default_factory=dict, description="dotted vehicle overrides, as --set"
    )
    control_rate: Number = number_field(
        20.0, 0.5, 100.0, "the agent's rate (the navigator's, so both act alike)", "Hz"
    )
    action_type: Annotated[str, PlainValidator(_action_type)] = Field(
        "sides", description='"sides", "six" or "residual" (on top of the navigator)'
    )
    residual_scale: Number = number_field(
        0.2, 0.0, 2.0, "residual actions: fraction of the maximum wheel torque", lo_open=True
    )
    torque_time_constant: Number = number_field(
        0.0, 0.0, 1.0, "first-order lag on the wheel torques the action asks for; 0: none", "s"
    )
    slip_limit: Number | None = number_field(
        None, 0.0, 0.95, "traction control on each wheel: largest slip ratio (None: off)",
        lo_open=True,
    )  # fmt: skip
    slip_gain: Number = number_field(
        0.2, 0.0, 10.0, "traction control: torque cut per m/s of excess slip, of max torque",
        lo_open=True,
    )  # fmt: skip
    slip_speed_floor: Number = number_field(
        2.0, 0.0, 10.0, "traction control: slip speed always allowed", "m/s"
    )
    reward: RewardWeights = Field(default_factory=RewardWeights, description="reward weights")
    randomise: Randomisation = Field(
        default_factory=Randomisation, description="domain randomisation"
    )
    max_episode_time: Number = number_field(
        120.0, 0.0, MAX_EPISODE_TIME_S, "episode time limit", "s", lo_open=True
    )
    max_distance: Number | None = number_field(
        None, MIN_DISTANCE_M, MAX_DISTANCE_M, "the episode covers only this much of the course",
        "m",
    )  # fmt: skip
    random_difficulty: Number = number_field(
        0.5, 0.0, 1.0, "procedural courses: difficulty drawn in [0, this]"
    )
    random_length: Number = number_field(300.0, *RANDOM_LENGTH_M, "procedural courses: length", "m")
    start_perturbation: StartPerturbation = Field(
        default_factory=StartPerturbation, description="start pose and speed drawn at reset"
    )
    observation_noise: Number = number_field(
        0.0, 0.0, MAX_OBSERVATION_NOISE, "std of Gaussian noise on each scaled observation entry"
    )
    state_estimator: bool = Field(
        False, description="under noise: the sensed entries from a Kalman estimate of the state"
    )
    observation_extras: Annotated[tuple[str, ...], PlainValidator(_extras)] = Field(
        (), description="entries appended to the observation, in order"
    )
    render_width: Whole = whole_field(320, *RENDER_SIZE, "rendered image width, pixels")
    render_height: Whole = whole_field(240, *RENDER_SIZE, "rendered image height, pixels")
    render_camera: Annotated[str, PlainValidator(_camera)] = Field(
        "chase", description="chase, side, top or free (skidsteer_env.view.cameras)"
    )

    @classmethod
    def from_kwargs(cls, kwargs: Mapping[str, Any]) -> CourseFollowingConfig:
        """The checked options from keyword arguments (a section may be a dict or the
        section); an unknown option is a TypeError, as for any function."""
        names = list(cls.model_fields)
        unknown = sorted(set(kwargs) - set(names))
        if unknown:
            raise TypeError(f"unknown options {unknown}; allowed: {', '.join(names)}")
        return cls(**kwargs)


SECTIONS: dict[str, type[OptionSection]] = {
    "reward": RewardWeights,
    "randomise": Randomisation,
    "start_perturbation": StartPerturbation,
}


def _extras(value: Any) -> tuple[str, ...]:
    """``observation_extras`` as a tuple of known, distinct names (refused otherwise)."""
    allowed = "a list of distinct names from " + ", ".join(OBSERVATION_EXTRAS)
    if isinstance(value, str) or not isinstance(value, Iterable):
        raise _refuse(value, allowed)
    names = tuple(value)
    if any(n not in OBSERVATION_EXTRAS for n in names) or len(set(names)) != len(names):
        raise _refuse(value, allowed)
    return names


def number(
    key: str, value: Any, lo: float, hi: float, lo_open: bool = False, unit: str = ""
) -> float:
    """``value`` as a float if it is a finite real number in [lo, hi] ((lo, hi] with
    ``lo_open``); else a ConfigError naming ``key`` and the range (a method's argument, such
    as ``set_difficulty``'s, checked as an option is)."""
    ok = isinstance(value, Real) and not isinstance(value, bool) and math.isfinite(value)
    ok = ok and (value > lo if lo_open else value >= lo) and value <= hi
    if not ok:
        op = ">" if lo_open else ">="
        allowed = f"a finite number {op} {lo:g} and <= {hi:g}" + (f" {unit}" if unit else "")
        raise ConfigError(SOURCE, key, got(value), allowed)
    return float(value)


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
