"""The benchmark protocol: which episodes run, under which conditions, and what each records.

Every policy drives every course for ``episodes`` seeds. Episode ``k`` of a course has the
environment seed :func:`episode_seed` ``(seed, course, k)``, the same for every policy (a paired
comparison): it draws the start perturbation and the randomised vehicle and ground (see
:data:`DEFAULT_RANDOMISE`, :data:`DEFAULT_START`). Each episode runs in a fresh environment, so
its result depends on (policy, course, seed, settings) alone: any job count, any order, the same
numbers. An episode records its scores (:func:`episode_scores`) and, every ``segment_m`` metres
of the path, a segment's time, tracking, energy and conditions (:func:`segments`).
"""

from __future__ import annotations

import math
import zlib
from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from functools import lru_cache
from typing import Any

import numpy as np

from skidsteer_env.courses.suites import merged_options
from skidsteer_env.power.system import J_PER_KWH

# Within the training randomisation of the shipped policies (agents/ppo_residual.yaml): chassis
# mass +-10 %, hard-ground friction +-15 %, soft-soil strength 0.7-1.3 (5 levels); and the start
# state of charge 0.6 +-50 % (0.3-0.9), so that low-charge driving is seen. Relative half-widths
# (envs.options.Randomisation).
DEFAULT_RANDOMISE: dict[str, float] = {"mass": 0.1, "friction": 0.15, "soil": 0.3, "soc": 0.5}
# Offset across the path +-0.5 m, heading +-3 deg, speed 0-1 m/s (envs.options.StartPerturbation)
DEFAULT_START: dict[str, float] = {"lateral_m": 0.5, "heading_deg": 3.0, "speed_m_s": 1.0}
SEGMENT_M = 50.0  # m of path per segment of the weakness analysis
REFERENCE = "navigator"
RECORD_FORMAT = 2  # of an episode's record (2: segments carry source energy); in the store's key
PROGRESS_EVERY = 20  # steps between progress reports of an episode


@dataclass(frozen=True)
class Settings:
    """What a benchmark runs (every episode of every policy shares them)."""

    policies: tuple[str, ...]
    courses: tuple[str, ...]
    episodes: int = 10
    max_distance: float | None = None  # m of each course (None: the whole course)
    seed: int = 0
    randomise: dict[str, float] = field(default_factory=lambda: dict(DEFAULT_RANDOMISE))
    start_perturbation: dict[str, float] = field(default_factory=lambda: dict(DEFAULT_START))
    observation_noise: float = 0.0
    segment_m: float = SEGMENT_M
    # per course: environment options over the shared ones (a suite's case conditions) and
    # its number of episodes (else ``episodes``)
    course_options: dict[str, dict[str, Any]] = field(default_factory=dict)
    course_episodes: dict[str, int] = field(default_factory=dict)
    suite: str | None = None  # the suite these settings were made from, if any
    course_conditions: dict[str, str] = field(default_factory=dict)  # a case's condition set

    def env_options(self, course: str | None = None) -> dict[str, Any]:
        """The environment options of an episode on ``course``: the protocol's conditions
        (randomisation, start perturbation, observation noise), with the course's own
        options over them (mappings such as ``randomise`` merged key by key)."""
        shared = {"randomise": dict(self.randomise), "observation_noise": self.observation_noise,
                  "start_perturbation": dict(self.start_perturbation)}  # fmt: skip
        return merged_options(shared, self.course_options.get(course, {}))

    def episodes_of(self, course: str) -> int:
        """Episodes (seeds) driven on ``course``."""
        return int(self.course_episodes.get(course, self.episodes))

    def to_dict(self) -> dict[str, Any]:
        return asdict(self) | {"policies": list(self.policies), "courses": list(self.courses)}


@dataclass(frozen=True)
class Task:
    """One episode: a policy on a course with a seed."""

    policy: str
    course: str
    episode: int
    seed: int


def episode_seed(seed: int, course: str, k: int) -> int:
    """The environment seed of episode ``k`` on ``course`` (a stable hash of the three, so a
    course's seeds do not depend on which other courses run, nor on the policy)."""
    state = np.random.SeedSequence([int(seed), zlib.crc32(course.encode()), int(k)])
    return int(state.generate_state(1)[0] % (2**31 - 1))


