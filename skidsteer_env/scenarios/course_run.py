"""``skidsteer run``: the waypoint navigator drives a course, and the run is scored.

The vehicle starts at rest at the course start; the navigator holds the user's speed (or the
course's speed profile) along the path until it reaches the end (or ``max_distance``), or the
run fails: stuck (slower than 0.2 m/s for 10 s after the start), rollover (roll or pitch
beyond 45 deg), left the course (more than 10 m off the path), or out of time.
"""

from __future__ import annotations

import math
import sys
from collections.abc import Mapping
from pathlib import Path as FilePath
from typing import Any

import numpy as np

from skidsteer_env.config.navigator import NavigatorConfig
from skidsteer_env.control.navigator import Navigator
from skidsteer_env.control.path import Path
from skidsteer_env.courses import load_course
from skidsteer_env.courses.course import Course
from skidsteer_env.errors import NumericalFailure
from skidsteer_env.health import state_problem
from skidsteer_env.recording import Recorder
from skidsteer_env.scenarios.base import (
    ScenarioOptions,
    ScenarioResult,
    as_measured_test,
    options_metadata,
)
from skidsteer_env.scenarios.maneuvers import energy_summary
from skidsteer_env.scenarios.plots import (
    Panel,
    per_wheel,
    power_panel,
    pyplot,
    time_plot,
    title_of,
)
from skidsteer_env.sim import Simulator
from skidsteer_env.terrain.composite import Terrain
from skidsteer_env.terrain.ground import soil_name
from skidsteer_env.terrain.soilmap import UniformSoilMap

ROLLOVER_DEG = 45.0
OFF_COURSE_M = 10.0
STUCK_SPEED_M_S = 0.2
STUCK_TIME_S = 10.0
MIN_DISTANCE_M = 10.0  # a stretch shorter than this (two vehicle lengths) is not a run
CHECK_EVERY = 10  # substeps between two health checks of a run (the check costs ~5 us)
TRACKING = ("cross_track_m", "heading_error_rad", "speed_m_s")  # RunMonitor.errors' columns


def course_terrain(course: Course, soil_override: str | None) -> Terrain:
    """The course's terrain, or its surface covered by one soil (``--terrain``)."""
    terrain = course.terrain
    if soil_override:
        return Terrain(terrain.surface, UniformSoilMap(soil_name(soil_override)))
    return terrain


class RunMonitor:
    """Tracks a navigator run and says when and why it ends; ``problem`` says what was unphysical
    after a ``numerical failure`` (checked every ``check_every`` calls, see ``health``; None:
    the caller checks)."""

    def __init__(
        self,
        nav: Navigator,
        target_length: float,
        time_limit: float,
        check_every: int | None = 1,
    ) -> None:
        self.nav, self.target, self.time_limit = nav, target_length, time_limit
        self.errors = Recorder(TRACKING)  # at each control step (8 bytes a value)
        self.reason = "time limit"
        self.completed = False
        self.problem: str | None = None
        self._slow_since: float | None = None
        self._every, self._calls = check_every, 0

    def __call__(self, sim: Simulator) -> bool:
        self._calls += 1
        due = self._every is not None and self._calls % self._every == 0
        if due and self._failed(sim):
            return True
        ended = self._ended(sim)
        # a run is never scored as ended (rollover, left the course, ...) by a diverged state
        if ended and self._every is not None and not due and self._failed(sim):
            return True
        return ended

    def _failed(self, sim: Simulator) -> bool:
        self.problem = state_problem(sim)
        if self.problem is None:
            return False
        self.reason, self.completed = "numerical failure", False
        return True

    def _ended(self, sim: Simulator) -> bool:
        st, err = sim.state, self.nav.errors
        if err.s >= self.target - 0.5:
            self.reason, self.completed = "completed", True
            return True
        roll, pitch, _ = st.rpy.tolist()
        roll, pitch = abs(math.degrees(roll)), abs(math.degrees(pitch))
        if roll > ROLLOVER_DEG or pitch > ROLLOVER_DEG:
            self.reason = "rollover"
            return True
        if abs(err.cross_track) > OFF_COURSE_M:
            self.reason = "left the course"
            return True
        if sim.time > 5.0 and abs(st.speed) < STUCK_SPEED_M_S:
            self._slow_since = sim.time if self._slow_since is None else self._slow_since
            if sim.time - self._slow_since > STUCK_TIME_S:
                self.reason = "stuck"
                return True
        else:
            self._slow_since = None
        return sim.time >= self.time_limit


