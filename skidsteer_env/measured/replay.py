"""Replay: drive the model with a measured test's commands, on its terrain, from its start.

The test's commands are held between their samples (or interpolated linearly, as its
``interpolation`` says) and applied at every physics substep; the input kind follows the test's
``inputs`` over time. The model is recorded at the substeps around every sample time of the test
(every substep of its duration when the test has only targets) and interpolated linearly onto
the test's own time base, so model and measurement are compared sample by sample. Before time 0
the vehicle is placed as the test says: its initial pose and speed (held for ``hold_s`` by the
wheel-speed loops), dropped by ``drop_m``, or settled with its brakes on (for ``settle: true``,
a stated duration's absence, until the chassis is still).

A project run replayed against its own recording reproduces it to the last bit of its recorded
commands (every run records each command change with its exact values).
"""

from __future__ import annotations

import math
import time as clock
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from skidsteer_env.config import SimConfig, VehicleConfig, load_vehicle, with_overrides
from skidsteer_env.measured.noise import noise_sigma
from skidsteer_env.measured.spec import MeasuredTest, check_channels, command_samples
from skidsteer_env.runfile.commands import BRAKE, KINDS, decode
from skidsteer_env.sim import Simulator
from skidsteer_env.vehicle.drive import DriveCommand

TARGET_RATE_HZ = 50.0  # model samples of a targets-only test
WRAPPED = {"yaw_deg": "yaw_unwrapped_deg"}  # angle channels recorded wrapped, and unwrapped


@dataclass
class Replay:
    """The model's signals on a test's time base, and what the replay found."""

    test: MeasuredTest
    time: np.ndarray
    signals: dict[str, np.ndarray]
    unknown: list[str] = field(default_factory=list)  # CSV columns the model does not record
    vehicle: str = ""
    runtime_s: float = 0.0
    energy: dict[str, Any] = field(default_factory=dict)


def vehicle_for(
    test: MeasuredTest,
    vehicle: str | VehicleConfig | None = None,
    overrides: Mapping[str, Any] | Iterable[str] | None = None,
) -> VehicleConfig:
    """The test's vehicle (or ``vehicle``) with the test's overrides, then ``overrides``."""
    base = vehicle if vehicle is not None else test.vehicle_ref()
    cfg = base if isinstance(base, VehicleConfig) else load_vehicle(base)
    if test.spec.overrides:
        cfg = with_overrides(cfg, test.spec.overrides, source=str(test.folder / "test.yaml"))
    if overrides:
        cfg = with_overrides(cfg, overrides)
    return cfg


def terrain_of(test: MeasuredTest):
    """The test's ground: (its soil or terrain, None) off a course, or (the course's terrain, the
    course) for a test on a course (its file beside the test, else an id or path)."""
    spec = test.spec
    ref = spec.course_ref
    if ref is None:
        return spec.terrain, None
    from skidsteer_env.courses import load_course
    from skidsteer_env.scenarios.course_run import course_terrain

    path = test.folder / ref.id  # a course file relative to the test folder, else an id or path
    course = load_course(str(path) if path.is_file() else ref.id)
    if ref.length_m is not None:
        course = course.stretch(ref.length_m)
    return course_terrain(course, None), course


START_WINDOWS_S = (0.15, 0.3, 0.6, 1.2, 2.4)  # windows the start state is estimated over
START_SAMPLES = 4  # fewer valid samples in the shortest window: the first sample itself
ICI_GAMMA = 2.0  # confidence intervals of the ICI rule, in standard errors
# m/s: a start speed estimate within this (or 3 of its errors) of 0 is a start at rest, settled
# as the test says (a convex onset of speed biases a line's intercept by a few cm/s; a test that
# starts creeping states its initial speed)
REST_SPEED = 0.1


