"""Writing a benchmark: JSON, CSV tables, the Markdown report and the figures."""

from __future__ import annotations

import math
import os
from pathlib import Path

import pandas as pd

from skidsteer_env.bench import BenchResult, analysis, stats
from skidsteer_env.bench.feasibility import CRAWL_M_S, climb_words
from skidsteer_env.bench.plots import (
    intervals_figure,
    label,
    metrics_figure,
    outcomes_figure,
    profiles_figure,
    weakness_figure,
)
from skidsteer_env.bench.protocol import REFERENCE
from skidsteer_env.bench.weakness import condition_words
from skidsteer_env.io import atomic_path, save_figure, write_json

TABLE_METRICS = ("success", "time_s", "cross_track_rms_m", "source_energy_kwh_per_km",
                 "fuel_l_per_km", "max_roll_deg", "composite")  # fmt: skip


def write_bench(result: BenchResult, out_dir: str | os.PathLike) -> Path:
    """bench.json, bench.csv, summary.csv, comparison.csv, weakness.csv, segments.csv,
    unsolved.csv (the episodes no policy completes), bench.md and the figures into
    ``out_dir``."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    write_json(out / "bench.json", result.to_dict())
    tables = {"bench.csv": result.episodes, "summary.csv": result.summary,
              "comparison.csv": result.comparison, "weakness.csv": result.weakness,
              "segments.csv": result.segments, "aggregates.csv": result.aggregates,
              "profiles.csv": result.profiles, "conditions.csv": result.conditions,
              "unsolved.csv": result.unsolved}  # fmt: skip
    for name, table in tables.items():
        with atomic_path(out / name) as tmp:
            table.to_csv(tmp, index=False)
    with atomic_path(out / "bench.md") as tmp:
        tmp.write_text(markdown(result))
    save_figure(metrics_figure(result.summary), out / "metrics.png")
    save_figure(outcomes_figure(result.episodes), out / "outcomes.png")
    if not result.weakness.empty:
        save_figure(weakness_figure(result.weakness, _episode_gains(result)), out / "weakness.png")
    if not result.profiles.empty:
        save_figure(intervals_figure(result.aggregates), out / "intervals.png")
        save_figure(profiles_figure(result.profiles), out / "profiles.png")
    return out


def _episode_gains(result: BenchResult) -> pd.DataFrame:
    from skidsteer_env.bench.weakness import episode_gains

    return episode_gains(result.episodes)


def _ci(mean: float, lo: float, hi: float) -> str:
    if not math.isfinite(mean):
        return "-"
    if not (math.isfinite(lo) and math.isfinite(hi)):
        return f"{mean:.3g}"
    return f"{mean:.3g} [{lo:.3g}, {hi:.3g}]"


def markdown(result: BenchResult) -> str:
    """The report: the summary (mean [95 % CI]), the comparison with the navigator and the
    weakness table."""
    parts = [_scope(result.settings), composite_text(result) + "\n", _summary_md(result)]
    if not result.aggregates.empty:
        parts.append(_aggregates_md(result.aggregates))
    if not result.comparison.empty:
        parts.append(_comparison_md(result.comparison))
    if not result.conditions.empty:
        parts.append(_conditions_md(result.conditions))
    solved = analysis.completion_where_solved(result.episodes, result.unsolved)
    if not solved.empty:
        parts.append(_unsolved_md(result.unsolved, solved))
    if not result.weakness.empty:
        parts.append(_weakness_md(result.weakness))
    return "\n".join(parts)


def _scope(s) -> str:
    """What ran: episodes per course (a suite's named courses and cases), the seed."""
    counts = sorted({s.episodes_of(c) for c in s.courses})
    episodes = "/".join(str(n) for n in counts)
    what = f"suite {s.suite}: " if s.suite else ""
    procedural = sum(c.startswith("procedural:") for c in s.courses)
    pooled = (f"; the {procedural} procedural courses are pooled as 'procedural'"
              if procedural else "")  # fmt: skip
    return (
        f"{what}{len(s.courses)} courses, {episodes} episodes per policy and course (seed "
        f"{s.seed}){pooled}; mean [95 % CI]; time, tracking and per-km figures over "
        "completed episodes.\n"
    )


def composite_text(result: BenchResult) -> str:
    """What the composite is, on which energy basis, and why the navigator's is near 0, not 0."""
    w = stats.WEIGHTS
    text = (
        f"Composite of an episode: 1 - ({w['time']:g} t / t_nav + {w['cross_track']:g} x / x_nav "
        f"+ {w['energy']:g} e / e_nav), with t the time (no less than the speed targets' own), x "
        "the cross-track RMS and e the source energy per km (fuel and battery chemical energy: "
        "the one energy basis of episodes and segments alike), each over the navigator's median "
        "on the course over the same seeds; 0.1 is 10 % less weighted cost than the navigator's "
        "typical episode, a failed episode scores -1."
    )
    nav = result.summary
    nav = nav[(nav.policy == REFERENCE) & (nav.course == "overall") & (nav.metric == "composite")]
    if not nav.empty:
        text += (
            f" The navigator's own composite is {nav['mean'].iloc[0]:+.3f} overall, "
            "not 0 by construction: each term is normalised by the navigator's median, and the "
            "score is the mean over its episodes of a sum of ratios (their spread does not cancel;"
            " a failed episode counts -1)."
        )
    return text


def _table(header: list[str], rows: list[list[str]]) -> str:
    """A Markdown table."""
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(r) + " |" for r in rows]
    return "\n".join(lines) + "\n"


