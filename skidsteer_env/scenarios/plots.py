"""PNG plots of scenario and run signals (matplotlib, headless Agg backend, imported when a
plot is drawn: pyplot costs ~0.5 s of import that an environment worker never needs).

A figure is a stack of :class:`Panel` s against time: power in kW, forces in kN, legends in
words (``bus``, ``battery``, the wheel names ``LF``..``RR``) outside the data on the right,
per-wheel quantities as small multiples (the left and the right side side by side, front solid,
middle dashed, rear dotted), the bus power drawn wide and pale under the battery's so that the
two stay visible where they are equal, the generator dashed over the engine. Reference lines
carry their label on the line and a look by what they are (:data:`REF_STYLES`: a target grey
dashed, the paper's figure purple dash-dot, a measurement black dotted); per-wheel means of the
paper (measured and the paper's model) are markers at the right end of the wheel's line. The
title names the maneuver, the terrain or course and the vehicle, the run's outcome under it.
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
# a value (or the summary key that holds it), its label and, optionally, its kind (a key of
# REF_STYLES; by default "paper" for a label that starts so, "measured" for one that says so,
# else "target")
Ref = tuple[float | str, str] | tuple[float | str, str, str]
REF_STYLES = {
    "target": {"color": "0.35", "ls": "--", "lw": 1.0},
    "paper": {"color": "#6a3d9a", "ls": "-.", "lw": 1.3},
    "measured": {"color": "k", "ls": ":", "lw": 1.8},
}
MEAN_MARKERS = {"measured": {"marker": "o"}, "paper": {"marker": "D", "mfc": "none", "mew": 1.4}}
LINE_STYLES = {  # the power flows: the bus wide and pale beneath, the generator dashed
    "bus_power_w": {"color": "C3", "lw": 3.0, "alpha": 0.4, "zorder": 1},
    "battery_power_w": {"color": "C2", "lw": 1.1}, "engine_power_w": {"color": "C1", "lw": 1.1},
    "generator_power_w": {"color": "C0", "lw": 1.2, "ls": "--"},
    "brake_power_w": {"color": "C4", "lw": 1.1},
}  # fmt: skip
LABEL_GAP = 0.09  # of the axes' height between two reference labels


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
    """Factor from the signal's unit to the plotted one (W to kW, N to kN)."""
    return 1e-3 if name.endswith(("_w", "_n")) else 1.0


def ref_kind(ref: Ref) -> str:
    """A reference's kind (:data:`Ref`)."""
    if len(ref) > 2:
        return str(ref[2])
    text = ref[1].lower()
    return "paper" if text.startswith("paper") else "measured" if "measured" in text else "target"


def wheel_style(wheel: str) -> dict[str, Any]:
    """Colour by side and axle (blues left, reds right) and line style by axle."""
    axle = int(WHEELS.axle[WHEELS.index(wheel)])
    return {"color": SIDE_COLORS[wheel[0]][axle], "ls": AXLE_STYLES[axle]}