def drive(
    sim: Simulator,
    path: Path,
    speed: float,
    target_length: float,
    navigator: NavigatorConfig | None = None,
    progress: bool = False,
    start: tuple[float, float, float] = (0.0, 0.0, 0.0),
    start_speed: float = 0.0,
    spool: bool = False,
) -> tuple[Navigator, RunMonitor]:
    """Drive ``path`` with the navigator until ``target_length`` m or a failure; records (to
    disk as it goes with ``spool``: :meth:`Simulator.start_recording`)."""
    nav = Navigator(path, sim.cfg, navigator, speed=speed, gravity=sim.sim_cfg.gravity)
    sim.reset(x=start[0], y=start[1], yaw=start[2], speed=start_speed)
    if start_speed == 0.0:
        sim.settle(0.5, brake_torque=0.0)
    limit = 60.0 + 3.0 * target_length / max(speed, 0.5)
    monitor = RunMonitor(nav, target_length, limit, check_every=CHECK_EVERY)
    sim.signal_hooks = [
        lambda: {
            "progress_m": nav.errors.s,
            "cross_track_m": nav.errors.cross_track,
            "heading_error_deg": math.degrees(nav.errors.heading),
            "speed_target_m_s": nav.errors.speed_target,
        }
    ]
    sim.start_recording(spool=spool)
    every = max(1, round(1.0 / (nav.cfg.control_rate * sim.dt)))
    bar = _progress(target_length) if progress else None

    def controller(s: Simulator):
        cmd = nav(s)
        e = nav.errors
        monitor.errors.append_values((e.cross_track, e.heading, s.state.speed))
        if bar is not None:
            bar.update(max(0.0, min(e.s, target_length)) - bar.n)
        return cmd

    sim.run(limit + 1.0, controller, control_every=every, stop=monitor)
    if bar is not None:
        bar.close()
    if monitor.reason == "numerical failure":
        raise NumericalFailure(sim.time, monitor.problem or "", sim.dt, _HINT)
    return nav, monitor


_HINT = "nothing was written; a smaller --time-step or a saner --set value may help"


def _progress(total: float):
    from tqdm import tqdm

    return tqdm(
        total=round(total, 1), unit="m", disable=not sys.stderr.isatty(), leave=False,
        bar_format="{l_bar}{bar}| {n:.0f}/{total:.0f} m [{elapsed}<{remaining}]",
    )  # fmt: skip


def tracking_summary(monitor: RunMonitor, sig: Mapping[str, np.ndarray]) -> dict[str, Any]:
    """Cross-track, heading and speed figures of a run (the ``run`` summary contract)."""
    rec = monitor.errors
    e = np.column_stack([rec.column(n) for n in TRACKING]) if rec.rows else np.zeros((1, 3))
    return {
        "cross_track_rms_m": float(np.sqrt(np.mean(e[:, 0] ** 2))),
        "cross_track_max_m": float(np.max(np.abs(e[:, 0]))),
        "heading_error_rms_deg": float(np.degrees(np.sqrt(np.mean(e[:, 1] ** 2)))),
        "max_roll_deg": float(np.max(np.abs(sig["roll_deg"]))),
        "max_pitch_deg": float(np.max(np.abs(sig["pitch_deg"]))),
    }


