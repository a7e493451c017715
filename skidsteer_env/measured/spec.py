"""The measured-test format: a folder with ``test.yaml`` and an optional ``signals.csv``.

``test.yaml`` (every key but ``name`` optional)::

    name: skid-turn-3               # how reports call the test
    vehicle: prototype              # a vehicle name or a YAML path (relative to the folder)
    overrides: {chassis.mass: 9100} # dotted keys known for that vehicle
    terrain: asphalt                # a soil id (a flat plane of it), or instead:
    course: {id: perryman-a, start_m: 0}   # a course id or file, where on it the test starts
                                    #   (and length_m: only that first stretch of it)
    initial: {x: 0, y: 0, yaw_deg: 0, speed: 0, hold_s: 0, drop_m: 0}
    settle: true                    # brakes-on settling before time 0 (or {duration_s, brake_nm})
    inputs: side_speed              # side_speed | motor_speed | side_torque | wheel_torque,
                                    #   or a list
                                    #   [{kind: side_torque, from_s: 0},
                                    #    {kind: side_speed, from_s: 3}]
    interpolation: hold             # commands between samples: hold (as sent) or linear
    commands: {cmd_left_speed_rad_s: 4.0}  # constants (or [[t, v], ...]) for commands
                                           # the CSV does not hold
    duration_s: 10                  # default: the last sample of signals.csv
    time_step_s: 0.004              # physics step of the replay (default the simulator's)
    weights: {yaw_deg: 2.0}         # per-channel weights of the overall gap (default 1)
    resolution: {yaw_deg: 0.2}      # per-channel sensor resolution, in the channel's unit
                                    #   (default by unit: compare.DEFAULT_RESOLUTION)
    targets:                        # summary measurements (e.g. the paper's Table 1)
      - {channel: motor_LM_torque_nm, stat: mean_abs, window: [1, 10], value: 327, sigma: 15}

``initial`` defaults to the first samples of ``x_m``, ``y_m``, ``yaw_deg`` and ``vx_m_s`` when
the CSV has them (else the course start or the origin at rest); ``hold_s`` holds the initial speed
with the wheel-speed loops for that long before time 0 and ``drop_m`` lifts the vehicle before
it (a drop test). Target statistics over their window: ``mean``, ``mean_abs``, ``max_abs``,
``min``, ``max``, ``change`` (last minus first), ``final``.

``signals.csv``: ``time_s`` first (seconds from 0 to :data:`MAX_TIME_S`, strictly increasing,
any spacing), then any command columns (:mod:`skidsteer_env.runfile.commands`) and any measured
channels named as the simulator records them (``yaw_deg``, ``motor_LM_torque_nm``,
``battery_current_a``, ...). Empty cells and NaN are missing samples; columns the model does not
know are listed in the reports and ignored.

Everything is checked before anything runs; a problem names the file, the line and column (or
the key), and what is allowed. Commands must lie within :data:`COMMAND_LIMITS`, about ten times
what the prototype can do (a saturated request passes and the drive clips it; a value in the
wrong unit or a logger's overflow does not), every other value within +-:data:`MAX_ABS_VALUE`.
A test compared with the model (compare, calibrate, discover) needs a measured channel or a
target (:func:`require_measured`).
"""

from __future__ import annotations

import csv
import math
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

import numpy as np
from pydantic import Field, field_validator, model_validator

from skidsteer_env.config.base import KeyedValueError, Section, load_yaml, validate
from skidsteer_env.errors import ConfigError
from skidsteer_env.runfile.commands import BRAKE, COMMAND_CHANNELS, KINDS

TEST_FILE = "test.yaml"
SIGNALS_FILE = "signals.csv"
STATS = ("mean", "mean_abs", "max_abs", "min", "max", "change", "final")
MAX_TIME_S = 3600.0  # the longest test (as duration_s)
MAX_ABS_VALUE = 1e12  # beyond any signal of a vehicle (its largest, energies in J, stay < 1e10)
_TORQUE, _WHEEL, _MOTOR = 1e5, 500.0, 1e4  # N m, rad/s, rad/s
# (lo, hi, unit) per command: ~10x the prototype's 9700 N m wheel torque, 50 rad/s wheel and
# 1000 rad/s motor speed at its 25 m/s top speed, and 12000 N m brake
COMMAND_LIMITS: dict[str, tuple[float, float, str]] = {
    **{n: (-_TORQUE, _TORQUE, "N m") for n in (*KINDS["side_torque"], *KINDS["wheel_torque"])},
    **{n: (-_WHEEL, _WHEEL, "rad/s") for n in KINDS["side_speed"]},
    **{n: (-_MOTOR, _MOTOR, "rad/s") for n in KINDS["motor_speed"]},
    BRAKE: (0.0, _TORQUE, "N m"),
}
Kind = Literal["side_speed", "motor_speed", "side_torque", "wheel_torque"]


