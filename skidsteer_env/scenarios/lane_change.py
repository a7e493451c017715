"""``lane-change``: the paper's high-speed S-shaped lane change (Sec. 3.2, Figs. 13-14).

From rest the navigator accelerates on a straight to 25 m/s (the paper's "initial
acceleration"), then follows a cosine S of ``shift`` m (default 2 m) over ``length`` m
(default 80 m), then straight again, holding speed. The summary reports the maximum roll (paper:
under 8.25 deg), the lateral shift (final: the mean offset from 50 m past the S on; the peak
offset and the overshoot past the target lane beside it), and the power flows: the peak bus
power (paper: up to 150 kW during the initial acceleration) and the mean engine and generator
power during the maneuver (paper: under 10 kW engine, about 15 kW generator, helped by
regeneration on the inner wheels).
"""

from __future__ import annotations

import math

import numpy as np
from pydantic import Field, field_validator

from skidsteer_env.config.course import MAX_SPEED_M_S
from skidsteer_env.control.path import Path
from skidsteer_env.scenarios.base import (
    ScenarioOptions,
    ScenarioParams,
    ScenarioResult,
    as_measured_test,
    base_summary,
    make_simulator,
)
from skidsteer_env.scenarios.course_run import drive, tracking_summary
from skidsteer_env.scenarios.maneuvers import energy_summary
from skidsteer_env.scenarios.plots import Panel, power_panel, time_plot

RUN_UP_M = 500.0
RUN_OUT_M = 200.0


class LaneChangeParams(ScenarioParams):
    """``lane-change`` settings."""

    speed: float = Field(25.0, gt=0.0, le=MAX_SPEED_M_S, description="m/s, held through the S")
    shift: float = Field(2.0, ge=-20.0, le=20.0, description="m, lateral (negative: right)")
    length: float = Field(80.0, ge=10.0, le=1000.0, description="m, of the S")

    @field_validator("shift")
    @classmethod
    def _non_zero(cls, value: float) -> float:
        if value == 0.0:
            raise ValueError("a lane change needs a non-zero shift")
        return value


def lane_change_path(shift: float, length: float, run_up: float = RUN_UP_M) -> Path:
    """Straight ``run_up`` m, an S of lateral ``shift`` over ``length`` m, straight run-out."""
    x_s = np.linspace(0.0, length, max(int(length), 2))
    y_s = 0.5 * shift * (1.0 - np.cos(math.pi * x_s / length))
    up = np.c_[np.arange(0.0, run_up, 2.0), np.zeros(int(run_up / 2.0))]
    s_curve = np.c_[run_up + x_s, y_s]
    out = np.c_[
        run_up + length + np.arange(2.0, RUN_OUT_M, 2.0), np.full(int(RUN_OUT_M / 2) - 1, shift)
    ]
    return Path(np.vstack((up, s_curve, out)))


def _plot(shift: float):
    """Lateral position, speed, roll and power flows beside the target and the paper's figures
    (roll under 8.25 deg; up to 150 kW at the run-up; engine under 10 kW and generator about
    15 kW through the S)."""

    def outcome(s: dict) -> str:
        return (
            f"{s['reason']}: final shift {s['lateral_shift_m']:.2f} m (peak "
            f"{s['peak_lateral_offset_m']:.2f} m, overshoot {s['overshoot_m']:.2f} m), max roll "
            f"{s['max_roll_deg']:.1f} deg (paper < 8.25)"
        )

    return time_plot(
        [
            Panel("y (m)", ["y_m"], [(0.0, "lane"), (shift, "target lane")]),
            Panel("speed (m/s)", ["vx_m_s", "speed_target_m_s"]),
            Panel("roll (deg)", ["roll_deg"], [(8.25, "paper: under 8.25"), (-8.25, "", "paper")]),
            power_panel(refs=[(150.0, "paper: peak bus up to 150 kW"),
                              (15.0, "paper: generator about 15 kW in the S"),
                              (10.0, "paper: engine under 10 kW in the S")]),
        ],
        "lane change",
        outcome,
    )  # fmt: skip


def _peak_offset(sig, shift: float, y_before: float) -> float:
    """The largest lateral offset from the start lane toward ``shift`` (m, signed as ``shift``):
    the overshoot past the target lane is this less the shift."""
    toward = np.sign(shift) * (np.asarray(sig["y_m"]) - y_before)
    return float(np.sign(shift) * np.max(toward))


def lane_change(options: ScenarioOptions) -> ScenarioResult:
    """Run the lane change; params ``speed`` (25 m/s), ``shift`` (2 m), ``length`` (80 m)."""
    p = LaneChangeParams.of("lane-change", options.params)
    speed, shift, length = p.speed, p.shift, p.length
    path = lane_change_path(shift, length)
    sim = make_simulator(options)
    nav, monitor = drive(sim, path, speed, path.length)
    sig = sim.signals()
    x = sig["x_m"]
    during = (x >= RUN_UP_M - 20.0) & (x <= RUN_UP_M + length + 20.0)
    if not during.any():
        during = np.ones_like(x, dtype=bool)
    y_before = float(np.mean(sig["y_m"][x < RUN_UP_M - 50.0])) if (x < RUN_UP_M - 50).any() else 0.0
    after = x > RUN_UP_M + length + 50.0
    y_after = float(np.mean(sig["y_m"][after])) if after.any() else float(sig["y_m"][-1])

    peak = _peak_offset(sig, shift, y_before)

    def mean_kw(name: str) -> float | None:
        return float(np.mean(sig[name][during]) / 1e3) if name in sig else None

    summary = (
        base_summary("lane-change", sim, options, sim.time)
        | {
            "completed": monitor.completed,
            "reason": monitor.reason,
            "target_speed_m_s": speed,
            "max_roll_deg": float(np.max(np.abs(sig["roll_deg"][during]))),
            "lateral_shift_m": y_after - y_before,
            "peak_lateral_offset_m": peak,
            "overshoot_m": max(0.0, abs(peak) - abs(shift)),
            "mean_speed_m_s": float(np.mean(sig["vx_m_s"][during])),
            "peak_power_kw": float(np.max(sig["bus_power_w"]) / 1e3)
            if "bus_power_w" in sig
            else None,
            "engine_power_kw_maneuver": mean_kw("engine_power_w"),
            "generator_power_kw_maneuver": mean_kw("generator_power_w"),
            "paper": {
                "max_roll_deg": "< 8.25",
                "peak_power_kw": 150.0,
                "engine_power_kw_maneuver": "< 10",
                "generator_power_kw_maneuver": 15.0,
            },
        }
        | tracking_summary(monitor, sig)
        | energy_summary(sim, sig)
    )
    summary["max_roll_deg"] = float(np.max(np.abs(sig["roll_deg"][during])))
    sim.close()
    plots = {"lane_change": _plot(shift)}
    result = ScenarioResult(summary, sig, plots)
    settle = {"duration_s": 0.5, "brake_nm": 0.0}
    return as_measured_test(result, sim, options, "lane-change", settle=settle)
