"""Traction control: the drive torque cut where a wheel (or a side) slips past a slip ratio.

On soft soil a torque beyond what the soil can carry spins the wheel up (slip ratio
i = 1 - v / (omega R) towards 1): the excess becomes slip-sinkage and heat, not thrust, and
through combined slip it costs the wheel's lateral force (Wong 2008, "Theory of Ground Vehicles",
Sec. 2.4 and 6.1). Under a power limit (the battery at its floor, the genset alone) a spinning
wheel also draws the power the others need to climb. The rule: the slip speed
``omega R - v_ground`` is held under the slip speed at ratio ``limit``, ``i / (1 - i) |v|`` when
driving (braking: ``i |v|``), plus a ``floor`` always allowed; the excess cuts the torque by
``gain`` (N m per m/s), never past zero, and never a torque that works against the slip.
The navigator applies it per side (``control.navigator``); the course-following environment can
apply it per wheel under any action (``slip_limit``), as in-hub motor controllers do.
"""

from __future__ import annotations

import numpy as np


def side_ground_speeds(state, track: float) -> np.ndarray:
    """The ground speeds of the (left, right) sides' contacts, m/s: v -+ r b / 2 (``state`` a
    :class:`VehicleState`: body forward speed v and yaw rate r; ``track`` b, m)."""
    v, r = float(state.velocity_body[0]), float(state.omega_body[2])
    return np.array([v - 0.5 * r * track, v + 0.5 * r * track])


def slip_limited(torque: np.ndarray, slip_speed: np.ndarray, ground_speed: np.ndarray,
                 limit: float, gain: float, floor: float) -> np.ndarray:  # fmt: skip
    """The torques (N m, any shape) after the cut of the module docstring; ``slip_speed``:
    surface speed less ground speed, m/s; ``ground_speed`` m/s (both shaped as ``torque``);
    ``limit`` the slip ratio in (0, 1); ``gain`` N m per m/s of excess; ``floor`` m/s."""
    torque = np.asarray(torque, dtype=float)
    driving = slip_speed * ground_speed > 0.0
    ratio = np.where(driving, limit / (1.0 - limit), limit)
    allowed = ratio * np.abs(ground_speed) + floor
    cut = gain * np.maximum(np.abs(slip_speed) - allowed, 0.0)
    cut_torque = np.copysign(np.maximum(np.abs(torque) - cut, 0.0), torque)
    return np.where(slip_speed * torque <= 0.0, torque, cut_torque)