def tasks(settings: Settings) -> list[Task]:
    """Every episode of the benchmark, in a fixed order (policy, course, episode)."""
    return [
        Task(p, c, k, episode_seed(settings.seed, c, k))
        for p in settings.policies
        for c in settings.courses
        for k in range(settings.episodes_of(c))
    ]


@lru_cache(maxsize=8)
def course_of(course: str):
    """The loaded course (cached per process)."""
    from skidsteer_env.courses import load_course

    return load_course(course)


def course_length(course: str, max_distance: float | None) -> float:
    """Metres an episode of ``course`` drives (the whole course or ``max_distance``)."""
    return min(course_of(course).length_m, max_distance or math.inf)


def time_limit(course: str, length: float) -> float:
    """An episode's time limit, s: a minute plus three times the course's cruise time."""
    return 60.0 + 3.0 * length / course_of(course).default_speed


@lru_cache(maxsize=4)
def _model(path: str):
    """A saved model (cached per process), run on one torch thread in every process: the same
    arithmetic for any job count, and no thread contention between workers."""
    import torch

    from agents import SB3Policy

    torch.set_num_threads(1)
    return SB3Policy(path)


def make_env(task: Task, settings: Settings):
    """The episode's environment (fresh) and the policy driving it."""
    import gymnasium as gym

    from agents.policies import NavigatorPolicy, is_tracker, tracker_config

    model = None if is_tracker(task.policy) else _model(task.policy)
    length = course_length(task.course, settings.max_distance)
    carried = policy_env_options(task.policy)
    options = episode_options(settings.env_options(task.course), carried, task.policy)
    env = gym.make(
        "SkidSteer/CourseFollowing-v0", course=task.course, max_distance=settings.max_distance,
        max_episode_time=time_limit(task.course, length), **options,
    )  # fmt: skip
    return env, model or NavigatorPolicy(env, tracker_config(task.policy))


def policy_env_options(policy: str) -> dict[str, Any]:
    """The environment options ``policy`` brings: those a learned policy's ``config.yaml``
    carries, a tracker's ``env.KEY=VALUE`` items (``agents.policies.tracker_env_options``)."""
    from agents.policies import is_tracker, tracker_env_options

    return tracker_env_options(policy) if is_tracker(policy) else _model(policy).env_kwargs


def check_options(settings: Settings) -> None:
    """Refuse, before any episode runs, a policy that sets an environment option a course's
    options set otherwise (:func:`episode_options`)."""
    for policy in settings.policies:
        carried = policy_env_options(policy)
        for course in settings.courses:
            episode_options(settings.env_options(course), carried, policy)


def episode_options(case: dict[str, Any], policy: dict[str, Any], name: str) -> dict[str, Any]:
    """The environment options of an episode: the case's (a suite's ``options``) and those the
    policy brings (:func:`policy_env_options`); a key both set must agree (ConfigError)."""
    from skidsteer_env.errors import ConfigError

    for key in case.keys() & policy.keys():
        if case[key] != policy[key]:
            problem = f"the policy sets {policy[key]!r}, the suite's options {case[key]!r}"
            raise ConfigError(name, key, problem, "the same value, or one of them")
    return case | policy


def run_task(
    task: Task, settings: Settings, report: Callable[[float], None] | None = None
) -> dict[str, Any]:
    """One episode in a fresh environment: ``{"row": scores and conditions, "segments": [...]}``
    (``report``: called with metres driven since its last call)."""
    env, policy = make_env(task, settings)
    try:
        trace, info, conditions = drive(env, policy, task.seed, report)
        sim = env.unwrapped.sim
        energy = sim.energy()
        course = env.unwrapped.course
        target = profile_time(env.unwrapped, info["target_length_m"])
    finally:
        env.close()
    row = asdict(task) | episode_scores(trace, info, energy) | conditions
    row["target_time_s"] = target
    row |= course_features(course, info["target_length_m"])
    return {"row": row, "segments": segments(trace, info, course, settings.segment_m)}