def command_problem(name: str, value: float) -> str | None:
    """Why ``value`` cannot be command ``name`` (None if it can): not finite or outside
    :data:`COMMAND_LIMITS`."""
    lo, hi, unit = COMMAND_LIMITS[name]
    if not math.isfinite(value):
        return f"{value} is not a finite {unit}"
    if not lo <= value <= hi:
        return f"{value:g} {unit} is outside the physical range"
    return None


def _command_range(name: str) -> str:
    lo, hi, unit = COMMAND_LIMITS[name]
    return f"{lo:g} to {hi:g} {unit}"


def _check_command_entry(name: str, given: float | list[tuple[float, float]]) -> None:
    """A ``commands`` constant, or its [[t, v], ...] points (times from 0, increasing)."""
    points = given if isinstance(given, list) else [(0.0, given)]
    last = -math.inf
    for k, (t, v) in enumerate(points):
        key = f"commands.{name}" + (f".{k}" if isinstance(given, list) else "")
        if isinstance(given, list) and not (0.0 <= t <= MAX_TIME_S and t > last):
            raise KeyedValueError(key, f"time {t} s", f"increasing, 0 to {MAX_TIME_S:g} s")
        last = t
        problem = command_problem(name, v)
        if problem is not None:
            raise KeyedValueError(key, problem, _command_range(name))


class InputSegment(Section):
    kind: Kind
    from_s: float = Field(0.0, ge=0.0, allow_inf_nan=False)


class Initial(Section):
    x: float | None = Field(None, allow_inf_nan=False, description="m, world")
    y: float | None = Field(None, allow_inf_nan=False, description="m, world")
    yaw_deg: float | None = Field(None, allow_inf_nan=False, description="deg")
    speed: float | None = Field(None, ge=-30.0, le=30.0, allow_inf_nan=False, description="m/s")
    hold_s: float = Field(0.0, ge=0.0, le=60.0, description="s at the initial speed before 0")
    drop_m: float = Field(0.0, ge=0.0, le=0.5, description="m lifted before a drop")


class Settle(Section):
    duration_s: float = Field(1.0, gt=0.0, le=60.0)
    brake_nm: float | None = Field(None, ge=0.0, allow_inf_nan=False, description="default max")


class CourseRef(Section):
    """A course id or file, where on it the test starts, and (for a run that drove only the
    first part of it) the length of that stretch."""

    id: str
    start_m: float = Field(0.0, ge=0.0, allow_inf_nan=False)
    length_m: float | None = Field(None, gt=0.0, allow_inf_nan=False)


class Target(Section):
    """A summary measurement: ``stat`` of ``channel`` over ``window`` is ``value`` +- ``sigma``."""

    channel: str
    stat: Literal["mean", "mean_abs", "max_abs", "min", "max", "change", "final"]
    window: tuple[float, float]
    value: float = Field(allow_inf_nan=False)
    sigma: float = Field(gt=0.0, allow_inf_nan=False)

    @field_validator("window")
    @classmethod
    def _ordered(cls, w: tuple[float, float]) -> tuple[float, float]:
        if not (math.isfinite(w[0]) and math.isfinite(w[1]) and 0.0 <= w[0] < w[1]):
            raise ValueError("needs 0 <= t0 < t1 (s)")
        return w