def run_course(
    course_ref: str | Course,
    options: ScenarioOptions,
    speed: float | None = None,
    max_distance: float | None = None,
    progress: bool = False,
    spool: bool = False,
) -> ScenarioResult:
    """The navigator on a course (id, file or Course) at ``speed`` m/s (default: the course's
    speed profile and default speed), optionally only its first ``max_distance`` m; with
    ``spool`` the recording goes to disk as the run goes (memory flat in the run's length) and
    the result's signals are :class:`~skidsteer_env.recording.Signals` read back from it."""
    course = course_ref if isinstance(course_ref, Course) else load_course(course_ref)
    course_id = course.id
    if speed is not None and not (math.isfinite(speed) and 0.0 < speed <= 25.0):
        raise ValueError(f"speed must be in (0, 25] m/s, got {speed!r}")
    if max_distance is not None:
        if not (math.isfinite(max_distance) and max_distance >= MIN_DISTANCE_M):
            raise ValueError(f"max-distance must be >= {MIN_DISTANCE_M:g} m, got {max_distance!r}")
        course = course.stretch(max_distance + 20.0)
    target = min(course.length_m, max_distance or math.inf)
    path = course.path if speed is None else Path(course.path.points)
    terrain = course_terrain(course, options.terrain)
    sim = Simulator(options.vehicle_config(), options.sim, terrain=terrain)
    v = course.default_speed if speed is None else speed
    start = course.start_pose()
    nav, monitor = drive(sim, path, v, target, progress=progress, start=start, spool=spool)
    sig = sim.signals()
    energy = energy_summary(sim, sig)
    e = energy["energy"]
    summary = (
        {
            "scenario": "run",
            "course": course_id,
            **options_metadata(options),
            "terrain": soil_name(options.terrain) if options.terrain else "course soils",
            "speed_m_s": v,
            "completed": monitor.completed,
            "reason": monitor.reason,
            "time_s": sim.time,
            "distance_m": float(nav.errors.s),
            "mean_speed_m_s": float(nav.errors.s / sim.time) if sim.time > 0 else 0.0,
            "source_energy_kwh": e["fuel_kwh"] + e["battery_kwh"],  # fuel + battery chemical
            "fuel_l": energy["fuel_l"],
            "soc_end": energy["soc_end"],
            "peak_power_kw": energy["peak_bus_power_kw"],
            "duration_s": sim.time,
            "time_step_s": sim.dt,
        }
        | tracking_summary(monitor, sig)
        | energy
    )
    sim.close()
    plots = {"map": _map_plot(path, terrain.soil_map), "run": _run_plot(terrain.soil_map)}
    result = ScenarioResult(summary, sig, plots)
    ref = _course_reference(course_ref)
    if ref is None:
        return result
    if max_distance is not None:
        ref["length_m"] = max_distance + 20.0
    settle = {"duration_s": 0.5, "brake_nm": 0.0}
    return as_measured_test(result, sim, options, f"run {course_id}", course=ref, settle=settle)


def _course_reference(course_ref: str | Course) -> dict[str, Any] | None:
    """How a measured test names the course: its id, or its file's absolute path (None for a
    course made in Python: nothing to name it by)."""
    if isinstance(course_ref, Course):
        return None
    path = FilePath(str(course_ref))
    ref = str(path.resolve()) if path.suffix in (".yaml", ".yml") else str(course_ref)
    return {"id": ref, "start_m": 0.0}


def _outcome(summary: dict[str, Any]) -> str:
    """A run's outcome in a line: why it ended, how far, how long."""
    return (f"{summary['reason']}: {summary['distance_m']:.0f} m in {summary['time_s']:.0f} s, "
            f"{summary['mean_speed_m_s']:.1f} m/s mean")  # fmt: skip


def _soil_colors(soil_map, x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, list[str]]:
    """RGB (N, 3) of the dominant soil at the points, and the soil names."""
    from skidsteer_env.terrain.heightmap import soil_color

    names = list(soil_map.soil_names)
    rgb = np.array([soil_color(n)[:3] for n in names])
    return rgb[soil_map.dominant(x, y)], names


