"""``skidsteer validate``: the paper's tests side by side with ours, in one report.

Table 1 (the skid turn: measured, the paper's model, ours; calibration targets and predictions
marked as such), roll and yaw; the lane change (roll, shift, power flows in a plot like the
paper's Fig. 14); pass or fail against each paper figure. ``OUT/report.json`` holds
``skid_turn`` {``yaw_total_deg``, ``max_roll_deg``, ``drift_m``, ``torque_mae_predicted_nm``,
...}, ``lane_change`` {``max_roll_deg``, ``lateral_shift_m``, ``peak_bus_power_kw``,
``engine_power_in_s_kw``, ``generator_power_in_s_kw``, ...}, ``checks`` [{``id``, ``name``,
``unit``, ``paper``, ``threshold``, ``ours``, ``passed``, and for a miss ``why``}
(:mod:`skidsteer_env.validation.checks`)] and ``vehicle_note`` (what the vehicle is, and the
calibrated vehicle beside the default); ``OUT/report.md`` and ``OUT/lane_change_power.png``
beside it. ``skidsteer validate`` exits 1 when a check is missed (:func:`exit_code`).
"""

from __future__ import annotations

import os
import textwrap
from pathlib import Path
from typing import Any

import numpy as np

from skidsteer_env.config import VehicleConfig
from skidsteer_env.formatting import figure, label_and_unit
from skidsteer_env.io import atomic_path, write_json
from skidsteer_env.validation.lane_change import PAPER, in_s, lane_change_validation
from skidsteer_env.validation.skid_turn import skid_turn_validation

DEFAULT_VEHICLE = "prototype"
CALIBRATED_VEHICLE = "prototype-skid-calibrated"
# What each shipped vehicle is, for the report's first line; the pointer from any other vehicle
# to the skid turn's own (docs/VALIDATION.md, docs/PHYSICS.md 9.1).
VEHICLE_NOTES = {
    DEFAULT_VEHICLE: "the default of validate, the environment, demo and bench: the 25 m/s design",
    CALIBRATED_VEHICLE: "the vehicle of the paper's skid turn, its unpublished numbers fitted to "
    "Table 1 (skidsteer validate --fit)",
}
CALIBRATED_POINTER = (
    f"The paper measured its skid turn on 'a similarly designed prototype': --vehicle "
    f"{CALIBRATED_VEHICLE} is that vehicle, fitted to Table 1. It is not the default because one "
    "gear cannot do both: the measured spin needs a hub gear over wheel radius of 45-75 per m, a "
    "25 m/s top speed needs under 42 per m (the calibrated vehicle tops out near 23.4 m/s; "
    "docs/VALIDATION.md)."
)
FLOWS = (("bus_power_w", "bus (motors)"), ("battery_power_w", "battery"),
         ("engine_power_w", "engine"), ("generator_power_w", "generator"))  # fmt: skip


def validate(
    out: str | os.PathLike,
    vehicle: str | os.PathLike | VehicleConfig = "prototype",
    spread: bool = False,
) -> dict[str, Any]:
    """Run the paper's tests on ``vehicle``, write the report into ``out`` and return it."""
    skid = skid_turn_validation(vehicle, spread=spread)
    lane, sig = lane_change_validation(vehicle)
    name = vehicle.name if isinstance(vehicle, VehicleConfig) else str(vehicle)
    report = {
        "vehicle": name,
        "vehicle_note": vehicle_note(name),
        "skid_turn": {k: v for k, v in skid.items() if k not in ("checks", "summary")},
        "lane_change": {k: v for k, v in lane.items() if k != "checks"},
        "checks": skid["checks"] + lane["checks"],
    }
    folder = Path(out)
    folder.mkdir(parents=True, exist_ok=True)
    write_json(folder / "report.json", report)
    _power_figure(sig, folder / "lane_change_power.png")
    with atomic_path(folder / "report.md") as tmp:
        tmp.write_text(markdown(report))
    return report


def vehicle_note(name: str) -> str:
    """What the vehicle is, and (for any but the calibrated one) the pointer to it."""
    note = VEHICLE_NOTES.get(name, "not a shipped vehicle")
    return note + ("" if name == CALIBRATED_VEHICLE else ". " + CALIBRATED_POINTER)


def exit_code(report: dict[str, Any]) -> int:
    """``skidsteer validate``'s exit code: 0 when every check is met, 1 when one is missed."""
    return 0 if all(c["passed"] for c in report["checks"]) else 1


COLUMNS = ("result", "check", "unit", "paper", "pass if", "ours")


def check_rows(report: dict[str, Any]) -> list[tuple[str, ...]]:
    """One row per check in :data:`COLUMNS`' order: the paper's figure and our threshold apart."""
    return [("pass" if c["passed"] else "MISS", c["name"], c["unit"], c["paper"],
             c["threshold"], figure(c["ours"])) for c in report["checks"]]  # fmt: skip