def _summary_md(result: BenchResult) -> str:
    rows = []
    for (policy, course), g in result.summary.groupby(["policy", "course"], sort=False):
        g = g.set_index("metric")
        cells = [_ci(*g.loc[m, ["mean", "ci_low", "ci_high"]]) for m in TABLE_METRICS]
        rows.append([label(policy), course, *cells])
    return _table(["policy", "course", *TABLE_METRICS], rows)


def _comparison_md(table: pd.DataFrame) -> str:
    """Against the navigator on every course; against the other policies overall (and on the
    procedural courses) only."""
    if "versus" not in table:
        table = table.assign(versus=REFERENCE)
    shown = table[(table.versus == REFERENCE) | table.course.isin(["overall", "procedural"])]
    rows = [[label(r.policy), label(r.versus), r.course,
             _ci(r.delta, r.delta_ci_low, r.delta_ci_high),
             _ci(r.p_improvement, r.p_ci_low, r.p_ci_high), "yes" if r.beats else "no"]
            for r in shown.itertuples()]  # fmt: skip
    header = ["policy", "versus", "course", "composite difference (paired)", "P(better)",
              "beats (interval above 0)"]  # fmt: skip
    return _table(header, rows)


def _conditions_md(table: pd.DataFrame) -> str:
    """The procedural cases by condition set, against the navigator."""
    rows = [[label(r.policy), r.conditions, str(r.n), f"{r.success:.2f}", f"{r.composite:+.3f}",
             _ci(r.delta, r.delta_ci_low, r.delta_ci_high), "yes" if r.beats else "no"]
            for r in table.itertuples()]  # fmt: skip
    header = ["policy", "condition set", "n", "success", "composite", "composite - navigator",
              "beats"]  # fmt: skip
    return (
        "Procedural cases by condition set (observation noise reaches every policy: a learned "
        "one in its observation, a tracker through a Kalman filter of the same sensors):\n\n"
        + _table(header, rows)
    )


def _unsolved_md(unsolved: pd.DataFrame, solved: pd.DataFrame) -> str:
    """Each policy's completion of the episodes some policy completes, and the episodes no
    policy completes: their conditions and where the policies ended."""
    rates = "; ".join(f"{label(r.policy)} {r.completed}/{r.solved}" for r in solved.itertuples())
    text = f"Completed, of the episodes at least one policy completes: {rates}.\n"
    if "feasible" in solved and solved.feasible.ne(solved.solved).any():
        rates = "; ".join(f"{label(r.policy)} {r.completed}/{r.feasible}"
                          for r in solved.itertuples())  # fmt: skip
        text += (
            "Completed, of the episodes not shown infeasible (all but those whose "
            f"gradeability event below is NO-GO): {rates}.\n"
        )
    if unsolved.empty:
        return text
    rows = [[r.course, str(r.episode), *unsolved_cells(r)] for r in unsolved.itertuples()]
    header = ["course", "episode", *UNSOLVED_HEADER]
    return (
        f"{text}\n{len(unsolved)} episodes no policy completes (the conditions drawn for the "
        "episode; the course where the policies' median episode ended; the gradeability event "
        f"there, a {CRAWL_M_S:g} m/s crawl up a plane of that grade and ground at that charge, "
        "GO when it makes good half the speed):\n\n" + _table(header, rows)
    )