def _map_plot(path: Path, soil_map):
    """The course coloured by soil, the driven track by speed, start and end marked."""

    def plot(sig: dict[str, np.ndarray], summary: dict[str, Any]):
        from matplotlib.collections import LineCollection
        from matplotlib.lines import Line2D

        fig, ax = pyplot().subplots(figsize=(9, 7), layout="constrained")
        pts = path.points
        colors, names = _soil_colors(soil_map, pts[:, 0], pts[:, 1])
        segs = np.stack([pts[:-1], pts[1:]], axis=1)
        ax.add_collection(LineCollection(segs, colors=colors[:-1], lw=7, alpha=0.55))
        xy = np.stack([sig["x_m"], sig["y_m"]], axis=1)
        driven = LineCollection(np.stack([xy[:-1], xy[1:]], axis=1), cmap="viridis", lw=1.8)
        driven.set_array(sig["vx_m_s"][:-1])
        ax.add_collection(driven)
        ends = xy[np.isfinite(xy).all(axis=1)][[0, -1]]
        # the end an open ring under the start, so that a loop's coinciding ends both show
        ax.plot(*ends[0], "^", color="tab:green", ms=10, mec="k", label="start", zorder=5)
        ax.plot(*ends[1], "s", ms=15, mfc="none", mec="tab:red", mew=2.5, label="end", zorder=4)
        soil_keys = [Line2D([], [], color=c, lw=6, alpha=0.55, label=f"soil: {n}")
                     for n, c in zip(names, _soil_colors_of(names), strict=True)]  # fmt: skip
        _map_extent(ax, np.vstack([pts, xy]))
        wide = np.ptp(ax.get_xlim()) > 1.6 * np.ptp(ax.get_ylim())
        fig.colorbar(driven, ax=ax, label="speed (m/s)", location="bottom" if wide else "right",
                     shrink=0.6, aspect=30)  # fmt: skip
        ax.legend(handles=[*ax.get_legend_handles_labels()[0], *soil_keys], fontsize=8,
                  loc="upper left", bbox_to_anchor=(1.02, 1.0), borderaxespad=0.0)  # fmt: skip
        ax.set_xlabel("x (m)")
        ax.set_ylabel("y (m)")
        ax.set_title(f"{title_of('map', summary)}\n{_outcome(summary)}", fontsize=10)
        return fig

    return plot


def _map_extent(ax: Any, xy: np.ndarray, least: float = 0.25) -> None:
    """Equal axes around ``xy`` with some margin, the shorter side at least ``least`` of the
    longer (a straight course is a strip, not a line)."""
    xy = xy[np.isfinite(xy).all(axis=1)]
    lo, hi = xy.min(axis=0), xy.max(axis=0)
    span = np.maximum(hi - lo, least * float(np.max(hi - lo)) + 1e-9)
    mid, half = 0.5 * (lo + hi), 0.55 * span
    ax.set_xlim(mid[0] - half[0], mid[0] + half[0])
    ax.set_ylim(mid[1] - half[1], mid[1] + half[1])
    ax.set_aspect("equal", adjustable="box")


def _soil_colors_of(names: list[str]) -> list[tuple[float, ...]]:
    from skidsteer_env.terrain.heightmap import soil_color

    return [soil_color(n)[:3] for n in names]


def _run_plot(soil_map):
    """Speed, cross-track, torques, SOC, power flows, and elevation with the soil beneath."""
    panels = [
        Panel("speed (m/s)", ["vx_m_s", "speed_target_m_s"]),
        Panel("cross-track (m)", ["cross_track_m"], [(0.0, "path")]),
        Panel("motor torque (N m)", per_wheel("motor_{}_torque_nm"), split=True),
        Panel("SOC (-)", ["soc"]),
        power_panel(),
        Panel("elevation (m)", ["z_m"]),
    ]  # fmt: skip
    base = time_plot(panels, "course run", _outcome)

    def plot(sig: dict[str, np.ndarray], summary: dict[str, Any]):
        fig = base(sig, summary)
        ax = fig.axes[-1]
        from matplotlib.patches import Patch

        colors, names = _soil_colors(soil_map, sig["x_m"], sig["y_m"])
        z = np.asarray(sig["z_m"], dtype=float)
        lo = float(np.nanmin(z)) - 0.06 * (float(np.nanmax(z) - np.nanmin(z)) or 1.0)  # under
        ax.scatter(sig["time_s"], np.full(len(colors), lo), c=colors, marker="s", s=12)
        under = sorted(set(soil_map.dominant(sig["x_m"], sig["y_m"]).tolist()))
        keys = [Patch(color=_soil_colors_of([names[i]])[0], label=f"soil: {names[i]}")
                for i in under]  # fmt: skip
        ax.legend(
            handles=[*ax.get_legend_handles_labels()[0], *keys],
            fontsize=7,
            loc="upper left",
            bbox_to_anchor=(1.01, 1.0),
            borderaxespad=0.0,
            frameon=False,
        )
        return fig

    return plot
