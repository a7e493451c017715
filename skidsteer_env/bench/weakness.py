"""Where the navigator is weak: the composite gain of a policy over the navigator, by condition.

Two levels, both paired (a policy's episode against the navigator's on the same seed):

* episodes: the gain is the episode's composite difference (``analysis.add_composite``), binned
  by the conditions drawn for it (soil strength, chassis mass, hard-ground friction, start state
  of charge) and by features of the driven stretch (its max curvature and max grade, its
  soft-soil fraction); intervals by bootstrap over the bin's episodes;
* segments (every ``segment_m`` of path): a local composite with the same weights, normalised
  per course and segment by the navigator's median there (energy: source energy per km, fuel
  and battery chemical energy as in the episode's composite, the normaliser at least
  0.1 kWh/km), failing in the segment scoring -1; the gain is policy - navigator on the same
  seed and segment, binned by the segment's max curvature, max grade, soft-soil fraction and
  state of charge at its entry (fixed edges, :data:`SEGMENT_BINS`); intervals by a cluster
  bootstrap over episodes (a segment's neighbours are not independent of it).
"""

from __future__ import annotations

import math

import numpy as np
import pandas as pd

from skidsteer_env.bench import stats
from skidsteer_env.bench.analysis import ENERGY_FLOOR_KWH_PER_KM
from skidsteer_env.bench.protocol import REFERENCE

EPISODE_CONDITIONS = {
    "soil_strength": "soil strength factor", "mass_kg": "chassis mass, kg",
    "friction_scale": "hard-ground friction factor", "start_soc": "start state of charge",
    "course_max_curvature_1_m": "course max curvature, 1/m",
    "course_max_grade": "course max grade", "course_soft_fraction": "course soft-soil fraction",
}  # fmt: skip
SEGMENT_CONDITIONS = {
    "max_curvature_1_m": "segment max curvature, 1/m", "max_grade": "segment max grade",
    "soft_fraction": "segment soft-soil fraction",
    "entry_soc": "state of charge at the segment's entry",
}  # fmt: skip
SEGMENT_BINS = {  # condition: (edges, labels)
    "max_curvature_1_m": ((0.0, 0.01, 0.05, math.inf),
                          ("straight (R > 100 m)", "curve (R 20-100 m)", "tight (R < 20 m)")),
    "max_grade": ((0.0, 0.03, 0.08, math.inf), ("flat (< 3 %)", "grade 3-8 %", "steep (> 8 %)")),
    "soft_fraction": ((0.0, 0.5, 1.01), ("hard ground", "soft soil")),
    "entry_soc": ((0.0, 0.4, 0.6, 1.01), ("SOC < 0.4", "SOC 0.4-0.6", "SOC > 0.6")),
}  # fmt: skip


def episode_gains(episodes: pd.DataFrame) -> pd.DataFrame:
    """Per episode of every policy but the navigator: its conditions and ``gain`` (composite
    minus the navigator's on the same course and seed)."""
    nav = episodes[episodes.policy == REFERENCE].set_index(["course", "episode"]).composite
    others = episodes[episodes.policy != REFERENCE].copy()
    same_seed = pd.MultiIndex.from_frame(others[["course", "episode"]])
    others["gain"] = others.composite.to_numpy(float) - nav.reindex(same_seed).to_numpy(float)
    return others[others.gain.notna()]


def _bins(values: pd.Series) -> pd.Series:
    """Low / mid / high terciles of a condition (fewer when values repeat), labelled with their
    ranges; a condition that never varies gives one bin."""
    v = values.astype(float)
    if v.nunique() <= 1:
        return pd.Series([f"all ({v.iloc[0]:.4g})"] * len(v), index=v.index)
    if v.nunique() <= 3:
        return v.map(lambda x: f"{x:.4g}")
    cut = pd.qcut(v, 3, duplicates="drop")
    return cut.map(lambda iv: f"[{iv.left:.4g}, {iv.right:.4g}]").astype(str)


def episode_table(episodes: pd.DataFrame, seed: int) -> pd.DataFrame:
    """Per policy, episode condition and bin: n, mean gain and its 95 % interval."""
    gains = episode_gains(episodes)
    rows = []
    for policy, g in gains.groupby("policy", sort=False):
        for cond in EPISODE_CONDITIONS:
            if cond not in g or g[cond].isna().all():
                continue
            labels = _bins(g[cond])
            for label, part in g.groupby(labels, sort=True):
                est = stats.mean_interval(
                    [part.gain.to_numpy(float)], stats.rng_for(seed, policy, cond, str(label))
                )
                rows.append({"policy": policy, "level": "episode", "condition": cond,
                             "bin": label, "x": float(part[cond].mean()), "n": est["n"],
                             "gain": est["value"], "ci_low": est["ci_low"],
                             "ci_high": est["ci_high"]})  # fmt: skip
    return pd.DataFrame(rows)