def _first(test: MeasuredTest, name: str) -> tuple[float, float] | None:
    """(value at time 0, its standard error) of channel ``name``: the intercept at 0 of a
    straight-line least-squares fit over the channel's first samples, over the longest window
    of :data:`START_WINDOWS_S` the intersection of confidence intervals rule accepts (every
    shorter window's estimate within ``ICI_GAMMA`` errors of a common value: Goldenshluger and
    Nemirovski, Math. Methods Statist. 6 (1997) 135; Katkovnik, IEEE Trans. Signal Process.
    47 (1999) 2567). One noisy first sample of yaw is off by its noise, which a straight run
    turns into a growing lateral offset; a long window averages a steady heading, a short one
    follows a start that accelerates. Fewer than :data:`START_SAMPLES`: the first sample."""
    values = test.columns.get(name)
    if values is None:
        return None
    ok = np.isfinite(values)
    t, v = test.time[ok], values[ok]
    if not len(v):
        return None
    if name == "yaw_deg":  # fitted unwrapped, reported wrapped
        v = np.degrees(np.unwrap(np.radians(v)))
    if (t <= t[0] + START_WINDOWS_S[0]).sum() < START_SAMPLES:
        return float(v[0]), 0.0
    sigma = noise_sigma(t[t <= t[0] + START_WINDOWS_S[-1]], v[t <= t[0] + START_WINDOWS_S[-1]])
    lo, hi, best = -math.inf, math.inf, None
    for width in START_WINDOWS_S:
        sel = t <= t[0] + width
        a = np.column_stack([np.ones(sel.sum()), t[sel]])
        coef, *_ = np.linalg.lstsq(a, v[sel], rcond=None)
        err = sigma * math.sqrt(float(np.linalg.pinv(a.T @ a)[0, 0]))
        lo, hi = max(lo, coef[0] - ICI_GAMMA * err), min(hi, coef[0] + ICI_GAMMA * err)
        if lo > hi and best is not None:
            break
        best = (float(coef[0]), err)
    value, err = best
    if name == "yaw_deg":
        value = (value + 180.0) % 360.0 - 180.0
    return value, err


def _start_value(test: MeasuredTest, name: str, default: float) -> float:
    est = _first(test, name)
    return default if est is None else est[0]


def _start(test: MeasuredTest, course) -> tuple[float, float, float, float]:
    """(x, y, yaw rad, speed) at time 0: the test's ``initial``, else the course start (at
    ``start_m``) or the test's first samples (``x_m``, ``y_m``, ``yaw_deg``, ``vx_m_s``: each
    fitted over its first samples and extrapolated to 0, :func:`_first`; a speed within its
    error or :data:`REST_SPEED` of 0 is a start at rest), else the origin at rest."""
    init = test.spec.initial
    if course is not None:
        s = test.spec.course_ref.start_m
        x, y = (float(v) for v in course.path.point_at(s))
        yaw = course.path.heading_at(s)
    else:
        x, y = _start_value(test, "x_m", 0.0), _start_value(test, "y_m", 0.0)
        yaw = math.radians(_start_value(test, "yaw_deg", 0.0))
    x = x if init.x is None else init.x
    y = y if init.y is None else init.y
    yaw = yaw if init.yaw_deg is None else math.radians(init.yaw_deg)
    if init.speed is not None:
        speed = init.speed
    else:
        est = _first(test, "vx_m_s")
        speed = 0.0 if est is None or abs(est[0]) <= max(3.0 * est[1], REST_SPEED) else est[0]
    return float(x), float(y), float(yaw), float(speed)


class CommandSchedule:
    """The drive command at any time of a test (its samples held or interpolated)."""

    def __init__(self, test: MeasuredTest) -> None:
        self.linear = test.spec.interpolation == "linear"
        self.segments = [(s.from_s, s.kind) for s in test.spec.segments]
        names = {n for _, kind in self.segments for n in KINDS[kind]} | {BRAKE}
        self.samples = {n: command_samples(test, n) for n in names}

    def kind_at(self, t: float) -> str:
        kind = self.segments[0][1]
        for start, k in self.segments:
            if start <= t + 1e-9:
                kind = k
        return kind

    def values_at(self, t: float, kind: str) -> dict[str, float]:
        out = {}
        for name in (*KINDS[kind], BRAKE):
            times, values = self.samples[name]
            if self.linear:
                out[name] = float(np.interp(t, times, values))
            else:  # the last sample at or before t (the first before the first sample)
                i = max(int(np.searchsorted(times, t + 1e-9, side="right")) - 1, 0)
                out[name] = float(values[i])
        return out


def _record_substeps(times: np.ndarray, dt: float, n: int) -> np.ndarray:
    """Substeps after which to record: those whose end times bracket every sample time."""
    k = np.floor(times / dt + 1e-9).astype(np.int64)
    return np.unique(np.clip(np.concatenate([k, k + 1]), 1, n))