def console(report: dict[str, Any], out: str) -> str:
    """The report as the console shows it: the vehicle, the checks as a table, each miss's
    reason under it, the count."""
    wrap = textwrap.TextWrapper(width=100, initial_indent="  ", subsequent_indent="  ")
    lines = wrap.wrap(f"vehicle {report['vehicle']}: {report['vehicle_note']}") + [""]
    rows = [COLUMNS, *check_rows(report)]
    widths = [max(len(r[i]) for r in rows) for i in range(len(COLUMNS))]
    why = textwrap.TextWrapper(
        width=100, initial_indent="        why: ", subsequent_indent=" " * 13
    )
    for row, c in zip(rows, [None, *report["checks"]], strict=True):
        lines.append(
            "  " + "  ".join(v.ljust(w) for v, w in zip(row, widths, strict=True)).rstrip()
        )
        if c is not None and not c["passed"]:
            lines += why.wrap(c["why"])
    if "lane_change" in report:
        lines += [""] + wrap.wrap(shift_line(report["lane_change"]))
    passed = sum(c["passed"] for c in report["checks"])
    lines.append(f"{passed} of {len(report['checks'])} paper figures met; report in {out}/")
    return "\n".join(lines)


def shift_line(lane: dict[str, Any]) -> str:
    """The lane change's lateral motion in a sentence: the final shift the check reads, the
    peak offset and the overshoot past the target lane beside it."""
    shift = lane["lateral_shift_m"]
    return (f"lane change: final shift {figure(shift)} m, peak offset "
            f"{figure(lane['peak_lateral_offset_m'])} m, overshoot {figure(lane['overshoot_m'])} m "
            f"past the commanded {PAPER['lateral_shift_m']:g} m lane (the paper's 2 m is the "
            "commanded S; it gives no overshoot figure)")  # fmt: skip


def markdown(report: dict[str, Any]) -> str:
    """The report as Markdown: checks, Table 1, the per-motor predictions, the lane change."""
    passed = sum(c["passed"] for c in report["checks"])
    lines = [f"# Validation against the paper: {report['vehicle']}", "",
             f"Vehicle {report['vehicle']}: {report['vehicle_note']}", "",
             f"{passed} of {len(report['checks'])} paper figures met.", "",
             "| " + " | ".join(COLUMNS) + " |", "|---" * len(COLUMNS) + "|"]  # fmt: skip
    lines += ["| " + " | ".join(row) + " |" for row in check_rows(report)]
    missed = [c for c in report["checks"] if not c["passed"]]
    if missed:
        lines += ["", "Why the missed ones are missed:", ""]
        lines += [f"- {c['name']}: {c['why']}." for c in missed]
    skid = report["skid_turn"]
    lines += ["", "## Skid turn (Table 1)", "",
              "| quantity | unit | measured | paper's model | ours | role |",
              "|---|---|---|---|---|---|"]  # fmt: skip
    lines += [f"| {r['quantity']} | {r['unit']} | {figure(r['measured'])} | "
              f"{figure(r['paper_model'])} | {figure(r['ours'])} | {r['role']} |"
              for r in skid["table"]]  # fmt: skip
    lines += ["", f"Per-motor torque error (a prediction: the motors were not fitted): ours "
              f"{figure(skid['torque_mae_predicted_nm'])} N m, the paper's model "
              f"{figure(skid['paper_model_torque_mae_nm'])} N m. Drift {figure(skid['drift_m'])} m "
              f"({'left its spot' if skid['drifted'] else 'in place'})."]  # fmt: skip
    lane = report["lane_change"]
    lines += ["", "## Lane change (Figs. 13-14)", "", shift_line(lane) + ".", "",
              "| figure | unit | ours |", "|---|---|---|"]  # fmt: skip
    lines += [f"| {' | '.join(label_and_unit(k))} | {figure(v)} |" for k, v in lane.items()]
    lines += ["", "![lane change power flows](lane_change_power.png)", ""]
    return "\n".join(lines)


def _power_figure(sig: dict[str, np.ndarray], path: Path) -> None:
    """Power flows of the lane change against time, the S shaded (as the paper's Fig. 14)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from skidsteer_env.scenarios.plots import LINE_STYLES, REF_STYLES

    t = sig["time_s"]
    fig, ax = plt.subplots(figsize=(9, 3.6), layout="constrained")
    for name, label in FLOWS:
        if name in sig:
            ax.plot(t, sig[name] / 1e3, label=label, **({"lw": 1.2} | LINE_STYLES.get(name, {})))
    s_samples = in_s(sig)
    if s_samples.any():
        ax.axvspan(float(t[s_samples][0]), float(t[s_samples][-1]), color="0.85", label="the S")
    ax.axhline(150.0, label="paper: up to 150 kW", **REF_STYLES["paper"])
    ax.set_xlabel("time (s)")
    ax.set_ylabel("power (kW)")
    ax.set_title("lane change: power flows")
    ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0.0)
    ax.grid(alpha=0.3)
    with atomic_path(path, suffix=".png") as tmp:
        fig.savefig(tmp, dpi=110, bbox_inches="tight")
    plt.close(fig)