UNSOLVED_HEADER = ("soil strength", "friction", "chassis kg", "start SOC", "outcomes",
                   "median m reached", "course there (1/m)", "end SOC",
                   "climb event there")  # fmt: skip


def unsolved_cells(r) -> list[str]:
    """An unsolved episode's cells after its course and episode (:data:`UNSOLVED_HEADER`)."""
    return [f"{r.soil_strength:g}", f"{r.friction_scale:.2f}", f"{r.mass_kg:.0f}",
            f"{r.start_soc:.2f}", r.outcomes, f"{r.median_distance_m:.0f}",
            f"{r.soil_there}, grade {r.grade_there:+.2f}, curvature {r.curvature_1_m_there:.3f}",
            f"{r.median_end_soc:.2f}", climb_words(r)]  # fmt: skip


def _aggregates_md(table: pd.DataFrame) -> str:
    """rliable's estimates of the composite, overall and on the procedural courses."""
    shown = table[table.course.isin(["overall", "procedural"])]
    rows = []
    for (policy, course), g in shown.groupby(["policy", "course"], sort=False):
        g = g.set_index("estimator")
        rows.append(
            [label(policy), course]
            + [_ci(*g.loc[name, ["value", "ci_low", "ci_high"]]) for name in stats.AGGREGATES]
        )
    header = ["policy", "course", *(n.replace("_", " ") for n in stats.AGGREGATES)]
    return (
        "Composite, every episode pooled (rliable's estimators; optimality gap: mean "
        "shortfall below 0, the navigator's typical episode):\n\n" + _table(header, rows)
    )


def _weakness_md(table: pd.DataFrame) -> str:
    rows = [[label(r.policy), r.level, r.condition, str(r.bin), str(r.n),
             _ci(r.gain, r.ci_low, r.ci_high)] for r in table.itertuples()]  # fmt: skip
    header = ["policy", "level", "condition", "bin", "n", "composite gain over navigator"]
    return _extremes(table) + "\n" + _table(header, rows)


def _extremes(table: pd.DataFrame) -> str:
    """Per policy, in plain words, where it beats the navigator most and where it trails it
    most (among bins whose 95 % interval excludes zero on that side)."""
    lines = []
    for policy, g in table.groupby("policy", sort=False):
        gains, losses = g[g.ci_low > 0], g[g.ci_high < 0]
        best = (
            f"better than the navigator most {_where(gains.loc[gains.gain.idxmax()])}"
            if not gains.empty
            else "clearly better than the navigator nowhere"
        )
        worst = (f"worse most {_where(losses.loc[losses.gain.idxmin()])}"
                 if not losses.empty else "clearly worse nowhere")  # fmt: skip
        lines.append(f"- {label(policy)}: {best}; {worst} (clearly: the bin's 95 % interval "
                     "excludes 0)")  # fmt: skip
    return "\n".join(lines) + "\n"


def _where(row: pd.Series) -> str:
    """A weakness bin in words: "in episodes with chassis mass, kg in [6710, 7190] (composite
    +0.084 [0.012, 0.21])"."""
    words = condition_words(row.level, row.condition)
    gain = f"composite {_ci(row.gain, row.ci_low, row.ci_high)}"
    return f"in {row.level}s with {words}{_bin_words(row.bin)} ({gain})"


def _bin_words(bin_label: str) -> str:
    """A bin's label as the end of a phrase: "[a, b]" -> " in [a, b]", "0.28" -> " at 0.28", a
    named bin ("SOC > 0.6", "soft soil") after a colon."""
    text = str(bin_label)
    if text.startswith("["):
        return f" in {text}"
    try:
        float(text)
    except ValueError:
        return f": {text}"
    return f" at {text}"
