"""Plots of a study (matplotlib, headless Agg): each metric against each factor, and the
Pareto front of two metrics.

``plots/<metric>.png``: one panel per factor, the metric of every successful run against that
factor's value (text factors at evenly spaced positions) in the unit an engineer reads
(:data:`DISPLAY_UNITS`: kPa, not Pa with a 1e5 offset). In a grid design the runs that share
the values of all other factors are joined by a line, coloured by the first other factor and
keyed by its value with its unit, the key over the panel: the effect of one factor with the
rest held. ``plots/pareto.png``: every run in the two metrics, the runs no other run beats on
both joined and labelled with their factor values (labels pushed apart where they would meet).
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from skidsteer_env.io import save_figure
from skidsteer_env.study.metrics import axis_label, unit_of
from skidsteer_env.study.schema import Study
from skidsteer_env.study.table import numeric, pareto_front

MAX_LEGEND = 8
# SI units shown scaled: (shown unit, factor from the SI value)
DISPLAY_UNITS = {"Pa": ("kPa", 1e-3), "N": ("kN", 1e-3), "W": ("kW", 1e-3),
                 "N/m": ("kN/m", 1e-3), "N m": ("kN m", 1e-3)}  # fmt: skip


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def write_plots(table: pd.DataFrame, study: Study, out_dir: str | os.PathLike) -> list[Path]:
    """Every plot of the study into ``out_dir/plots``; their paths."""
    folder = Path(out_dir) / "plots"
    ok = table[table["status"] == "ok"].reset_index(drop=True)
    paths = []
    if len(ok) and study.config.factors:
        for metric in study.config.metrics:
            fig = metric_figure(ok, study, metric.name)
            paths.append(save_figure(fig, folder / f"{_file_name(metric.name)}.png"))
    if len(ok) and study.config.pareto is not None:
        paths.append(save_figure(pareto_figure(table, study), folder / "pareto.png"))
    return paths


def metric_label(study: Study, name: str) -> str:
    """Axis label of a metric (its study label and unit, or the defaults)."""
    m = next(m for m in study.config.metrics if m.name == name)
    return axis_label(name, m.label, m.unit)


def factor_unit(study: Study, name: str) -> tuple[str, float]:
    """A factor's unit as shown and the factor from its values to it (Pa -> kPa, 1e-3)."""
    f = study.config.factors[name]
    unit = unit_of(name) if f.unit is None else f.unit
    return DISPLAY_UNITS.get(unit, (unit, 1.0))


def _is_number(value: Any) -> bool:
    """A number (NumPy's too), not a bool."""
    return isinstance(value, (int, float, np.number)) and not isinstance(value, (bool, np.bool_))


def factor_label(study: Study, name: str) -> str:
    """Axis label of a factor, in its shown unit."""
    return axis_label(name, study.config.factors[name].label, factor_unit(study, name)[0])


def factor_value(study: Study, name: str, value: Any) -> str:
    """A factor's value in words with its shown unit ("inflation pressure 80 kPa")."""
    f = study.config.factors[name]
    words = f.label or name.rsplit(".", 1)[-1].replace("_", " ")
    if not _is_number(value):
        return f"{words} {value}"
    unit, k = factor_unit(study, name)
    unit = "" if unit in ("", "-") else f" {unit}"
    return f"{words} {float(value) * k:.4g}{unit}"


def metric_figure(ok: pd.DataFrame, study: Study, metric: str):
    """One panel per factor: ``metric`` against the factor's values."""
    plt = _pyplot()
    factors = list(study.config.factors)
    fig, axes = plt.subplots(1, len(factors), figsize=(4.4 * len(factors), 4.4), squeeze=False,
                             layout="constrained")  # fmt: skip
    y = numeric(ok, metric)
    for ax, name in zip(axes[0], factors, strict=True):
        x = _positions(ax, ok[name], study.config.factors[name].log, factor_unit(study, name)[1])
        others = [f for f in factors if f != name]
        if study.config.design == "grid" and others:
            _lines(ax, ok, x, y, others, study)
        else:
            ax.plot(x, y, "o", ms=5)
        ax.set_xlabel(factor_label(study, name))
        ax.set_ylabel(metric_label(study, metric))
        ax.grid(alpha=0.3)
    fig.suptitle(f"{study.name}: {metric} against each factor")
    return fig


