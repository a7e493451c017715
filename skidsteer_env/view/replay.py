"""A recorded run, ready to be drawn: its world (vehicle, terrain, course path) rebuilt from the
run's ``test.yaml`` and its vehicle's poses from ``signals.csv``.

Every run the project writes (``skidsteer run``, ``skidsteer scenario``) records, at its log
rate, the vehicle-frame origin ``x_m, y_m, z_m``, the chassis quaternion ``quat_x..quat_w``, the
roadarm angles ``roadarm_{LF..RR}_deg``, the wheel spin angles ``wheel_{LF..RR}_angle_rad``
(and ``chassis_twist_deg`` with a split chassis), which is all a replay needs. A pose between
two samples is interpolated (positions and angles linearly, the quaternion normalised-linearly);
at a sample time it is the sample itself.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from skidsteer_env.config import VehicleConfig
from skidsteer_env.errors import SkidSteerError
from skidsteer_env.terrain.composite import Terrain
from skidsteer_env.view.scene import Pose, Scene
from skidsteer_env.wheels import WHEELS

POSE_CHANNELS = ("x_m", "y_m", "z_m", "quat_x", "quat_y", "quat_z", "quat_w")


def pose_channels() -> tuple[str, ...]:
    """The columns a replay reads."""
    arms = tuple(f"roadarm_{w}_deg" for w in WHEELS.names)
    spins = tuple(f"wheel_{w}_angle_rad" for w in WHEELS.names)
    return ("time_s", *POSE_CHANNELS, *arms, *spins)


class Track:
    """The vehicle's poses over a run's recorded time (module docstring)."""

    def __init__(self, signals: dict[str, np.ndarray], source: str = "signals") -> None:
        missing = [c for c in pose_channels() if c not in signals]
        if missing:
            raise SkidSteerError(
                f"{source}: no {', '.join(missing[:4])}{' ...' if len(missing) > 4 else ''}: "
                "a replay needs the base pose, roadarm and wheel angles of every sample "
                "(recorded by skidsteer run and skidsteer scenario)"
            )
        # a run's signals.csv also has rows at its command changes, other channels empty
        rows = np.all([np.isfinite(np.asarray(signals[c], float)) for c in pose_channels()], 0)
        signals = {k: np.asarray(v, dtype=float)[rows] for k, v in signals.items()}
        self.signals = signals
        self.time = signals["time_s"]
        if len(self.time) < 1 or np.any(np.diff(self.time) <= 0.0):
            raise SkidSteerError(f"{source}: time_s must have samples and increase")
        self._position = np.stack([signals[c] for c in POSE_CHANNELS[:3]], axis=1)
        self._quat = np.stack([signals[c] for c in POSE_CHANNELS[3:]], axis=1)
        self._arm = np.radians(np.stack([signals[f"roadarm_{w}_deg"] for w in WHEELS.names], 1))
        self._spin = np.stack([signals[f"wheel_{w}_angle_rad"] for w in WHEELS.names], 1)
        twist = signals.get("chassis_twist_deg")
        self._twist = np.radians(twist) if twist is not None else np.zeros(len(self.time))

    @property
    def start(self) -> float:
        return float(self.time[0])

    @property
    def end(self) -> float:
        return float(self.time[-1])

    def _where(self, t: float) -> tuple[int, float]:
        """Sample index i and fraction f in [0, 1) with t = (1 - f) t_i + f t_(i+1)."""
        i = int(np.searchsorted(self.time, t, side="right")) - 1
        if i < 0:
            return 0, 0.0
        if i >= len(self.time) - 1:
            return len(self.time) - 1, 0.0
        return i, float((t - self.time[i]) / (self.time[i + 1] - self.time[i]))

    def value(self, name: str, t: float) -> float | None:
        """Signal ``name`` at ``t`` (linear between samples), None if not recorded."""
        column = self.signals.get(name)
        if column is None:
            return None
        i, f = self._where(t)
        return float(column[i] if f == 0.0 else (1.0 - f) * column[i] + f * column[i + 1])

    def pose(self, t: float) -> Pose:
        """The pose at time ``t`` (s; clamped to the run)."""
        i, f = self._where(t)
        if f == 0.0:
            return Pose(
                self._position[i],
                self._quat[i],
                self._arm[i],
                self._spin[i],
                float(self._twist[i]),
                float(self.time[i]),
            )
        q0, q1 = self._quat[i], self._quat[i + 1]
        q1 = q1 if float(q0 @ q1) >= 0.0 else -q1
        q = (1.0 - f) * q0 + f * q1

        def mix(a: np.ndarray) -> np.ndarray:
            return (1.0 - f) * a[i] + f * a[i + 1]

        return Pose(
            mix(self._position),
            q / np.linalg.norm(q),
            mix(self._arm),
            mix(self._spin),
            float(mix(self._twist)),
            float(t),
        )

    def arrays(self) -> tuple[np.ndarray, ...]:
        """Every sample's pose: positions (N, 3) m, quaternions (N, 4), roadarm and spin angles
        (N, 6) rad, chassis twist (N,) rad."""
        return self._position, self._quat, self._arm, self._spin, self._twist

    def extent(self, margin: float = 0.0) -> tuple[float, float, float, float]:
        """(x0, x1, y0, y1) of the vehicle's positions, widened by ``margin`` m."""
        p = self._position
        return (
            float(p[:, 0].min() - margin),
            float(p[:, 0].max() + margin),
            float(p[:, 1].min() - margin),
            float(p[:, 1].max() + margin),
        )


@dataclass
class Run:
    """A run folder's world and track: the vehicle (its overrides applied), the terrain, the
    course path (None off a course), the summary and a name for titles."""

    name: str
    vehicle: VehicleConfig
    terrain: Terrain
    track: Track
    path: np.ndarray | None = None
    summary: dict[str, Any] = field(default_factory=dict)
    folder: Path | None = None

    @property
    def drawn_extent(self) -> tuple[float, float, float, float] | None:
        """What to draw of a plane off a course: the vehicle's box and 50 m about it."""
        return self.track.extent(margin=50.0) if self.path is None else None

    def scene(self, gui: bool = False) -> Scene:
        """A scene of this run's world (the caller closes it)."""
        return Scene(self.vehicle, self.terrain, self.path, self.drawn_extent, gui=gui)


def overlay_lines(track: Track, t: float, speed: float) -> list[str]:
    """The overlay's lines at time ``t``: time (and playback speed), speed (and its target),
    state of charge, bus power."""
    lines = [f"t {t:7.1f} s" + (f"   x{speed:g}" if speed != 1.0 else "")]
    v, target = track.value("vx_m_s", t), track.value("speed_target_m_s", t)
    if v is not None:
        lines.append(f"speed {v:5.1f} m/s" + (f" (target {target:.1f})" if target else ""))
    soc = track.value("soc", t)
    if soc is not None:
        lines.append(f"SOC   {100.0 * soc:5.1f} %")
    bus = track.value("bus_power_w", t)
    if bus is not None and math.isfinite(bus):
        lines.append(f"bus   {bus / 1e3:5.0f} kW")
    return lines