def drive(env: Any, policy: Any, seed: int, report: Callable[[float], None] | None = None):
    """Run the episode to its end; per-step trace (arrays), the last info and the conditions."""
    obs, info = env.reset(seed=seed)
    conditions = dict(info["conditions"])
    sim = env.unwrapped.sim
    names = ("s", "time", "cross", "roll", "bus_kwh", "source_kwh", "fuel_l", "soc")
    rows: list[tuple[float, ...]] = [_sample(info, sim)]
    done, start, shown = False, True, 0.0
    while not done:
        action, _ = policy.predict(obs, None, np.array([start]), True)
        start = False
        obs, _, terminated, truncated, info = env.step(action)
        done = terminated or truncated
        rows.append(_sample(info, sim))
        if report is not None and (done or len(rows) % PROGRESS_EVERY == 0):
            now = min(max(info["progress_m"], 0.0), info["target_length_m"])
            report(now - shown)
            shown = now
    if report is not None:
        report(info["target_length_m"] - shown)  # the rest of a course not completed
    trace = dict(zip(names, np.array(rows).T, strict=True))
    return trace, info, conditions


def profile_time(env: Any, length: float) -> float:
    """Seconds the episode's speed targets take over ``length`` m (the path's profile, or the
    one target speed): the fastest the task asks for."""
    s = np.arange(0.5, length, 1.0)
    speeds = np.array([env.path.speed_at(float(x), env.target_speed) for x in s])
    return float(np.sum(1.0 / np.maximum(speeds, 0.1)))


def _sample(info: dict[str, Any], sim: Any) -> tuple[float, ...]:
    """One step of the trace: arc length m, time s, cross-track m, roll deg, bus energy kWh,
    source energy kWh (fuel LHV + battery chemical, as the episode's; the bus energy without a
    power train), fuel l, state of charge."""
    power = sim.power
    if power is None:
        return (info["progress_m"], info["time_s"], info["cross_track_m"], info["roll_deg"],
                info["bus_energy_kwh"], info["bus_energy_kwh"], 0.0, math.nan)  # fmt: skip
    source = (power.genset.engine.fuel_j + power.battery.chemical_j) / J_PER_KWH
    return (info["progress_m"], info["time_s"], info["cross_track_m"], info["roll_deg"],
            info["bus_energy_kwh"], float(source), float(power.signals()["fuel_used_l"]),
            float(power.battery.soc))  # fmt: skip


def episode_scores(trace: dict[str, np.ndarray], info: dict[str, Any], energy: dict) -> dict:
    """The episode's scores. Per-km figures (and time, speed, tracking) are NaN for an episode
    not completed: they are averaged over completed episodes only."""
    completed = info["outcome"] == "completed"
    km = info["target_length_m"] / 1000.0
    e = np.abs(trace["cross"][1:])
    t = info["time_s"]
    source = energy["fuel_kwh"] + energy["battery_kwh"]
    fuel = float(trace["fuel_l"][-1] - trace["fuel_l"][0])
    done = (lambda v: float(v)) if completed else (lambda v: math.nan)  # noqa: E731
    return {
        "outcome": info["outcome"] or "time limit",
        "success": float(completed),
        "time_s": done(t),
        "mean_speed_m_s": done(info["progress_m"] / t if t > 0 else 0.0),
        "cross_track_rms_m": done(np.sqrt(np.mean(e**2)) if e.size else 0.0),
        "cross_track_max_m": done(e.max() if e.size else 0.0),
        "source_energy_kwh_per_km": done(source / km),
        "bus_energy_kwh_per_km": done(info["bus_energy_kwh"] / km),
        "fuel_l_per_km": done(fuel / km),
        "max_roll_deg": float(np.max(np.abs(trace["roll"]))),
        "distance_m": float(min(max(info["progress_m"], 0.0), info["target_length_m"])),
        "driven_time_s": float(t),
        "source_energy_kwh": float(source),
        "bus_energy_kwh": float(info["bus_energy_kwh"]),
        "fuel_l": fuel,
        "end_soc": float(trace["soc"][-1]),
        "min_soc": float(np.nanmin(trace["soc"])) if np.isfinite(trace["soc"]).any() else math.nan,
    }


