"""The console summary after a run: the figures that matter first, each with its unit and
rounded for reading (:mod:`skidsteer_env.formatting`), then where the files are.

A course run (``scenario`` "run": ``skidsteer run`` and the demo's) leads with the tracking
errors, then the outcome, the speed (the target, and where it comes from, beside the mean), the
energy and the limits; any other scenario prints its first keys with units.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from skidsteer_env.formatting import figure, label_and_unit

SUMMARY_KEYS_SHOWN = 16
# in summary.json, not worth a console line each (``duration_s`` repeats ``time_s``)
NOT_SHOWN = ("paper", "package_version", "command_line", "overrides", "duration_s")


def print_summary(summary: dict[str, Any], out: Path, speed_given: bool = False) -> None:
    """The summary's console lines and where its files are; ``speed_given``: a course run's
    target speed came from ``--speed`` (held throughout), not the course's profile."""
    lines = run_lines(summary, speed_given) if summary.get("scenario") == "run" else None
    for line in lines or scenario_lines(summary):
        print(line)
    print(f"results in {out}/ (summary.json, signals.csv, *.png)")


def _row(label: str, text: str) -> str:
    return f"  {label:24s} {text}"


def run_lines(s: dict[str, Any], speed_given: bool = False) -> list[str]:
    """A course run's summary: cross-track first (RMS and max, m), heading, outcome, speed
    (target and its source beside the mean), energy, power and attitude limits."""
    source = "--speed, held throughout" if speed_given else "the course's default and profile"
    return [
        _row("cross-track error", f"RMS {figure(s['cross_track_rms_m'])} m, "
             f"max {figure(s['cross_track_max_m'])} m"),
        _row("heading error", f"RMS {figure(s['heading_error_rms_deg'])} deg"),
        _row("outcome", f"{s['reason']}: {figure(s['distance_m'])} m in "
             f"{figure(s['time_s'])} s on {s['course']}"),
        _row("speed", f"target {figure(float(s['speed_m_s']))} m/s ({source}), "
             f"mean {figure(s['mean_speed_m_s'])} m/s"),
        _row("source energy", f"{figure(s['source_energy_kwh'])} kWh (fuel "
             f"{figure(float(s['fuel_l']))} l; battery SOC {figure(s.get('soc_start'))} -> "
             f"{figure(s['soc_end'])})"),
        _row("peak bus power", f"{figure(s['peak_power_kw'])} kW"),
        _row("max roll / pitch", f"{figure(s['max_roll_deg'])} / {figure(s['max_pitch_deg'])} deg"),
        _row("vehicle, terrain", f"{s['vehicle']}, {s['terrain']}; time step "
             f"{figure(1e3 * s['time_step_s'])} ms"),
    ]  # fmt: skip


def scenario_lines(summary: dict[str, Any]) -> list[str]:
    """The first :data:`SUMMARY_KEYS_SHOWN` keys, each with its words, value and unit."""
    shown = {k: v for k, v in summary.items() if k not in NOT_SHOWN}
    lines = []
    for key, value in list(shown.items())[:SUMMARY_KEYS_SHOWN]:
        label, unit = label_and_unit(key)
        if isinstance(value, dict):
            text = json.dumps(_rounded(value))[:110]
        elif isinstance(value, list):
            text = ", ".join(map(str, value)) if len(value) <= 6 else f"[{len(value)} values]"
            text = text or "none"
        else:
            text = f"{figure(value)} {unit}".rstrip()
        lines.append(_row(label, text))
    return lines


def _rounded(value: Any) -> Any:
    if isinstance(value, float):
        return round(value, 3)
    if isinstance(value, dict):
        return {k: _rounded(v) for k, v in value.items()}
    return value