@dataclass
class Panel:
    """One row: y label (with its unit), signal names, reference lines (:data:`Ref`;
    ``wheel_refs``: per wheel, drawn as markers at the line's end), ``points`` (time s, value,
    label: a figure of the paper at one time), and ``split`` for per-wheel signals drawn
    left | right."""

    ylabel: str
    names: Sequence[str]
    refs: Sequence[Ref] = ()
    split: bool = False
    wheel_refs: dict[str, Sequence[Ref]] = field(default_factory=dict)
    points: Sequence[tuple[float, float, str]] = ()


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
    gives the line written under the title from the summary."""

    def plot(signals: dict[str, np.ndarray], summary: dict[str, Any]):
        rows = [p if isinstance(p, Panel) else Panel(p[0], p[1]) for p in panels]
        fig = pyplot().figure(figsize=(11, 2.2 * len(rows) + 0.8), layout="constrained")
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
        head = title_of(title, summary)
        fig.suptitle(head + (f"\n{outcome(summary)}" if outcome is not None else ""), fontsize=10)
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
            style = wheel_style(lab) if side is not None else LINE_STYLES.get(name, {})
            ax.plot(t, signals[name] * scale(name), label=lab, **({"lw": 1.1} | style))
            if lab in panel.wheel_refs:
                _wheel_means(ax, t, panel.wheel_refs[lab], wheel_style(lab))
        lines = [(summary.get(r[0]) if isinstance(r[0], str) else r[0], r[1], ref_kind(r))
                 for r in panel.refs]  # fmt: skip
        lines = [(v, text, kind) for v, text, kind in lines if v is not None]
        for v, _, kind in lines:
            ax.axhline(v, **REF_STYLES[kind])
        for time, value, text in panel.points:
            ax.plot([time], [value], "*", ms=12, color=REF_STYLES["paper"]["color"], mec="k")
            ax.annotate(text, (time, value), xytext=(-6, 6), textcoords="offset points",
                        ha="right", fontsize=7, color=REF_STYLES["paper"]["color"])  # fmt: skip
        ax.set_ylabel(panel.ylabel + (f" {'left' if side == 'L' else 'right'}" if side else ""))
        ax.grid(alpha=0.3)
        _label_refs(ax, [(v, text, kind) for v, text, kind in lines if text])
        handles, _ = ax.get_legend_handles_labels()
        if panel.wheel_refs:
            handles += _mean_keys(panel.wheel_refs)
        if len(handles) > 1:
            ax.legend(handles=handles, fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0),
                      borderaxespad=0.0, frameon=False)  # fmt: skip


def _wheel_means(ax: Any, t: np.ndarray, refs: Sequence[Ref], style: dict[str, Any]) -> None:
    """Per-wheel reference means as markers just past the end of the wheel's line."""
    if not len(refs) or not len(t):
        return
    x = float(t[-1]) + 0.03 * float(t[-1] - t[0])
    for r in refs:
        marker = MEAN_MARKERS.get(ref_kind(r), MEAN_MARKERS["measured"])
        ax.plot([x], [r[0]], ls="none", ms=6, color=style["color"], mec=style["color"], **marker)


def _mean_keys(wheel_refs: dict[str, Sequence[Ref]]) -> list:
    """Legend keys of the per-wheel markers (one per kind present)."""
    from matplotlib.lines import Line2D

    kinds = dict.fromkeys(ref_kind(r) for refs in wheel_refs.values() for r in refs)
    words = {"measured": "measured mean", "paper": "paper model mean"}
    return [Line2D([], [], ls="none", color="0.3", ms=6, label=words.get(k, k),
                   **MEAN_MARKERS.get(k, MEAN_MARKERS["measured"])) for k in kinds]  # fmt: skip


def _label_refs(ax: Any, lines: list[tuple[float, str, str]]) -> None:
    """Each reference's label on its line at the right end, pushed apart so that none sits on
    another (at least :data:`LABEL_GAP` of the axes' height between two)."""
    if not lines:
        return
    lo, hi = ax.get_ylim()
    top = max(v for v, _, _ in lines)
    if hi > lo and (top - lo) / (hi - lo) > 0.85:  # headroom for the label over the top line
        hi = top + 0.15 * (hi - lo)
        ax.set_ylim(lo, hi)
    order = sorted(lines, key=lambda r: r[0])
    ys = [(v - lo) / (hi - lo) if hi > lo else 0.5 for v, _, _ in order]
    for i in range(1, len(ys)):
        ys[i] = max(ys[i], ys[i - 1] + LABEL_GAP)
    shift = max(0.0, ys[-1] - 0.97)
    ys = [y - shift for y in ys]
    for (_, text, kind), y in zip(order, ys, strict=True):
        ax.text(0.995, y + 0.01, text, transform=ax.transAxes, ha="right", va="bottom",
                fontsize=7, color=REF_STYLES[kind]["color"],
                bbox={"fc": "white", "ec": "none", "alpha": 0.75, "pad": 0.5})  # fmt: skip


def power_panel(names: Sequence[str] = ("engine_power_w", "generator_power_w",
                                        "battery_power_w", "bus_power_w"),
                refs: Sequence[Ref] = ()) -> Panel:  # fmt: skip
    """The power flows in kW (a plot like the paper's Fig. 14)."""
    return Panel("power (kW)", names, refs)
