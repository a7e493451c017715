"""The paper's high-speed lane change (Sec. 3.2, Figs. 13-14) as a validation: roll, lateral
shift and the power flows during the S, against the figures the paper gives.

The paper: roll under 8.25 deg; the bus power up to 150 kW during the initial acceleration; in
the S, after the run-up, "minimal power" with the engine under 10 kW and the generator at about
15 kW. The generator cannot deliver more than its engine gives it in steady state, so the pair
is read here as the paper's plot shows it: the engine under 10 kW is checked, the generator's
15 kW is reported beside ours and checked within a tolerance, which the text does not give
(:data:`GENERATOR_TOLERANCE_KW`, the size of the paper's own plotted swings).
"""

from __future__ import annotations

import os
from typing import Any

import numpy as np

from skidsteer_env.config import VehicleConfig
from skidsteer_env.scenarios import ScenarioOptions, run_scenario
from skidsteer_env.scenarios.lane_change import RUN_UP_M, LaneChangeParams
from skidsteer_env.validation.checks import Reason, check, explain

PAPER = {
    "max_roll_deg": 8.25,  # upper bound
    "lateral_shift_m": 2.0,  # the commanded S
    "peak_bus_power_kw": 150.0,  # upper bound, initial acceleration
    "engine_power_in_s_kw": 10.0,  # upper bound
    "generator_power_in_s_kw": 15.0,  # about
}
SHIFT_TOLERANCE_M = 0.2
GENERATOR_TOLERANCE_KW = 5.0
SOURCE_LIMITED = 0.98  # of the battery's discharge current limit: the run-up is source-limited
S_LENGTH_M: float = LaneChangeParams.model_fields["length"].default  # the scenario's own S


def in_s(sig: dict[str, np.ndarray]) -> np.ndarray:
    """The samples of the S proper (after the run-up, before the run-out)."""
    return (sig["x_m"] >= RUN_UP_M) & (sig["x_m"] <= RUN_UP_M + S_LENGTH_M)


def lane_change_validation(
    vehicle: str | os.PathLike | VehicleConfig = "prototype",
) -> tuple[dict[str, Any], dict[str, np.ndarray]]:
    """Run the lane change on ``vehicle``: (figures with their checks, the signals)."""
    options = ScenarioOptions(vehicle=vehicle)
    result = run_scenario("lane-change", options)
    sig, s = result.signals, result.summary
    s_samples = in_s(sig)

    def mean_kw(name: str) -> float | None:
        if name not in sig or not s_samples.any():
            return None
        return float(np.mean(sig[name][s_samples]) / 1e3)

    figures = {
        "completed": bool(s.get("completed", False)),
        "max_roll_deg": float(s["max_roll_deg"]),
        "lateral_shift_m": float(s["lateral_shift_m"]),
        "peak_lateral_offset_m": float(s["peak_lateral_offset_m"]),
        "overshoot_m": float(s["overshoot_m"]),
        "peak_bus_power_kw": float(s["peak_power_kw"]),
        "engine_power_in_s_kw": mean_kw("engine_power_w"),
        "generator_power_in_s_kw": mean_kw("generator_power_w"),
        "bus_power_in_s_kw": mean_kw("bus_power_w"),
        "mean_speed_in_s_m_s": float(np.mean(sig["vx_m_s"][s_samples]))
        if s_samples.any()
        else None,
    }
    checks = _checks(figures)
    reasons = _run_reasons(figures, sig, options.vehicle_config())
    for c in checks:  # a reason computed from the run comes before the table's
        if not c["passed"] and c["id"] in reasons:
            c["why"] = reasons[c["id"]]
    explain(checks, REASONS, figures)
    return figures | {"checks": checks}, sig