def _positions(ax: Any, column: pd.Series, log: bool, k: float = 1.0) -> np.ndarray:
    """x of each run: the value (times ``k``, to the shown unit), or the index of a text value
    (with tick labels)."""
    values = list(column)
    if all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in values):
        if log:
            ax.set_xscale("log")
        else:
            ax.ticklabel_format(axis="x", style="plain", useOffset=False)
        return np.asarray(values, dtype=float) * k
    levels = list(dict.fromkeys(str(v) for v in values))
    ax.set_xticks(range(len(levels)), levels, rotation=20)
    return np.array([levels.index(str(v)) for v in values], dtype=float)


def _lines(
    ax: Any, ok: pd.DataFrame, x: np.ndarray, y: np.ndarray, others: list[str], study: Study
) -> None:
    """Join the runs that share every other factor's value; colour by the first other one,
    keyed by its value and unit over the panel."""
    plt = _pyplot()
    keys = [tuple(str(ok[o].iloc[i]) for o in others) for i in range(len(ok))]
    colour_levels = list(dict.fromkeys(k[0] for k in keys))
    colours = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    shown: set[str] = set()
    for key in dict.fromkeys(keys):
        idx = np.array([i for i, k in enumerate(keys) if k == key])
        idx = idx[np.argsort(x[idx], kind="stable")]
        level = key[0]
        colour = colours[colour_levels.index(level) % len(colours)]
        value = ok[others[0]].iloc[int(idx[0])]
        label = factor_value(study, others[0], value) if level not in shown else None
        shown.add(level)
        ax.plot(x[idx], y[idx], "o-", ms=5, lw=1.2, color=colour, alpha=0.85, label=label)
    if len(colour_levels) <= MAX_LEGEND:
        ax.legend(fontsize=7, loc="lower center", bbox_to_anchor=(0.5, 1.0), ncol=2,
                  frameon=False)  # fmt: skip


def pareto_figure(table: pd.DataFrame, study: Study):
    """The two Pareto metrics of every run, the front joined and labelled."""
    plt = _pyplot()
    p = study.config.pareto
    ok = table[table["status"] == "ok"].reset_index(drop=True)
    x, y = numeric(ok, p.x), numeric(ok, p.y)
    front = pareto_front(ok, p.x, p.y, tuple(p.maximize))
    fig, ax = plt.subplots(figsize=(8, 5.5), layout="constrained")
    ax.plot(x[~front], y[~front], "o", color="0.6", ms=5, label="dominated")
    order = np.flatnonzero(front)[np.argsort(x[front], kind="stable")]
    ax.plot(x[order], y[order], "o-", color="C3", ms=6, lw=1.5, label="Pareto front")
    notes = [ax.annotate(_short_factors(ok.iloc[i], study), (x[i], y[i]), fontsize=7,
                         xytext=(5, 4), textcoords="offset points",
                         arrowprops={"arrowstyle": "-", "color": "0.6", "lw": 0.6})
             for i in order]  # fmt: skip
    ax.set_xlabel(metric_label(study, p.x))
    ax.set_ylabel(metric_label(study, p.y))
    ax.grid(alpha=0.3)
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0.0)
    ax.set_title(f"{study.name}: Pareto front, {p.x} against {p.y}")
    _apart(fig, notes)
    return fig


def _apart(fig: Any, notes: list, tries: int = 12) -> None:
    """Push labels down, one line at a time, off every label placed before them (their text
    boxes; the leader lines may cross)."""
    from matplotlib.text import Text

    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()
    placed: list = []
    for note in notes:
        for _ in range(tries):
            note.update_positions(renderer)
            box = Text.get_window_extent(note, renderer)  # the text's, not its arrow's
            if not any(box.overlaps(b) for b in placed):
                break
            dx, dy = note.xyann
            note.xyann = (dx, dy - 1.2 * 7)  # one 7 pt line lower
        placed.append(box)


def _short_factors(row: pd.Series, study: Study) -> str:
    """A run's factor values with their units ("dry-sand, 6440 kg, 80 kPa")."""
    parts = []
    for name in study.config.factors:
        value = row[name]
        if _is_number(value):
            unit, k = factor_unit(study, name)
            parts.append(f"{float(value) * k:.4g}" + ("" if unit in ("", "-") else f" {unit}"))
        else:
            parts.append(str(value))
    return ", ".join(parts)


def _file_name(metric: str) -> str:
    return metric.replace("/", "_")
