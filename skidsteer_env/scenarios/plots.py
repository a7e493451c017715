"""PNG plots of scenario and run signals (matplotlib, headless Agg backend, imported when a
plot is drawn: pyplot costs ~0.5 s of import that an environment worker never needs).

A figure is a stack of :class:`Panel` s against time: power in kW, legends in words (``bus``,
``battery``, the wheel names ``LF``..``RR``), per-wheel quantities as small multiples (the
left and the right side side by side, front solid, middle dashed, rear dotted) so six lines
never sit on one another, reference lines (targets, the paper's figures) dashed and labelled.
The title names the maneuver, the terrain or course and the vehicle; the run's outcome is
written on the figure.
"""

from __future__ import annotations

import re
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from skidsteer_env.wheels import WHEELS

LABELS = {
    "bus_power_w": "bus (motors)", "battery_power_w": "battery", "engine_power_w": "engine",
    "generator_power_w": "generator", "brake_power_w": "friction brakes", "vx_m_s": "speed",
    "speed_target_m_s": "target", "roll_deg": "roll", "pitch_deg": "pitch",
    "yaw_unwrapped_deg": "yaw (unwrapped)", "yaw_deg": "yaw", "cross_track_m": "cross-track",
    "soc": "SOC", "z_m": "elevation", "y_m": "lateral position",
}  # fmt: skip
SIDE_COLORS = {"L": ("#08306b", "#2171b5", "#6baed6"), "R": ("#67000d", "#cb181d", "#fb6a4a")}
AXLE_STYLES = ("-", "--", ":")
_WHEEL = re.compile(r"_(LF|LM|LR|RF|RM|RR)_")
Ref = tuple[float | str, str]  # a value, or the summary key that holds it; its label


def pyplot() -> Any:
    """``matplotlib.pyplot`` on the headless Agg backend."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def per_wheel(pattern: str) -> list[str]:
    """Signal names of one quantity for all six wheels."""
    return [pattern.format(w) for w in WHEELS.names]


def label(name: str) -> str:
    """A legend label: the wheel name of a per-wheel signal, a word for the others."""
    m = _WHEEL.search(name)
    return m.group(1) if m else LABELS.get(name, name)


def scale(name: str) -> float:
    """Factor from the signal's unit to the plotted one (W to kW)."""
    return 1e-3 if name.endswith("_w") else 1.0


def wheel_style(wheel: str) -> dict[str, Any]:
    """Colour by side and axle (blues left, reds right) and line style by axle."""
    axle = int(WHEELS.axle[WHEELS.index(wheel)])
    return {"color": SIDE_COLORS[wheel[0]][axle], "ls": AXLE_STYLES[axle]}


@dataclass
class Panel:
    """One row: y label (with its unit), signal names, reference lines ``(value, label)``
    (``wheel_refs``: per wheel), and ``split`` for per-wheel signals drawn left | right."""

    ylabel: str
    names: Sequence[str]
    refs: Sequence[Ref] = ()
    split: bool = False
    wheel_refs: dict[str, Sequence[Ref]] = field(default_factory=dict)


def wheels_panel(ylabel: str, pattern: str, wheel_refs=None) -> Panel:
    """A per-wheel panel of ``pattern`` (``"wheel_{}_fz_n"``) as small multiples."""
    return Panel(ylabel, per_wheel(pattern), split=True, wheel_refs=wheel_refs or {})


def title_of(what: str, summary: dict[str, Any]) -> str:
    """``what - course or terrain - vehicle``."""
    where = summary.get("course") or summary.get("terrain") or ""
    return " - ".join(p for p in (what, str(where), str(summary.get("vehicle", ""))) if p)


def time_plot(
    panels: list[Panel | tuple[str, list[str]]],
    title: str,
    outcome: Callable[[dict[str, Any]], str] | None = None,
):
    """A figure of stacked ``panels`` against ``time_s`` (module docstring); ``outcome``
    gives the text written on it from the summary."""

    def plot(signals: dict[str, np.ndarray], summary: dict[str, Any]):
        rows = [p if isinstance(p, Panel) else Panel(p[0], p[1]) for p in panels]
        fig = pyplot().figure(figsize=(9, 2.2 * len(rows) + 0.6))
        grid = fig.add_gridspec(len(rows), 2)
        t = signals["time_s"]
        first = None
        for k, panel in enumerate(rows):
            cells = [grid[k, 0], grid[k, 1]] if panel.split else [grid[k, :]]
            axes = [fig.add_subplot(c, sharex=first) for c in cells]
            first = first or axes[0]
            _draw(axes, panel, t, signals, summary)
            if k == len(rows) - 1:
                for ax in axes:
                    ax.set_xlabel("time (s)")
        fig.suptitle(title_of(title, summary), fontsize=11)
        if outcome is not None:
            fig.text(0.99, 0.995, outcome(summary), ha="right", va="top", fontsize=8,
                     bbox={"fc": "#fff6d5", "ec": "0.6"})  # fmt: skip
        fig.tight_layout(rect=(0, 0, 1, 0.97))
        return fig

    return plot


def _draw(axes: list, panel: Panel, t: np.ndarray, signals: dict[str, np.ndarray],
          summary: dict[str, Any]) -> None:  # fmt: skip
    """One panel's lines, references and legend on its axes (two for a split panel)."""
    for k, ax in enumerate(axes):
        side = "LR"[k] if panel.split else None
        for name in panel.names:
            if name not in signals:
                continue
            lab = label(name)
            if side is not None and not lab.startswith(side):
                continue
            style = wheel_style(lab) if side is not None else {}
            ax.plot(t, signals[name] * scale(name), label=lab, lw=1.1, **style)
            for value, text in panel.wheel_refs.get(lab, ()):
                ax.axhline(value, lw=0.9, alpha=0.8, label=f"{lab} {text}", **style)
        for value, text in panel.refs:
            v = summary.get(value) if isinstance(value, str) else value
            if v is not None:
                ax.axhline(v, color="k", ls="--", lw=0.9, label=text)
        ax.set_ylabel(panel.ylabel + (f" {'left' if side == 'L' else 'right'}" if side else ""))
        ax.grid(alpha=0.3)
        handles, _ = ax.get_legend_handles_labels()
        if len(handles) > 1 or panel.refs:
            ax.legend(fontsize=7, ncol=3, loc="best")


def power_panel(names: Sequence[str] = ("engine_power_w", "generator_power_w",
                                        "battery_power_w", "bus_power_w"),
                refs: Sequence[Ref] = ()) -> Panel:  # fmt: skip
    """The power flows in kW (a plot like the paper's Fig. 14)."""
    return Panel("power (kW)", names, refs)