class MeasuredTestSpec(Section):
    """``test.yaml`` (module docstring)."""

    name: str = Field(min_length=1)
    vehicle: str = "prototype"
    overrides: dict[str, Any] = Field(default_factory=dict)
    terrain: str | None = None
    course: CourseRef | str | None = None
    initial: Initial = Field(default_factory=Initial)
    settle: Settle | bool = True
    inputs: Kind | list[InputSegment] = "side_torque"
    interpolation: Literal["hold", "linear"] = "hold"
    commands: dict[str, float | list[tuple[float, float]]] = Field(default_factory=dict)
    duration_s: float | None = Field(None, gt=0.0, le=3600.0, allow_inf_nan=False)
    time_step_s: float | None = Field(None, gt=0.0, le=0.02)
    weights: dict[str, float] = Field(default_factory=dict)
    resolution: dict[str, float] = Field(default_factory=dict)
    targets: list[Target] = Field(default_factory=list)

    @model_validator(mode="after")
    def _consistent(self) -> MeasuredTestSpec:
        if self.terrain is not None and self.course is not None:
            raise KeyedValueError("course", "a test is on a terrain or on a course", "one of")
        for name, given in self.commands.items():
            if name not in COMMAND_CHANNELS:
                raise KeyedValueError(
                    f"commands.{name}", "not a command channel", ", ".join(COMMAND_CHANNELS)
                )
            _check_command_entry(name, given)
        for name, w in self.weights.items():
            if not (math.isfinite(w) and w >= 0.0):
                raise KeyedValueError(f"weights.{name}", "must be a finite weight", ">= 0")
        for name, q in self.resolution.items():
            if not (math.isfinite(q) and q > 0.0):
                raise KeyedValueError(f"resolution.{name}", "must be a finite resolution", "> 0")
        return self

    @property
    def segments(self) -> list[InputSegment]:
        """The input kinds over time, the first from 0 s."""
        if isinstance(self.inputs, str):
            return [InputSegment(kind=self.inputs, from_s=0.0)]
        return sorted(self.inputs, key=lambda s: s.from_s)

    @property
    def course_ref(self) -> CourseRef | None:
        if isinstance(self.course, str):
            return CourseRef(id=self.course)
        return self.course

    @property
    def settle_spec(self) -> Settle | None:
        if self.settle is True:
            return Settle()
        return self.settle or None


@dataclass
class MeasuredTest:
    """A loaded test: its spec, folder and sampled columns (``time_s`` and every other)."""

    spec: MeasuredTestSpec
    folder: Path
    columns: dict[str, np.ndarray] = field(default_factory=dict)

    @property
    def name(self) -> str:
        return self.spec.name

    @property
    def time(self) -> np.ndarray:
        return self.columns.get("time_s", np.zeros(0))

    @property
    def duration(self) -> float:
        if self.spec.duration_s is not None:
            return self.spec.duration_s
        return float(self.time[-1]) if len(self.time) else 0.0

    @property
    def has_signals(self) -> bool:
        return len(self.time) > 0

    def channels(self) -> list[str]:
        """Measured (non-command) columns."""
        return [c for c in self.columns if c != "time_s" and c not in COMMAND_CHANNELS]

    def vehicle_ref(self) -> str:
        """The vehicle name, or its path resolved against the test folder."""
        v = self.spec.vehicle
        if v.endswith((".yaml", ".yml")) and not os.path.isabs(v):
            return str(self.folder / v)
        return v


def load_test(folder: str | os.PathLike) -> MeasuredTest:
    """Read and check a measured test folder (module docstring); errors name file and key."""
    folder = Path(folder)
    if not folder.is_dir():
        raise ConfigError(str(folder), "", "no such test folder", "a folder with test.yaml")
    path = folder / TEST_FILE
    spec = validate(MeasuredTestSpec, load_yaml(path), str(path))
    columns = {}
    csv_path = folder / SIGNALS_FILE
    if csv_path.exists():
        columns = read_signals(csv_path)
    test = MeasuredTest(spec, folder, columns)
    _check_vehicle(test, path)
    _check_ground(test, path)
    _check_inputs(test, path)
    _check_windows(test, path)
    return test


def _check_vehicle(test: MeasuredTest, path: Path) -> None:
    """A vehicle given as a YAML path exists."""
    ref = test.vehicle_ref()
    if ref.endswith((".yaml", ".yml")) and not Path(ref).is_file():
        raise ConfigError(str(path), "vehicle", f"no file {ref}", "a vehicle name or YAML file")