def replay(
    test: MeasuredTest,
    vehicle: str | VehicleConfig | None = None,
    overrides: Mapping[str, Any] | Iterable[str] | None = None,
) -> Replay:
    """Drive the model with ``test``'s commands (module docstring); its signals on the test's
    time base (every substep's end for a test with targets only, at 50 Hz)."""
    started = clock.perf_counter()
    cfg = vehicle_for(test, vehicle, overrides)
    terrain, course = terrain_of(test)
    spec = test.spec
    sim_cfg = SimConfig() if spec.time_step_s is None else SimConfig(time_step=spec.time_step_s)
    with Simulator(cfg, sim_cfg, terrain=terrain) as sim:
        unknown = check_channels(test, set(sim.signal_names()))
        dt = sim.dt
        n = int(round(test.duration / dt))
        if test.has_signals:
            times = test.time[test.time <= n * dt + 1e-9]
        else:
            times = np.arange(0.0, n * dt + 1e-9, 1.0 / TARGET_RATE_HZ)
        _place(sim, test, course)
        sim.start_recording(at_log_rate=False)
        record = set(_record_substeps(times, dt, n).tolist())
        schedule = CommandSchedule(test)
        last: tuple | None = None
        for k in range(n):
            t = k * dt
            kind = schedule.kind_at(t)
            values = schedule.values_at(t, kind)
            key = (kind, tuple(values.values()))
            if key != last:  # a new command object only when the command changes
                sim.command = decode(kind, values, cfg.drive.gear_ratio)
                last = key
            sim.advance()
            if k + 1 in record:
                sim.record_now()
        energy = sim.energy()
        rec = sim.signals()
    signals = _resample(rec, times)
    return Replay(test, times, signals, unknown, cfg.name, clock.perf_counter() - started, energy)


def _place(sim: Simulator, test: MeasuredTest, course) -> None:
    """The vehicle at the test's start: pose and speed, held, dropped or settled."""
    x, y, yaw, speed = _start(test, course)
    sim.reset(x=x, y=y, yaw=yaw, speed=speed)
    init = test.spec.initial
    if init.drop_m > 0.0:
        sim.lift(init.drop_m)
    if init.hold_s > 0.0:
        w = speed / sim.cfg.tire.radius
        sim.run(init.hold_s, DriveCommand.speeds(w, w))
        sim.restart_clock()
    settle = test.spec.settle_spec
    if settle is not None and speed == 0.0 and init.drop_m == 0.0:
        sim.settle(settle.duration_s, settle.brake_nm)
        if test.spec.settle is True:  # no duration stated: a vehicle standing still
            _settle_until_still(sim, settle.duration_s)


# a test that says only ``settle: true`` started from a vehicle at rest: the prototype's bounce
# on its struts takes 2-3 s to die out, so its settling goes on past the default second until
# the chassis moves slower than these (or for SETTLE_MAX_S in all)
STILL_SPEED = 2e-3  # m/s, chassis
STILL_ARM_RATE = 3e-3  # rad/s, every roadarm
SETTLE_CHUNK_S = 0.25
SETTLE_MAX_S = 5.0


def _settle_until_still(sim: Simulator, done_s: float) -> None:
    while done_s < SETTLE_MAX_S:
        s = sim.state
        if np.linalg.norm(s.velocity_body) < STILL_SPEED and np.all(
            np.abs(s.arm_rate) < STILL_ARM_RATE
        ):
            return
        sim.settle(SETTLE_CHUNK_S)
        done_s += SETTLE_CHUNK_S


def _resample(rec: dict[str, np.ndarray], times: np.ndarray) -> dict[str, np.ndarray]:
    """Recorded columns interpolated linearly at ``times`` (wrapped angles via their
    unwrapped twins)."""
    t = rec["time_s"]
    out = {"time_s": times.copy()}
    for name, values in rec.items():
        if name == "time_s":
            continue
        twin = WRAPPED.get(name)
        if twin in rec:
            un = np.interp(times, t, rec[twin])
            out[name] = (un + 180.0) % 360.0 - 180.0
        else:
            out[name] = np.interp(times, t, values)
    return out