# Why a check of the lane change is missed, by check id (docs/VALIDATION.md), when the run
# itself gives no reason (:func:`_run_reasons`); formatted with the figures and ``ours``.
REASONS: dict[str, tuple[Reason, ...]] = {
    "lane_change.peak_bus_power": (
        Reason(
            "the paper's 150 kW is the capacity of its own pack and genset, which it does not "
            "publish; ours is the run-up's demand on this vehicle's sources"
        ),
    ),
    "lane_change.generator_in_s": (
        Reason(
            "a generator cannot give more than its engine in steady state, so the paper's "
            "engine under 10 kW and generator about 15 kW cannot both hold; ours leaves the S "
            "to the power follower"
        ),
    ),
}


def _checks(figures: dict[str, Any]) -> list[dict[str, Any]]:
    """The lane change's pass/fail checks against the paper (:func:`checks.check`)."""
    roll, shift = figures["max_roll_deg"], figures["lateral_shift_m"]
    bus = figures["peak_bus_power_kw"]
    engine, generator = figures["engine_power_in_s_kw"], figures["generator_power_in_s_kw"]
    p, tol, gtol = PAPER, SHIFT_TOLERANCE_M, GENERATOR_TOLERANCE_KW
    return [
        check("lane_change.max_roll", "lane change: max roll", "deg",
              f"under {p['max_roll_deg']:g}", f"< {p['max_roll_deg']:g}", roll,
              roll < p["max_roll_deg"]),
        check("lane_change.lateral_shift", "lane change: final lateral shift", "m",
              f"{p['lateral_shift_m']:g} (the commanded S)",
              f"{p['lateral_shift_m'] - tol:g} to {p['lateral_shift_m'] + tol:g}", shift,
              abs(shift - p["lateral_shift_m"]) <= tol),
        check("lane_change.peak_bus_power", "lane change: peak bus power", "kW",
              f"up to {p['peak_bus_power_kw']:g}", f"<= {p['peak_bus_power_kw']:g}", bus,
              bus <= p["peak_bus_power_kw"]),
        check("lane_change.engine_in_s", "lane change: engine power in the S", "kW",
              f"under {p['engine_power_in_s_kw']:g}", f"< {p['engine_power_in_s_kw']:g}", engine,
              engine is not None and engine < p["engine_power_in_s_kw"]),
        check("lane_change.generator_in_s", "lane change: generator power in the S", "kW",
              f"about {p['generator_power_in_s_kw']:g}",
              f"{p['generator_power_in_s_kw'] - gtol:g} to {p['generator_power_in_s_kw'] + gtol:g}",
              generator, generator is not None
              and abs(generator - p["generator_power_in_s_kw"]) <= gtol),
    ]  # fmt: skip


def _run_reasons(figures: dict[str, Any], sig: dict[str, np.ndarray], cfg: VehicleConfig) -> dict:
    """Why a lane-change figure is missed, from the run itself (by check id)."""
    out = {}
    peak = int(np.argmax(sig["bus_power_w"]))
    limit_a = cfg.power.battery.max_discharge_current_a * cfg.power.battery.cells_parallel
    current, battery_kw = sig["battery_current_a"][peak], sig["battery_power_w"][peak] / 1e3
    if current >= SOURCE_LIMITED * limit_a:
        out["lane_change.peak_bus_power"] = (
            f"the run-up is source-limited: at the peak the battery gives {battery_kw:.0f} kW at "
            f"{current:.0f} A, its discharge limit ({limit_a:.0f} A), and the generator "
            f"{sig['generator_power_w'][peak] / 1e3:.0f} kW; the paper's 150 kW is the capacity "
            "of its own pack and genset, which it does not publish"
        )
    engine = figures["engine_power_in_s_kw"]
    if engine is not None and engine < PAPER["generator_power_in_s_kw"] - GENERATOR_TOLERANCE_KW:
        out["lane_change.generator_in_s"] = (
            f"a generator cannot give more than its engine ({engine:.1f} kW in the S): with the "
            "engine under 10 kW, 15 kW from the generator is not possible in steady state"
        )
    return out