def _check_ground(test: MeasuredTest, path: Path) -> None:
    """The soil or the course exists."""
    spec = test.spec
    if spec.terrain is not None:
        from skidsteer_env.terrain.ground import soil_name
        from skidsteer_env.terrain.soils import get_soil

        try:
            get_soil(soil_name(spec.terrain))
        except ConfigError as exc:
            raise ConfigError(str(path), "terrain", exc.problem, exc.allowed) from None
    ref = spec.course_ref
    if ref is not None and not (test.folder / ref.id).is_file():
        from skidsteer_env.courses.library import course_path

        try:
            course_path(ref.id)
        except ConfigError as exc:
            problem = f"{exc.problem}: {ref.id!r}"
            raise ConfigError(str(path), "course.id", problem, exc.allowed) from None


def read_signals(path: Path) -> dict[str, np.ndarray]:
    """Columns of a signals CSV; empty cells and NaN are missing samples. The first column must
    be ``time_s``; every bad cell is named by line and column (module docstring)."""
    with path.open(newline="") as f:
        rows = list(csv.reader(f))
    if not rows:
        raise ConfigError(str(path), "line 1", "empty file", "a header line, time_s first")
    header = _header(path, rows[0])
    data = np.full((len(rows) - 1, len(header)), np.nan)
    for i, row in enumerate(rows[1:], start=2):
        if len(row) != len(header):
            raise ConfigError(str(path), f"line {i}", f"{len(row)} cells", f"{len(header)}")
        for j, cell in enumerate(row):
            cell = cell.strip()
            if cell == "" or cell.lower() == "nan":
                continue
            try:
                data[i - 2, j] = float(cell)
            except ValueError:
                where = f"line {i}, column {header[j]}"
                problem = f"{cell!r} is not a number"
                raise ConfigError(str(path), where, problem, "a number or empty") from None
    if not len(data):
        raise ConfigError(str(path), "line 2", "no samples", "at least one row")
    _check_time(path, data[:, 0])
    for j, name in enumerate(header[1:], start=1):
        _check_values(path, name, data[:, j])
    return {name: data[:, j] for j, name in enumerate(header)}


def _header(path: Path, cells: list[str]) -> list[str]:
    """The column names: ``time_s`` first, each named, each once."""
    header = [h.strip() for h in cells]
    if not header or header[0] != "time_s":
        raise ConfigError(str(path), "line 1", f"first column is {header[:1]}", "time_s first")
    unnamed = [j + 1 for j, h in enumerate(header) if not h]
    if unnamed:
        raise ConfigError(str(path), "line 1", f"column {unnamed[0]} has no name", "a name")
    if len(set(header)) != len(header):
        dup = sorted({h for h in header if header.count(h) > 1})
        raise ConfigError(str(path), "line 1", f"repeated columns {dup}", "each name once")
    return header


def _check_time(path: Path, t: np.ndarray) -> None:
    """``time_s``: present in every row, finite, from 0 to MAX_TIME_S, strictly increasing."""
    allowed = f"0 to {MAX_TIME_S:g} s, increasing"
    bad = np.flatnonzero(~np.isfinite(t))
    if bad.size:
        raise ConfigError(
            str(path), f"line {bad[0] + 2}, column time_s", "time is missing", allowed
        )
    out = np.flatnonzero((t < 0.0) | (t > MAX_TIME_S))
    if out.size:
        k = out[0]
        raise ConfigError(str(path), f"line {k + 2}, column time_s", f"time {t[k]:g} s", allowed)
    back = np.flatnonzero(np.diff(t) <= 0.0)
    if back.size:
        k = back[0] + 1
        raise ConfigError(
            str(path), f"line {k + 2}, column time_s", f"time {t[k]} s does not increase",
            f"> {t[k - 1]} s",
        )  # fmt: skip


def _check_values(path: Path, name: str, v: np.ndarray) -> None:
    """A column's samples: commands within COMMAND_LIMITS, others within MAX_ABS_VALUE."""
    if name in COMMAND_LIMITS:
        for k in np.flatnonzero(~np.isnan(v)):
            problem = command_problem(name, float(v[k]))
            if problem is not None:
                where = f"line {k + 2}, column {name}"
                raise ConfigError(str(path), where, problem, _command_range(name))
        return
    bad = np.flatnonzero(~(np.abs(v) <= MAX_ABS_VALUE) & ~np.isnan(v))
    if bad.size:
        k = bad[0]
        raise ConfigError(
            str(path), f"line {k + 2}, column {name}", f"{v[k]:g} is not a physical value",
            f"a finite number within +-{MAX_ABS_VALUE:g}, or empty",
        )  # fmt: skip