def segment_gains(segments: pd.DataFrame, segment_m: float) -> pd.DataFrame:
    """Per segment of every policy but the navigator: its conditions and ``gain`` (local
    composite minus the navigator's on the same seed and segment)."""
    if segments.empty or REFERENCE not in set(segments.policy):
        return pd.DataFrame()
    seg = segments.copy()
    seg["energy_kwh_per_km"] = seg.source_energy_kwh / (segment_m / 1000.0)
    key = ["course", "segment"]
    ok = seg[(seg.policy == REFERENCE) & (seg.failed < 0.5)]
    ref = ok.groupby(key)[["time_s", "cross_track_rms_m", "energy_kwh_per_km"]].median()
    ref = ref.rename(columns=lambda c: c + "_ref")
    seg = seg.join(ref, on=key)
    seg["score"] = _local_score(seg)
    nav = seg[seg.policy == REFERENCE].set_index(["course", "episode", "segment"]).score
    out = seg[seg.policy != REFERENCE].copy()
    idx = pd.MultiIndex.from_frame(out[["course", "episode", "segment"]])
    out["gain"] = out.score.to_numpy() - nav.reindex(idx).to_numpy()
    return out[out.gain.notna()]


def _local_score(seg: pd.DataFrame) -> np.ndarray:
    w = stats.WEIGHTS
    cost = (w["time"] * seg.time_s / seg.time_s_ref
            + w["cross_track"] * seg.cross_track_rms_m
            / np.maximum(seg.cross_track_rms_m_ref, stats.CROSS_TRACK_FLOOR_M)
            + w["energy"] * seg.energy_kwh_per_km
            / np.maximum(seg.energy_kwh_per_km_ref, ENERGY_FLOOR_KWH_PER_KM))  # fmt: skip
    score = np.maximum(1.0 - cost.to_numpy(float), stats.FAIL_SCORE)
    return np.where(seg.failed.to_numpy() > 0.5, stats.FAIL_SCORE, score)


def segment_table(gains: pd.DataFrame, seed: int) -> pd.DataFrame:
    """Per policy, segment condition and bin: segments, mean gain and a 95 % interval from a
    bootstrap over whole episodes (clusters)."""
    rows = []
    if gains.empty:
        return pd.DataFrame(rows)
    for policy, g in gains.groupby("policy", sort=False):
        for cond, (edges, labels) in SEGMENT_BINS.items():
            binned = pd.cut(g[cond], list(edges), labels=list(labels), right=False)
            for label in labels:
                part = g[binned == label]
                if part.empty:
                    continue
                est = _cluster_mean(part, stats.rng_for(seed, policy, cond, label))
                rows.append({"policy": policy, "level": "segment", "condition": cond,
                             "bin": label, "x": float(part[cond].mean())} | est)  # fmt: skip
    return pd.DataFrame(rows)


def _cluster_mean(part: pd.DataFrame, rng: np.random.Generator) -> dict[str, float]:
    """Mean gain over the segments and its interval, resampling episodes (course, episode)."""
    grouped = part.groupby(["course", "episode"]).gain
    sums, counts = grouped.sum().to_numpy(float), grouped.count().to_numpy(float)

    def ratio(idx: np.ndarray) -> np.ndarray:
        return sums[idx].sum(axis=-1) / counts[idx].sum(axis=-1)

    lo, hi = stats.stratified_interval(ratio, [len(sums)], rng)
    return {"n": int(counts.sum()), "gain": float(sums.sum() / counts.sum()), "ci_low": lo,
            "ci_high": hi}  # fmt: skip


def weakness(
    episodes: pd.DataFrame, segments: pd.DataFrame, segment_m: float, seed: int
) -> tuple[pd.DataFrame, pd.DataFrame]:
    """The weakness table (episode and segment levels) and the per-segment gains."""
    if REFERENCE not in set(episodes.policy) or episodes.composite.isna().all():
        return pd.DataFrame(), pd.DataFrame()
    gains = segment_gains(segments, segment_m)
    table = pd.concat([episode_table(episodes, seed), segment_table(gains, seed)],
                      ignore_index=True)  # fmt: skip
    return table, gains


def condition_words(level: str, condition: str) -> str:
    """A condition in words with its unit ("chassis mass, kg"), for labels and headlines."""
    table = EPISODE_CONDITIONS if level == "episode" else SEGMENT_CONDITIONS
    return table.get(condition, condition)
