"""``skidsteer validate``: the paper's tests side by side with ours, in one report.

Table 1 (the skid turn: measured, the paper's model, ours; calibration targets and predictions
marked as such), roll and yaw; the lane change (roll, shift, power flows in a plot like the
paper's Fig. 14); pass or fail against each paper figure. ``OUT/report.json`` holds
``skid_turn`` {``yaw_total_deg``, ``max_roll_deg``, ``drift_m``, ``torque_mae_predicted_nm``,
...}, ``lane_change`` {``max_roll_deg``, ``lateral_shift_m``, ``peak_bus_power_kw``,
``engine_power_in_s_kw``, ``generator_power_in_s_kw``, ...} and ``checks`` [{``name``,
``paper``, ``ours``, ``passed``}]; ``OUT/report.md`` and ``OUT/lane_change_power.png`` beside it.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

import numpy as np

from skidsteer_env.config import VehicleConfig
from skidsteer_env.io import atomic_path, write_json
from skidsteer_env.validation.lane_change import in_s, lane_change_validation
from skidsteer_env.validation.skid_turn import skid_turn_validation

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


def _fmt(value: Any) -> str:
    if value is None:
        return "-"
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, float):
        return f"{value:.4g}"
    return str(value)


def markdown(report: dict[str, Any]) -> str:
    """The report as Markdown: checks, Table 1, the per-motor predictions, the lane change."""
    passed = sum(c["passed"] for c in report["checks"])
    lines = [f"# Validation against the paper: {report['vehicle']}", "",
             f"{passed} of {len(report['checks'])} paper figures met.", "",
             "| check | paper | ours | passed |", "|---|---|---|---|"]  # fmt: skip
    lines += [f"| {c['name']} | {_fmt(c['paper'])} | {_fmt(c['ours'])} | {_fmt(c['passed'])} |"
              for c in report["checks"]]  # fmt: skip
    missed = [c for c in report["checks"] if not c["passed"]]
    if missed:
        lines += ["", "Why the missed ones are missed:", ""]
        lines += [f"- {c['name']}: {c.get('why', 'no reason known')}." for c in missed]
    skid = report["skid_turn"]
    lines += ["", "## Skid turn (Table 1)", "",
              "| quantity | unit | measured | paper's model | ours | role |",
              "|---|---|---|---|---|---|"]  # fmt: skip
    lines += [f"| {r['quantity']} | {r['unit']} | {_fmt(r['measured'])} | "
              f"{_fmt(r['paper_model'])} | {_fmt(r['ours'])} | {r['role']} |"
              for r in skid["table"]]  # fmt: skip
    lines += ["", f"Per-motor torque error (a prediction: the motors were not fitted): ours "
              f"{_fmt(skid['torque_mae_predicted_nm'])} N m, the paper's model "
              f"{_fmt(skid['paper_model_torque_mae_nm'])} N m. Drift {_fmt(skid['drift_m'])} m "
              f"({'left its spot' if skid['drifted'] else 'in place'})."]  # fmt: skip
    lane = report["lane_change"]
    lines += ["", "## Lane change (Figs. 13-14)", "", "| figure | ours |", "|---|---|"]
    lines += [f"| {k} | {_fmt(v)} |" for k, v in lane.items()]
    lines += ["", "![lane change power flows](lane_change_power.png)", ""]
    return "\n".join(lines)


def _power_figure(sig: dict[str, np.ndarray], path: Path) -> None:
    """Power flows of the lane change against time, the S shaded (as the paper's Fig. 14)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    t = sig["time_s"]
    fig, ax = plt.subplots(figsize=(8, 3.6))
    for name, label in FLOWS:
        if name in sig:
            ax.plot(t, sig[name] / 1e3, label=label, lw=1.2)
    s_samples = in_s(sig)
    if s_samples.any():
        ax.axvspan(float(t[s_samples][0]), float(t[s_samples][-1]), color="0.85", label="the S")
    ax.axhline(150.0, color="k", ls=":", lw=0.8, label="paper: up to 150 kW")
    ax.set_xlabel("time (s)")
    ax.set_ylabel("power (kW)")
    ax.set_title("lane change: power flows")
    ax.legend(fontsize=7, ncol=3)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    with atomic_path(path, suffix=".png") as tmp:
        fig.savefig(tmp, dpi=110)
    plt.close(fig)
