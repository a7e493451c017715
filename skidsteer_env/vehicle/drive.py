"""Wheel actuation requests: drive commands, torque limits, per-wheel speed control.

A :class:`DriveCommand` gives six wheel torques (or left/right torques), or left/right wheel
speed targets that a PI loop per wheel tracks (each hub motor controls its own speed, as the
paper's skid-turn data show equal speeds and unequal torques), plus a friction-brake torque per
wheel. Torques are at the wheel, after the hub gear. Wheel speed is the spin joint's rate
relative to the roadarm, i.e. motor speed / gear ratio.

As a force element (:class:`DriveRequest`, stage ``request``) it turns the simulator's present
command into the wheel-torque request ``st.torque_request`` and the friction-brake request
``st.brake_request`` (with ``st.braking``) for the actuators (:mod:`.drivetrain`); it applies
no load itself. Effects of the request stage (a torque lag) act on what it publishes.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from skidsteer_env.config.vehicle import DriveConfig
from skidsteer_env.elements.base import ForceElement
from skidsteer_env.elements.state import SubstepState
from skidsteer_env.kernel import kernel
from skidsteer_env.wheels import WHEELS


@dataclass(frozen=True)
class DriveCommand:
    """What the wheels are asked to do for the next substeps.

    ``wheel_torque``: (6,) N m at the wheels, order LF LM LR RF RM RR; ``side_speed``:
    (left, right) wheel speed targets in rad/s (used when ``wheel_torque`` is None);
    ``brake_torque``: friction brake capacity per wheel, N m (scalar or (6,)).
    """

    wheel_torque: np.ndarray | None = None
    side_speed: tuple[float, float] | None = None
    brake_torque: np.ndarray | float = 0.0

    @classmethod
    def sides(cls, left_nm: float, right_nm: float, brake_torque: float = 0.0) -> DriveCommand:
        """The same torque on the three wheels of each side."""
        return cls(wheel_torque=WHEELS.sides(left_nm, right_nm), brake_torque=brake_torque)

    @classmethod
    def speeds(cls, left_rad_s: float, right_rad_s: float) -> DriveCommand:
        """Wheel-speed targets per side, tracked by each wheel's PI loop."""
        return cls(side_speed=(float(left_rad_s), float(right_rad_s)))


class WheelDrive:
    """Turns commands into wheel torques (6,) and brake capacities (6,)."""

    def __init__(self, cfg: DriveConfig, n: int = WHEELS.count) -> None:
        self.cfg = cfg
        self.max_torque = cfg.max_wheel_torque
        self.kp, self.ki = cfg.speed_controller.kp, cfg.speed_controller.ki
        self.integral = np.zeros(n)
        self._uniform = (math.nan, np.zeros(n))  # the last uniform capacity (N m), its array

    def reset(self) -> None:
        self.integral[:] = 0.0

    def torques(self, command: DriveCommand, wheel_speed: np.ndarray, dt: float) -> np.ndarray:
        """Wheel torques (6,) N m for ``command`` given wheel speeds (6,) rad/s."""
        if command.wheel_torque is not None:
            torque = np.asarray(command.wheel_torque, dtype=float)
            # np.clip's values for a fraction of its call (its Python dispatch)
            return np.minimum(np.maximum(torque, -self.max_torque), self.max_torque)
        if command.side_speed is None:
            return np.zeros_like(wheel_speed)
        left, right = command.side_speed
        out = np.empty_like(wheel_speed)
        _speed_pi(
            left, right, WHEELS.side, wheel_speed, self.integral, self.kp, self.ki,
            self.max_torque, dt, out,
        )  # fmt: skip
        return out

    def brakes(self, command: DriveCommand) -> np.ndarray:
        """Friction-brake torque capacity (6,) N m, limited by the brake's rating."""
        if type(command.brake_torque) is float:  # one capacity for every wheel: no broadcast
            return self._uniform_brakes(command.brake_torque)
        brake = np.broadcast_to(np.asarray(command.brake_torque, dtype=float), (WHEELS.count,))
        if np.any(brake < 0):
            raise ValueError("brake_torque must be >= 0")
        return np.minimum(brake, self.cfg.max_brake_torque)

    def _uniform_brakes(self, brake: float) -> np.ndarray:
        """:meth:`brakes` of one capacity ``brake`` (N m) on every wheel: the same array while
        the capacity repeats (a command is made every control step; readers never write it,
        and a read-only flag would make the core kernel compile for another type)."""
        if brake < 0:
            raise ValueError("brake_torque must be >= 0")
        last = self._uniform[0]
        if brake != last or math.copysign(1.0, brake) != math.copysign(1.0, last):
            capacity = np.full(WHEELS.count, min(brake, self.cfg.max_brake_torque), dtype=float)
            self._uniform = (brake, capacity)
        return self._uniform[1]


class DriveRequest(ForceElement):
    """The present command as wheel-torque and brake requests (module docstring)."""

    name = "drive_request"
    stage = "request"

    def __init__(self, cfg: DriveConfig, command: DriveCommand) -> None:
        self.drive = WheelDrive(cfg)
        self.command = command  # the present command, pushed down by the simulator
        self._last = None
        self._fixed: np.ndarray | None = None

    def reset(self) -> None:
        self.drive.reset()
        self._last = None

    def take_command(self, st: SubstepState) -> np.ndarray | None:
        """Take the present command (a new one): publish its brake request, and return its
        fixed wheel torques (None: speed targets, tracked every substep)."""
        cmd = self.command
        self._last = cmd
        brakes = self.drive.brakes(cmd)
        if brakes is not st.brake_request:  # (a repeated capacity comes as the same array)
            st.brake_request, st.braking = brakes, bool(brakes.any())
        fixed = cmd.wheel_torque is not None or cmd.side_speed is None
        self._fixed = self.drive.torques(cmd, st.spin_rate, st.dt) if fixed else None
        return self._fixed

    def compute(self, st: SubstepState) -> None:
        cmd = self.command
        if cmd is not self._last:  # a new command: its brakes and fixed torques once
            self.take_command(st)
        if self._fixed is not None:
            st.torque_request = self._fixed
        else:
            st.torque_request = self.drive.torques(cmd, st.spin_rate, st.dt)


@kernel
def _speed_pi(left, right, side, speed, integral, kp, ki, limit, dt, out):
    """Per-wheel PI on speed (``side`` 0: left target, 1: right) with conditional integration:
    the integral does not wind up while the output is saturated in the direction of the error."""
    for i in range(speed.shape[0]):
        error = (left if side[i] == 0 else right) - speed[i]
        raw = kp * error + ki * (integral[i] + error * dt)
        torque = min(max(raw, -limit), limit)
        if not (torque != raw and error * raw > 0.0):
            integral[i] += error * dt
        out[i] = torque
