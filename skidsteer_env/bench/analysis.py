"""From episode records to the benchmark's tables: the per-course summary with intervals, the
comparison of each policy with the navigator, and where the navigator is weak.

Tables are pandas DataFrames: ``episodes`` (one row per episode, ``bench.csv``), ``segments``
(one row per ``segment_m`` of path per episode, ``segments.csv``), ``summary`` (policy x course
x metric, ``summary.csv``), ``comparison`` (policy x course: composite difference and
probability of improvement over the navigator) and ``weakness`` (policy x condition x bin).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pandas as pd

from skidsteer_env.bench import stats
from skidsteer_env.bench.protocol import REFERENCE

OVERALL = "overall"
PROCEDURAL = "procedural"
# (metric, over which episodes): "completed" figures are NaN for the others (left out)
METRICS = {
    "success": "all", "time_s": "completed", "mean_speed_m_s": "completed",
    "cross_track_rms_m": "completed", "cross_track_max_m": "completed",
    "source_energy_kwh_per_km": "completed", "bus_energy_kwh_per_km": "completed",
    "fuel_l_per_km": "completed", "max_roll_deg": "all", "composite": "all",
}  # fmt: skip
REF_KEYS = ("time_s", "cross_track_rms_m", "source_energy_kwh_per_km")
ENERGY_FLOOR_KWH_PER_KM = 0.1  # a segment's energy normaliser (downhill segments draw ~0)


def counted_time(episodes: pd.DataFrame) -> np.ndarray:
    """The time the composite counts, s: no less than the speed targets' own time (as the
    reward's progress, faster than the target earns nothing)."""
    return np.maximum(episodes.time_s.to_numpy(float), episodes.target_time_s.to_numpy(float))


def reference_medians(episodes: pd.DataFrame) -> dict[str, dict[str, float]]:
    """Per course, the navigator's medians (completed episodes) of time (as counted), cross-track
    RMS and source energy per km: the composite's normalisers."""
    nav = episodes[(episodes.policy == REFERENCE) & (episodes.success > 0.5)]
    nav = nav.assign(time_s=counted_time(nav))
    return {c: {k: float(g[k].median()) for k in REF_KEYS} for c, g in nav.groupby("course")}


def add_composite(episodes: pd.DataFrame) -> pd.DataFrame:
    """``episodes`` with its ``composite`` column (NaN on a course the navigator never
    completed, or with no navigator in the benchmark)."""
    out = episodes.copy()
    out["composite"] = math.nan
    for course, ref in reference_medians(episodes).items():
        rows = out.course == course
        g = out[rows]
        out.loc[rows, "composite"] = stats.composite(
            counted_time(g), g.cross_track_rms_m, g.source_energy_kwh_per_km, g.success, ref
        )
    return out


def group_of(course: str) -> str:
    """The table row a course's episodes count under: its own id, or ``procedural`` for every
    procedural course (a suite's cases are samples of one distribution, pooled)."""
    return PROCEDURAL if course.startswith("procedural:") else course


def strata(courses: list[str]) -> dict[str, list[list[str]]]:
    """Per table row (each named course, ``procedural`` if any, ``overall``): its strata, each a
    list of courses whose episodes are pooled. ``overall``: each named course a stratum, the
    procedural courses one; every stratum weighs the same in a mean over strata."""
    groups: dict[str, list[str]] = {}
    for course in courses:
        groups.setdefault(group_of(course), []).append(course)
    rows = {group: [members] for group, members in groups.items()}
    return rows | {OVERALL: list(groups.values())}


def summary(episodes: pd.DataFrame, seed: int) -> pd.DataFrame:
    """Per policy, course (procedural courses pooled as ``procedural``; and ``overall``: the
    strata of :func:`strata`, each weighing the same) and metric: n, mean and IQM, each with
    its 95 % bootstrap interval."""
    rows = []
    for policy, g in episodes.groupby("policy", sort=False):
        for group, parts in strata(list(dict.fromkeys(g.course))).items():
            for metric in METRICS:
                samples = [_pooled(g, members, metric) for members in parts]
                rows.append({"policy": policy, "course": group, "metric": metric}
                            | _estimates(samples, seed, policy, group, metric))  # fmt: skip
    return pd.DataFrame(rows)


def _pooled(g: pd.DataFrame, courses: list[str], metric: str) -> np.ndarray:
    return g[g.course.isin(courses)][metric].to_numpy(float)


def _estimates(samples: list[np.ndarray], seed: int, *key: str) -> dict[str, float]:
    mean = stats.mean_interval(samples, stats.rng_for(seed, *key, "mean"))
    q = stats.mean_interval(samples, stats.rng_for(seed, *key, "iqm"), "iqm")
    return {"n": mean["n"], "mean": mean["value"], "ci_low": mean["ci_low"],
            "ci_high": mean["ci_high"], "iqm": q["value"], "iqm_ci_low": q["ci_low"],
            "iqm_ci_high": q["ci_high"]}  # fmt: skip


