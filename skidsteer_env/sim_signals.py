"""The Simulator's recorded signals: what a row holds, when rows are taken, where they go.

:class:`SignalRecording` is a part of :class:`skidsteer_env.sim.Simulator` (a mixin): it reads
the simulator's present ``state`` and substep state ``st``, its ``elements`` (each adds its own
signals to a row) and ``signal_hooks``, and keeps the rows in a
:class:`~skidsteer_env.recording.Recorder` (in memory) or a
:class:`~skidsteer_env.recording.SpoolRecorder` (spooled to disk, so a long run's memory stays
flat), with every command change in a :class:`~skidsteer_env.runfile.commands.CommandLog`.
"""

from __future__ import annotations

import math
from collections.abc import Mapping

import numpy as np

from skidsteer_env.recording import Recorder, SpoolRecorder
from skidsteer_env.runfile.commands import CommandLog
from skidsteer_env.wheels import WHEELS


class SignalRecording:
    """Recording for the Simulator (see the module docstring)."""

    def _new_recording(self) -> None:
        """An empty recording in memory and command log (nothing recorded yet)."""
        self.recorder = Recorder()
        self.command_log = CommandLog()

    def start_recording(self, at_log_rate: bool = True, spool: bool = False) -> None:
        """Record signals (at the log rate; or only at :meth:`record_now` calls), every
        command change (:attr:`command_log`) and energy flows from now on; ``spool``: the
        rows go to disk as they come (:mod:`skidsteer_env.recording`), so a long run's memory
        stays flat, and :meth:`signals` reads them back."""
        self.recording = True
        self._log_rate_rows = at_log_rate
        self.recorder = SpoolRecorder() if spool else Recorder()
        self.command_log = CommandLog(spool)
        self.reset_energy()
        yaw = math.degrees(self.state.rpy[2])
        self._yaw_last = (yaw, yaw)  # the unwrapped yaw starts at the wrapped one
        self._record()

    def record_now(self) -> None:
        """Append a row of signals of the present state (e.g. at a measured test's times)."""
        self._query()
        self._record()

    def _record(self) -> None:
        if not self._stepped:
            return
        row = self._row()
        self._yaw_last = row["yaw_deg"], row["yaw_unwrapped_deg"]
        self.recorder.append(row)

    def signal_names(self) -> list[str]:
        """The names of the signals this simulator records (``time_s`` first)."""
        return list(self._row())

    def _row(self) -> dict[str, float]:
        """The signals of the present state, by name."""
        s, st = self.state, self.st
        row: dict[str, float] = {
            "time_s": self.time,
            "x_m": s.position[0],
            "y_m": s.position[1],
            "z_m": s.position[2],
            "roll_deg": math.degrees(s.rpy[0]),
            "pitch_deg": math.degrees(s.rpy[1]),
            "yaw_deg": math.degrees(s.rpy[2]),
            "roll_rate_rad_s": s.omega_body[0],
            "pitch_rate_rad_s": s.omega_body[1],
            "yaw_rate_rad_s": s.omega_body[2],
            "vx_m_s": s.velocity_body[0],
            "vy_m_s": s.velocity_body[1],
            "vz_m_s": s.velocity_body[2],
            "ax_m_s2": s.accel_body[0],
            "ay_m_s2": s.accel_body[1],
            "az_m_s2": s.accel_body[2],
        }
        yaw, (last, unwrapped) = row["yaw_deg"], self._yaw_last
        row["yaw_unwrapped_deg"] = unwrapped + (yaw - last + 180.0) % 360.0 - 180.0
        for axis, q in zip("xyzw", st.quat, strict=True):
            row[f"quat_{axis}"] = q
        for i, w in enumerate(WHEELS.names):
            row[f"wheel_{w}_angle_rad"] = st.spin_angle[i]
        for element in self.elements:
            element.record(row, st)
        for hook in self.signal_hooks:
            row.update(hook())
        return row

    def signals(self) -> Mapping[str, np.ndarray]:
        """Recorded signals as columns (``time_s`` first): arrays by name, or a
        :class:`~skidsteer_env.recording.Signals` mapping that reads them from the spool."""
        return self.recorder.columns()