def _geometry(course: Any, s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """|curvature| (1/m) and |grade| (-) of the centreline at ``s``, each over a 10 m window."""
    h = 5.0
    lo, hi = np.clip(s - h, 0.0, course.length_m), np.clip(s + h, 0.0, course.length_m)
    span = np.maximum(hi - lo, 1e-6)
    dh = np.angle(np.exp(1j * (course.headings_at(hi) - course.headings_at(lo))))
    dz = course.elevation_at(hi) - course.elevation_at(lo)
    return np.abs(dh) / span, np.abs(dz) / span


def course_features(course: Any, length: float) -> dict[str, float]:
    """Max curvature (1/m) and max grade of the driven stretch; its soft-soil fraction."""
    s = np.arange(0.0, length, 1.0)
    kappa, grade = _geometry(course, s)
    return {"course_max_curvature_1_m": float(kappa.max()), "course_max_grade": float(grade.max()),
            "course_soft_fraction": float(np.mean(_soft(course, s)))}  # fmt: skip


def _soft(course: Any, s: np.ndarray) -> np.ndarray:
    """Whether the soil at arc lengths ``s`` is deformable (soft), per point."""
    from skidsteer_env.terrain.soils import load_soils

    kinds = {name: soil.kind for name, soil in load_soils().items()}
    return np.array([kinds.get(name, "hard") == "deformable" for name in _soils_at(course, s)])


def _soils_at(course: Any, s: np.ndarray) -> list[str]:
    """The course's soil (name) at arc lengths ``s`` (its soil segments; no blending)."""
    starts = np.array([seg.from_m for seg in course.config.soils])
    names = [seg.soil for seg in course.config.soils]
    index = np.clip(np.searchsorted(starts, s, side="right") - 1, 0, len(names) - 1)
    return [names[i] for i in index]


def terrain_at(course: str, s: float) -> dict[str, Any]:
    """The centreline of ``course`` at arc length ``s`` m, over the 10 m about it: its soil, its
    grade (rise over run, + uphill in the direction of travel) and |curvature| (1/m)."""
    c = course_of(course)
    at = min(max(float(s), 0.0), c.length_m)
    lo, hi = max(at - 5.0, 0.0), min(at + 5.0, c.length_m)
    rise = c.elevation_at(np.array([hi])) - c.elevation_at(np.array([lo]))
    kappa, _ = _geometry(c, np.array([at]))
    return {"soil": _soils_at(c, np.array([at]))[0], "grade": float(rise[0]) / max(hi - lo, 1e-6),
            "curvature_1_m": float(kappa[0])}  # fmt: skip


def segments(
    trace: dict[str, np.ndarray], info: dict[str, Any], course: Any, segment_m: float
) -> list[dict[str, float]]:
    """Per ``segment_m`` of path the episode reached: time (s), cross-track RMS (m), source and
    bus energy (kWh) and fuel (l) spent in it, its max |curvature| and |grade|, soft-soil
    fraction and the state of charge at its entry; ``failed``: the episode ended there without
    completing."""
    s, length = trace["s"], info["target_length_m"]
    n = int(length // segment_m)
    out: list[dict[str, float]] = []
    completed = info["outcome"] == "completed"
    for j in range(n):
        a, b = j * segment_m, (j + 1) * segment_m
        i0 = int(np.searchsorted(s, a))  # first step at or past the segment's entry
        i1 = int(np.searchsorted(s, b))
        if i0 >= len(s):
            break
        reached = i1 < len(s)
        if not reached and completed:
            i1 = len(s) - 1  # the last segment of a completed stretch ends at the finish line
        elif not reached:
            out.append(_segment_conditions(j, a, b, course, trace, i0) | {"failed": 1.0})
            break
        seg = slice(i0 + 1, i1 + 1)
        rms = float(np.sqrt(np.mean(trace["cross"][seg] ** 2))) if i1 > i0 else 0.0
        out.append(_segment_conditions(j, a, b, course, trace, i0) | {
            "failed": 0.0, "time_s": float(trace["time"][i1] - trace["time"][i0]),
            "cross_track_rms_m": rms,
            "source_energy_kwh": float(trace["source_kwh"][i1] - trace["source_kwh"][i0]),
            "bus_energy_kwh": float(trace["bus_kwh"][i1] - trace["bus_kwh"][i0]),
            "fuel_l": float(trace["fuel_l"][i1] - trace["fuel_l"][i0]),
        })  # fmt: skip
    return out


def _segment_conditions(
    j: int, a: float, b: float, course: Any, trace: dict[str, np.ndarray], i0: int
) -> dict[str, float]:
    s = np.arange(a, b, 1.0)
    kappa, grade = _geometry(course, s)
    return {"segment": j, "start_m": a, "max_curvature_1_m": float(kappa.max()),
            "max_grade": float(grade.max()), "soft_fraction": float(np.mean(_soft(course, s))),
            "entry_soc": float(trace["soc"][i0])}  # fmt: skip