def paired_scores(
    episodes: pd.DataFrame, policy: str, course: str, versus: str = REFERENCE
) -> tuple[np.ndarray, ...]:
    """The composite scores of ``policy`` and of ``versus`` on ``course``, matched by episode
    (the same seed)."""
    g = episodes[episodes.course == course]
    p = g[g.policy == policy].set_index("episode").composite
    r = g[g.policy == versus].set_index("episode").composite
    both = p.index.intersection(r.index)
    return p[both].to_numpy(float), r[both].to_numpy(float)


def comparison(episodes: pd.DataFrame, seed: int) -> pd.DataFrame:
    """Per policy (not the navigator), every other policy it is ``versus`` (the navigator
    first) and course (procedural pooled, and overall, as :func:`summary`): the mean paired
    composite difference policy - versus and P(score_policy > score_versus), each with its
    interval."""
    if REFERENCE not in set(episodes.policy) or episodes.composite.isna().all():
        return pd.DataFrame()
    policies = list(dict.fromkeys(episodes.policy))
    courses = [c for c in dict.fromkeys(episodes.course) if _scored(episodes, c)]
    rows = []
    for policy in policies:
        if policy == REFERENCE:
            continue
        for versus in [REFERENCE, *(q for q in policies if q not in (policy, REFERENCE))]:
            for group, parts in strata(courses).items():
                pairs = [_paired_pool(episodes, policy, members, versus) for members in parts]
                result = stats.paired_comparison(
                    [p for p, _ in pairs], [r for _, r in pairs],
                    stats.rng_for(seed, policy, *_versus_key(versus), group, "paired"),
                )  # fmt: skip
                rows.append({"policy": policy, "versus": versus, "course": group} | result)
    return pd.DataFrame(rows)


def _versus_key(versus: str) -> tuple[str, ...]:
    """The interval's generator key part for ``versus`` (none for the navigator: its
    intervals stay what they were before other policies were compared)."""
    return () if versus == REFERENCE else (versus,)


def _paired_pool(
    episodes: pd.DataFrame, policy: str, courses: list[str], versus: str
) -> tuple[np.ndarray, np.ndarray]:
    pairs = [paired_scores(episodes, policy, c, versus) for c in courses]
    return np.concatenate([p for p, _ in pairs]), np.concatenate([r for _, r in pairs])


def _scored(episodes: pd.DataFrame, course: str) -> bool:
    return bool(episodes[episodes.course == course].composite.notna().any())


def scores(episodes: pd.DataFrame) -> dict[str, dict[str, dict[str, Any]]]:
    """``{policy: {course: {metric: mean}}}`` with the raw totals and outcomes (the old
    ``bench.json`` ``scores`` block; per-km and time figures over completed episodes)."""
    shown = [*METRICS, "distance_m", "source_energy_kwh", "bus_energy_kwh", "fuel_l"]
    out: dict[str, dict[str, dict[str, Any]]] = {}
    for (policy, course), g in episodes.groupby(["policy", "course"], sort=False):
        row: dict[str, Any] = {m: _nanmean(g[m]) for m in shown}
        row["success_rate"] = row["success"]
        row["outcomes"] = list(g.outcome)
        out.setdefault(policy, {})[course] = row
    return out


def _nanmean(values: pd.Series) -> float:
    v = values.to_numpy(float)
    return float(np.nanmean(v)) if np.isfinite(v).any() else math.nan


def aggregates(episodes: pd.DataFrame, seed: int) -> pd.DataFrame:
    """Per policy and course (procedural pooled, overall: every episode of the benchmark
    pooled, each stratum resampled within itself): rliable's median, IQM, mean and
    optimality gap of the composite with 95 % stratified bootstrap intervals."""
    rows = []
    for policy, g in episodes.groupby("policy", sort=False):
        for group, parts in strata(list(dict.fromkeys(g.course))).items():
            samples = [_pooled(g, members, "composite") for members in parts]
            rng = stats.rng_for(seed, policy, group, "aggregates")
            for name, est in stats.aggregate_intervals(samples, rng).items():
                rows.append({"policy": policy, "course": group, "estimator": name} | est)
    return pd.DataFrame(rows)


def profiles(episodes: pd.DataFrame, seed: int) -> pd.DataFrame:
    """Per policy, for ``overall`` (and ``procedural`` if any): the performance profile of
    the composite, the fraction of episodes scoring above tau for tau in [-1, 1], with its
    95 % stratified bootstrap band."""
    rows = []
    for policy, g in episodes.groupby("policy", sort=False):
        groups = strata(list(dict.fromkeys(g.course)))
        for group in [k for k in (OVERALL, PROCEDURAL) if k in groups]:
            samples = [_pooled(g, members, "composite") for members in groups[group]]
            if not any(np.isfinite(s).any() for s in samples):
                continue
            samples = [s[np.isfinite(s)] for s in samples]
            rng = stats.rng_for(seed, policy, group, "profile")
            frac, lo, hi = stats.performance_profile(samples, rng)
            curve = zip(stats.PROFILE_TAUS, frac, lo, hi, strict=True)
            rows += [{"policy": policy, "course": group, "tau": float(t), "fraction": float(f),
                      "ci_low": float(a), "ci_high": float(b)} for t, f, a, b in curve]  # fmt: skip
    return pd.DataFrame(rows)


