"""The benchmark's figures: metrics per course with 95 % interval whiskers, outcomes per
course, and where the navigator is weak (gain over it by condition)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

SHOWN = {
    "success": "success rate", "time_s": "time, s (completed)",
    "cross_track_rms_m": "cross-track RMS, m (completed)",
    "source_energy_kwh_per_km": "source energy, kWh/km (completed)",
    "fuel_l_per_km": "fuel, l/km (completed)", "max_roll_deg": "max roll, deg",
    "composite": "composite score (navigator near 0)",
}  # fmt: skip


def label(policy: str) -> str:
    """A policy's short name in legends and tables: a tracker's name as given; a model's
    folder for a ``model.zip`` (``ppo_residual``), the run and the file for another file of a
    run, so that a run's models and checkpoints stay apart (``ppo-v25/final_model``,
    ``ppo-v25/rl_model_200000_steps`` for ``ppo-v25/checkpoints/rl_model_200000_steps.zip``)."""
    path = Path(policy)
    if path.suffix != ".zip":
        return policy
    if path.stem == "model":
        return path.parent.name or path.stem
    run = path.parent.parent if path.parent.name == "checkpoints" else path.parent
    return f"{run.name}/{path.stem}" if run.name else path.stem


def metrics_figure(summary: pd.DataFrame):
    """A panel per metric: bars per course (and overall), one per policy, with CI whiskers."""
    import matplotlib.pyplot as plt

    shown = [m for m in SHOWN if m in set(summary.metric)]
    fig, axes = plt.subplots(len(shown), 1, figsize=(10, 2.6 * len(shown)), squeeze=False)
    policies = list(dict.fromkeys(summary.policy))
    courses = list(dict.fromkeys(summary.course))
    width = 0.8 / max(len(policies), 1)
    x = np.arange(len(courses))
    for ax, metric in zip(axes[:, 0], shown, strict=True):
        for k, policy in enumerate(policies):
            rows = summary[(summary.policy == policy) & (summary.metric == metric)]
            rows = rows.set_index("course").reindex(courses)
            mean = rows["mean"].to_numpy(float)
            err = np.abs(np.vstack([mean - rows.ci_low, rows.ci_high - mean]).astype(float))
            ax.bar(x + k * width, mean, width, yerr=np.nan_to_num(err), capsize=2,
                   label=label(policy))  # fmt: skip
        ax.set_xticks(x + 0.4 - width / 2, courses, rotation=20, ha="right", fontsize=8)
        ax.set_title(SHOWN[metric], fontsize=9)
    axes[0, 0].legend(fontsize=7)
    fig.tight_layout()
    return fig


def outcomes_figure(episodes: pd.DataFrame):
    """Stacked bars of episode outcomes (completed, rollover, stuck, ...) per policy and
    course."""
    import matplotlib.pyplot as plt

    counts = episodes.groupby(["policy", "course", "outcome"], sort=False).size().unstack(
        fill_value=0)  # fmt: skip
    fig, ax = plt.subplots(figsize=(max(6, 0.6 * len(counts)), 4))
    bottom = np.zeros(len(counts))
    for outcome in counts.columns:
        ax.bar(np.arange(len(counts)), counts[outcome], bottom=bottom, label=outcome)
        bottom += counts[outcome].to_numpy()
    names = [f"{label(p)}\n{c}" for p, c in counts.index]
    ax.set_xticks(np.arange(len(counts)), names, rotation=60, ha="right", fontsize=7)
    ax.set_ylabel("episodes")
    ax.legend(fontsize=7)
    fig.tight_layout()
    return fig


def weakness_figure(table: pd.DataFrame, gains: pd.DataFrame):
    """A panel per condition: mean composite gain over the navigator per bin (x: the bin's mean
    condition) with CI whiskers, per policy; per-episode gains as dots."""
    import matplotlib.pyplot as plt

    from skidsteer_env.bench.weakness import condition_words

    conds = list(dict.fromkeys(zip(table.level, table.condition, strict=True)))
    colour = {p: f"C{k}" for k, p in enumerate(dict.fromkeys(table.policy))}
    cols = 3
    rows = -(-len(conds) // cols)
    fig, axes = plt.subplots(rows, cols, figsize=(4 * cols, 3 * rows), squeeze=False,
                             layout="constrained")  # fmt: skip
    for ax, (level, cond) in zip(axes.ravel(), conds, strict=False):
        part = table[(table.level == level) & (table.condition == cond)]
        for policy, g in part.groupby("policy", sort=False):
            if level == "episode" and cond in gains:
                dots = gains[gains.policy == policy]
                ax.plot(dots[cond], dots.gain, ".", alpha=0.3, ms=3, color=colour[policy])
            err = np.abs(np.vstack([g.gain - g.ci_low, g.ci_high - g.gain]).astype(float))
            ax.errorbar(g.x, g.gain, yerr=np.nan_to_num(err), fmt="o-", capsize=3,
                        color=colour[policy], label=label(policy))  # fmt: skip
        ax.axhline(0.0, color="k", lw=0.8)
        ax.set_title(f"by {level}", fontsize=8)
        ax.set_xlabel(condition_words(level, cond), fontsize=8)
        ax.set_ylabel("composite gain over navigator", fontsize=8)
    for ax in axes.ravel()[len(conds) :]:
        ax.axis("off")
    if conds:  # one legend for every panel, above them (outside the data)
        handles, labels = axes[0, 0].get_legend_handles_labels()
        fig.legend(handles, labels, loc="outside upper center", ncol=max(1, len(labels)),
                   fontsize=8, frameon=False)  # fmt: skip
    return fig


ESTIMATORS = {"median": "median", "iqm": "IQM", "mean": "mean",
              "optimality_gap": "optimality gap (lower is better)"}  # fmt: skip


def intervals_figure(table: pd.DataFrame):
    """rliable's interval estimates: a panel per estimator (columns) and course group (rows:
    overall, procedural), a 95 % interval bar and point per policy."""
    import matplotlib.pyplot as plt
    from matplotlib.ticker import MaxNLocator

    groups = [g for g in ("overall", "procedural") if g in set(table.course)]
    policies = list(dict.fromkeys(table.policy))
    colour = {p: f"C{k}" for k, p in enumerate(policies)}
    fig, axes = plt.subplots(len(groups), len(ESTIMATORS), squeeze=False, layout="constrained",
                             figsize=(3.2 * len(ESTIMATORS), 0.5 + 0.45 * len(policies) *
                                      len(groups)))  # fmt: skip
    y = np.arange(len(policies))
    for row, group in zip(axes, groups, strict=True):
        for ax, (name, title) in zip(row, ESTIMATORS.items(), strict=True):
            part = table[(table.course == group) & (table.estimator == name)]
            part = part.set_index("policy").reindex(policies)
            for k, policy in enumerate(policies):
                lo, hi, v = part.loc[policy, ["ci_low", "ci_high", "value"]].astype(float)
                ax.barh(k, hi - lo, left=lo, height=0.6, color=colour[policy], alpha=0.6)
                ax.plot([v, v], [k - 0.3, k + 0.3], color="k", lw=1.2)
            ax.axvline(0.0, color="0.5", lw=0.8, ls=":")
            ax.set_yticks(y, [label(p) for p in policies] if ax is row[0] else [], fontsize=8)
            ax.set_title(f"{title}, {group}", fontsize=8)
            ax.set_xlabel("composite score", fontsize=8)
            ax.tick_params(labelsize=7)
            ax.xaxis.set_major_locator(MaxNLocator(5))  # a panel 3 inches wide: 5 labels fit
    return fig


def profiles_figure(table: pd.DataFrame):
    """rliable's performance profiles: per course group, the fraction of episodes whose
    composite exceeds tau, per policy, with its 95 % band."""
    import matplotlib.pyplot as plt

    groups = list(dict.fromkeys(table.course))
    fig, axes = plt.subplots(1, len(groups), figsize=(5 * len(groups), 3.6), squeeze=False,
                             layout="constrained")  # fmt: skip
    for ax, group in zip(axes[0], groups, strict=True):
        for k, (policy, g) in enumerate(table[table.course == group].groupby("policy", sort=False)):
            ax.plot(g.tau, g.fraction, color=f"C{k}", label=label(policy))
            ax.fill_between(g.tau, g.ci_low, g.ci_high, color=f"C{k}", alpha=0.2, lw=0)
        ax.axvline(0.0, color="0.5", lw=0.8, ls=":")
        ax.set_xlim(*_profile_span(table[table.course == group]))
        ax.set_xlabel("composite score tau (0: the navigator's typical episode)", fontsize=8)
        ax.set_ylabel("fraction of episodes scoring above tau\n(a failed one scores -1)",
                      fontsize=8)  # fmt: skip
        ax.set_title(group, fontsize=9)
        ax.set_ylim(0.0, 1.02)
    handles, labels = axes[0, 0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="outside right upper", fontsize=8, frameon=False)
    return fig


def _profile_span(table: pd.DataFrame) -> tuple[float, float]:
    """The tau range where some profile falls, past the failures' step at -1 (with a margin)."""
    falling = []
    for _, g in table.groupby("policy", sort=False):
        f = g.fraction.to_numpy(float)
        tau = g.tau.to_numpy(float)
        inner = (f < f[1] - 1e-9) & (f > 1e-9)  # below the value just past -1, above 0
        falling += list(tau[inner])
    if not falling:
        return -1.0, 1.0
    lo, hi = min(falling), max(falling)
    margin = 0.1 * max(hi - lo, 0.05)
    return max(-1.0, lo - margin), min(1.0, hi + margin)