def _check_inputs(test: MeasuredTest, path: Path) -> None:
    """Every command column of every input kind is in the CSV (with samples) or given."""
    spec = test.spec
    for seg in spec.segments:
        for name in KINDS[seg.kind]:
            sampled = name in test.columns and np.isfinite(test.columns[name]).any()
            if not sampled and name not in spec.commands:
                where = (
                    f"a column of {SIGNALS_FILE} without a sample, and not in commands"
                    if name in test.columns
                    else f"neither a column of {SIGNALS_FILE} nor in commands"
                )
                raise ConfigError(
                    str(path), "inputs", f"{seg.kind} needs {name}, which is {where}",
                    ", ".join(KINDS[seg.kind]),
                )  # fmt: skip
    if test.duration <= 0.0:
        if test.has_signals:
            raise ConfigError(
                str(test.folder / SIGNALS_FILE), "column time_s",
                "a single sample, at 0 s: no duration", "samples over time, or duration_s",
            )  # fmt: skip
        raise ConfigError(str(path), "duration_s", "unknown without signals.csv", "> 0 s")
    if spec.time_step_s is not None and test.duration / spec.time_step_s > 5e6:
        raise ConfigError(str(path), "duration_s", "too many steps", "<= 5e6 steps")


def _check_windows(test: MeasuredTest, path: Path) -> None:
    for k, t in enumerate(test.spec.targets):
        if t.window[1] > test.duration + 1e-9:
            raise ConfigError(
                str(path),
                f"targets.{k}.window",
                f"ends after the test ({test.duration:g} s)",
                f"within [0, {test.duration:g}]",
            )


def check_channels(test: MeasuredTest, known: set[str], path: Path | None = None) -> list[str]:
    """Refuse targets on channels the model does not record; return the CSV's unknown columns
    (they are ignored)."""
    source = str(path or test.folder / TEST_FILE)
    for k, t in enumerate(test.spec.targets):
        if t.channel not in known:
            raise ConfigError(
                source,
                f"targets.{k}.channel",
                f"{t.channel!r} is not recorded",
                "a recorded signal (e.g. yaw_deg, motor_LM_torque_nm)",
            )
    return sorted(c for c in test.channels() if c not in known)


def command_samples(test: MeasuredTest, name: str) -> tuple[np.ndarray, np.ndarray]:
    """(times, values) of command ``name``: its valid CSV samples, else the ``commands`` entry
    (a constant or [[t, v], ...])."""
    if name in test.columns:
        v = test.columns[name]
        ok = np.isfinite(v)
        if ok.any():
            return test.time[ok], v[ok]
    given = test.spec.commands.get(name)
    if given is None:
        return np.zeros(1), np.full(1, np.nan if name != BRAKE else 0.0)
    if isinstance(given, list):
        pts = np.asarray(given, dtype=float)
        return pts[:, 0], pts[:, 1]
    return np.zeros(1), np.full(1, float(given))


def require_measured(test: MeasuredTest, known: set[str] | None = None) -> None:
    """Refuse, for a comparison with the model, a test with nothing measured: no target and no
    column beyond ``time_s`` and the commands with a sample (of a channel in ``known``, the
    signals the model records, when given)."""
    if test.spec.targets:
        return
    measured = [c for c in test.channels() if np.isfinite(test.columns[c]).any()]
    usable = [c for c in measured if known is None or c in known]
    if usable:
        return
    source = test.folder / (SIGNALS_FILE if test.has_signals else TEST_FILE)
    problem = "no measured channel: only time_s and commands"
    if measured:
        problem = f"no channel the model records (columns {', '.join(measured)})"
    elif not test.has_signals:
        problem = f"no {SIGNALS_FILE} and no targets: nothing measured"
    raise ConfigError(
        str(source), "columns", problem,
        "a measured channel named as the model records it (e.g. vx_m_s, yaw_deg), or targets",
    )  # fmt: skip