def by_condition_set(episodes: pd.DataFrame, seed: int) -> pd.DataFrame:
    """For a suite's procedural cases, per policy (not the navigator) and condition set
    (``case_conditions``): the policy's success rate, its mean composite and the mean paired
    composite difference from the navigator, with intervals from a bootstrap over the set's
    episodes (one stratum)."""
    if "case_conditions" not in episodes or REFERENCE not in set(episodes.policy):
        return pd.DataFrame()
    rows = []
    labelled = episodes[episodes.case_conditions.fillna("") != ""]
    for label, part in labelled.groupby("case_conditions", sort=False):
        courses = [c for c in dict.fromkeys(part.course) if _scored(part, c)]
        for policy in dict.fromkeys(part.policy):
            if policy == REFERENCE or not courses:
                continue
            mine = part[part.policy == policy]
            pair = _paired_pool(part, policy, courses, REFERENCE)
            rng = stats.rng_for(seed, policy, label, "by-set")
            result = stats.paired_comparison([pair[0]], [pair[1]], rng)
            rows.append({"policy": policy, "conditions": label, "n": result["n"],
                         "success": float(mine.success.mean()),
                         "composite": float(np.nanmean(pair[0])) if pair[0].size else math.nan}
                        | {k: result[k] for k in ("delta", "delta_ci_low", "delta_ci_high",
                                                  "beats")})  # fmt: skip
    return pd.DataFrame(rows)


UNSOLVED_CONDITIONS = ("soil_strength", "friction_scale", "mass_kg", "start_soc",
                       "observation_noise")  # fmt: skip
UNSOLVED_COLUMNS = (
    "course", "episode", *UNSOLVED_CONDITIONS, "outcomes", "median_distance_m", "soil_there",
    "grade_there", "curvature_1_m_there", "median_end_soc",
)  # fmt: skip


def solved_by_any(episodes: pd.DataFrame) -> pd.Series:
    """Per episode row: whether some policy of the benchmark completes that episode (same
    course, same episode number)."""
    return episodes.groupby(["course", "episode"], sort=False).success.transform("max") > 0


def unsolved(episodes: pd.DataFrame) -> pd.DataFrame:
    """The episodes (course, episode) no policy of the benchmark completes, one row each: the
    drawn conditions, how the policies ended (``outcomes``: counts), the median distance they
    reached (m), the course there (soil, grade and curvature over 10 m,
    :func:`~skidsteer_env.bench.protocol.terrain_at`) and the median state of charge at the
    end. Empty with fewer than two policies (then "no policy" is the one policy's failures)."""
    from skidsteer_env.bench.protocol import terrain_at

    if episodes.policy.nunique() < 2:
        return pd.DataFrame(columns=list(UNSOLVED_COLUMNS))
    rows = []
    failed = episodes[~solved_by_any(episodes)]
    for (course, k), g in failed.groupby(["course", "episode"], sort=False):
        reached = float(g.distance_m.median())
        row = {"course": course, "episode": int(k)}
        row |= {c: _first(g[c]) for c in UNSOLVED_CONDITIONS if c in g}
        row["outcomes"] = ", ".join(f"{n} {o}" for o, n in g.outcome.value_counts().items())
        row["median_distance_m"] = reached
        row |= {f"{key}_there": v for key, v in terrain_at(course, reached).items()}
        row["median_end_soc"] = float(g.end_soc.median())
        rows.append(row)
    return pd.DataFrame(rows, columns=list(UNSOLVED_COLUMNS))


def _first(values: pd.Series) -> float:
    """The first recorded value of an episode's condition (the policies share it; a tracker
    records no observation noise of its own)."""
    known = values.dropna()
    return float(known.iloc[0]) if not known.empty else math.nan


def completion_where_solved(
    episodes: pd.DataFrame, unsolved: pd.DataFrame | None = None
) -> pd.DataFrame:
    """Per policy: of the episodes at least one policy of the benchmark completes
    (``solved``), how many it completes and the rate; with ``unsolved`` (:func:`unsolved` with
    the climb event, ``feasibility.with_climbs``) also of the episodes not shown infeasible
    (``feasible``: all but those whose climb event is NO-GO) and that rate. Empty with fewer
    than two policies."""
    if episodes.policy.nunique() < 2:
        return pd.DataFrame()
    solved = episodes[solved_by_any(episodes)]
    no_go = 0 if unsolved is None or unsolved.empty else int(unsolved.climb_go.eq(False).sum())
    rows = []
    for policy, g in solved.groupby("policy", sort=False):
        row = {"policy": policy, "solved": len(g), "completed": int(g.success.sum()),
               "rate": float(g.success.mean()) if len(g) else math.nan}  # fmt: skip
        if unsolved is not None:
            row["feasible"] = int((episodes.policy == policy).sum()) - no_go
            row["feasible_rate"] = (
                row["completed"] / row["feasible"] if row["feasible"] else math.nan
            )
        rows.append(row)
    return pd.DataFrame(rows)
