"""The command channels of a measured test, and how they become drive commands again.

Four kinds of input drive a replay (the ``inputs`` of a test): ``side_speed`` (wheel-speed
targets per side at the wheel, ``cmd_left_speed_rad_s`` / ``cmd_right_speed_rad_s``, tracked
by each wheel's speed loop), ``motor_speed`` (the same targets on the motor side of the hub
gear, ``cmd_left_motor_speed_rad_s`` / ``cmd_right_motor_speed_rad_s``: what a drive logs, and
a test that stays true for a vehicle of another gear ratio), ``side_torque``
(``cmd_left_torque_nm`` / ``cmd_right_torque_nm``, the same torque on the three wheels of a
side) and ``wheel_torque`` (``cmd_wheel_LF_torque_nm``
... ``cmd_wheel_RR_torque_nm``), each optionally with ``cmd_brake_nm`` (friction-brake
capacity, every wheel). A test may switch kinds over time (a list of ``{kind, from_s}``).
Commands are held between their samples (``interpolation: hold``, what a controller's output
does) or interpolated linearly.
"""

from __future__ import annotations

import numpy as np

from skidsteer_env.recording import Recorder, SpoolRecorder
from skidsteer_env.vehicle.drive import DriveCommand
from skidsteer_env.wheels import WHEELS

BRAKE = "cmd_brake_nm"
KINDS: dict[str, tuple[str, ...]] = {
    "side_speed": ("cmd_left_speed_rad_s", "cmd_right_speed_rad_s"),
    "motor_speed": ("cmd_left_motor_speed_rad_s", "cmd_right_motor_speed_rad_s"),
    "side_torque": ("cmd_left_torque_nm", "cmd_right_torque_nm"),
    "wheel_torque": tuple(f"cmd_wheel_{w}_torque_nm" for w in WHEELS),
}
COMMAND_CHANNELS = (*(name for names in KINDS.values() for name in names), BRAKE)
# written with every bit: a replay must see the commands, and the times they change at, exactly
EXACT_COLUMNS = ("time_s", *COMMAND_CHANNELS)
LOG_NAMES = EXACT_COLUMNS  # a CommandLog's row: the time, then every channel


def encode(command: DriveCommand) -> tuple[str, dict[str, float]]:
    """(kind, channel values) of a drive command: speed targets, side torques (the same on the
    three wheels of each side), or six wheel torques; the brake as one capacity."""
    brake = np.broadcast_to(np.asarray(command.brake_torque, dtype=float), (WHEELS.count,))
    values = {BRAKE: float(brake.max())}
    if command.side_speed is not None and command.wheel_torque is None:
        left, right = command.side_speed
        return "side_speed", values | dict(zip(KINDS["side_speed"], (left, right), strict=True))
    torque = np.zeros(WHEELS.count) if command.wheel_torque is None else command.wheel_torque
    torque = np.asarray(torque, dtype=float)
    left, right = torque[WHEELS.left], torque[WHEELS.right]
    if np.all(left == left[0]) and np.all(right == right[0]):
        sides = (float(left[0]), float(right[0]))
        return "side_torque", values | dict(zip(KINDS["side_torque"], sides, strict=True))
    return "wheel_torque", values | dict(zip(KINDS["wheel_torque"], torque.tolist(), strict=True))


def decode(kind: str, values: dict[str, float], gear_ratio: float | None = None) -> DriveCommand:
    """The drive command of ``kind`` from its channel values (and the brake, 0 if absent);
    ``motor_speed`` needs the vehicle's hub ``gear_ratio`` (motor / wheel speed)."""
    brake = values.get(BRAKE, 0.0)
    brake = 0.0 if not np.isfinite(brake) else max(float(brake), 0.0)
    names = KINDS[kind]
    if kind == "side_speed":
        return DriveCommand(side_speed=(values[names[0]], values[names[1]]), brake_torque=brake)
    if kind == "motor_speed":
        if gear_ratio is None or not gear_ratio > 0.0:
            raise ValueError(f"motor_speed commands need the hub gear ratio, got {gear_ratio}")
        left, right = values[names[0]] / gear_ratio, values[names[1]] / gear_ratio
        return DriveCommand(side_speed=(left, right), brake_torque=brake)
    if kind == "side_torque":
        torque = WHEELS.sides(values[names[0]], values[names[1]])
    else:
        torque = np.array([values[n] for n in names])
    return DriveCommand(wheel_torque=torque, brake_torque=brake)


class CommandLog:
    """The commands of a recorded run: (time, kind, values) at every change, from its start.

    Settled changes are rows of ``time_s`` and every channel (NaN for another kind's) in a
    :class:`~skidsteer_env.recording.Recorder` (``spool``: on disk, for a long run); the last
    change stays pending, as a change at the same time replaces it."""

    def __init__(self, spool: bool = False) -> None:
        self._store = (SpoolRecorder if spool else Recorder)(LOG_NAMES)
        self._pending: tuple[float, str, dict[str, float]] | None = None
        self._last: DriveCommand | None = None
        self._segments: list[dict[str, float | str]] = []  # of the settled changes
        self._used: set[str] = set()  # kinds of the settled changes

    def note(self, time: float, command: DriveCommand) -> None:
        """``command`` applies from ``time`` on (logged only when it is a new command)."""
        if command is self._last:
            return
        self._last = command
        kind, values = encode(command)
        pending = self._pending
        if pending is not None and pending[0] == time:
            self._pending = (time, kind, values)
        elif pending is None or (kind, values) != pending[1:]:
            if pending is not None:
                self._settle(*pending)
            self._pending = (time, kind, values)

    def _settle(self, time: float, kind: str, values: dict[str, float]) -> None:
        self._store.append_values(_row(time, values))
        self._used.add(kind)
        if not self._segments or self._segments[-1]["kind"] != kind:
            self._segments.append({"kind": kind, "from_s": float(time)})

    def segments(self) -> list[dict[str, float | str]]:
        """The ``inputs`` of the run: ``[{kind, from_s}, ...]`` where the kind changes."""
        out = [dict(s) for s in self._segments]
        if self._pending is not None:
            time, kind, _ = self._pending
            if not out or out[-1]["kind"] != kind:
                out.append({"kind": kind, "from_s": float(time)})
        return out

    def columns(self) -> dict[str, np.ndarray]:
        """``time_s`` of the changes and every command channel used (NaN where another kind
        applies)."""
        used = set(self._used)
        if self._pending is not None:
            used.add(self._pending[1])
        channels = {k for kind in used for k in (*KINDS[kind], BRAKE)}
        names = ["time_s", *(n for n in COMMAND_CHANNELS if n in channels)]
        tail = [] if self._pending is None else _row(self._pending[0], self._pending[2])
        return {n: np.append(self._store.column(n), tail[LOG_NAMES.index(n)] if tail else [])
                for n in names}  # fmt: skip


def _row(time: float, values: dict[str, float]) -> list[float]:
    """A change as a row of :data:`LOG_NAMES` (NaN for the channels of other kinds)."""
    return [time, *(values.get(n, np.nan) for n in COMMAND_CHANNELS)]
