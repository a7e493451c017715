"""The benchmark's statistics: bootstrap confidence intervals, interquartile means, the
composite score and the probability of improvement over the navigator.

* Intervals: 95 % percentile bootstrap (``scipy.stats.bootstrap``, 5000 resamples, vectorised),
  stratified by course: each course's episodes are resampled among themselves (the strata are
  separate samples, which scipy resamples independently). The resampled things are episode
  indices, so paired quantities (a policy and the navigator on the same seed) stay paired.
  rliable (Agarwal et al. 2021) computes the same estimators, but its bootstrap needs ``arch``
  < 8, and arch 7 does not import under pandas 3 (which the project's pandas >= 2 installs);
  so the estimators are rliable's, the resampling scipy's.
* IQM: the interquartile mean, ``scipy.stats.trim_mean(x, 0.25)`` over the episodes (pooled
  over courses for "overall"), as rliable's ``aggregate_iqm``.
* Composite score of an episode on course c (:func:`composite`): ``1 - (0.4 t / t_nav + 0.3 x /
  x_nav + 0.3 e / e_nav)`` with t the time (s; no less than the speed targets' own time over the
  stretch: as the reward's progress, driving faster than the target earns nothing), x the
  cross-track RMS (m), e the source energy per km (kWh/km), each over the navigator's median on
  course c over the same seeds (x_nav at least 1 cm, so a perfectly straight track does not
  divide by ~0). The navigator scores near 0 (not 0 by construction: the normalisers are
  medians, the score a mean of ratios); 0.1
  is 10 % less weighted cost. A failed episode scores -1, as does any worse (the floor: twice
  the navigator's weighted cost counts as failing).
* Probability of improvement (:func:`prob_improvement`): P(score_policy > score_nav) + P(=) / 2
  over every pair of a policy episode and a navigator episode on the course (rliable's
  Mann-Whitney definition), averaged over courses for "overall"; interval by the paired,
  stratified bootstrap above.
* The paired difference: mean over seeds of score_policy - score_nav on the same seed, with its
  interval; a policy beats the navigator on a course when that interval excludes zero above.
"""

from __future__ import annotations

import math
import zlib
from collections.abc import Callable, Sequence

import numpy as np
from scipy import stats as sps

CONFIDENCE = 0.95
RESAMPLES = 5000
WEIGHTS = {"time": 0.4, "cross_track": 0.3, "energy": 0.3}
FAIL_SCORE = -1.0
CROSS_TRACK_FLOOR_M = 0.01

Statistic = Callable[..., np.ndarray]  # (*index arrays (..., n_c)) -> (...)


def iqm(x: np.ndarray, axis: int = -1) -> np.ndarray:
    """Interquartile mean: the mean of the middle 50 % (25 % trimmed off each end)."""
    return sps.trim_mean(x, 0.25, axis=axis)


def rng_for(seed: int, *key: str) -> np.random.Generator:
    """A generator for one estimate, from the benchmark seed and the estimate's name (so each
    interval is the same whatever else is computed, in whatever order)."""
    return np.random.default_rng([int(seed), *(zlib.crc32(k.encode()) for k in key)])


def stratified_interval(
    statistic: Statistic, sizes: Sequence[int], rng: np.random.Generator
) -> tuple[float, float]:
    """95 % percentile interval of ``statistic`` over a bootstrap resampling, per stratum, of
    the indices ``range(n)`` of each stratum's ``n`` (``sizes``). NaN when a stratum has fewer
    than two members, as when every resample gives the same value (it returns that value)."""
    if not sizes or min(sizes) < 2:
        return math.nan, math.nan
    data = tuple(np.arange(n) for n in sizes)

    def stat(*idx: np.ndarray, axis: int = -1) -> np.ndarray:  # scipy passes axis=-1
        return statistic(*idx)

    res = sps.bootstrap(data, stat, n_resamples=RESAMPLES, vectorized=True, axis=-1,
                        confidence_level=CONFIDENCE, method="percentile", rng=rng)  # fmt: skip
    lo, hi = res.confidence_interval
    return float(lo), float(hi)


def mean_interval(
    samples: Sequence[np.ndarray], rng: np.random.Generator, aggregate: str = "mean"
) -> dict[str, float]:
    """Point estimate and interval of the mean over strata of each stratum's mean (``"mean"``:
    every stratum weighs the same), or of the IQM of the pooled values (``"iqm"``); NaN values
    (e.g. per-km figures of failed episodes) are left out first."""
    values = [np.asarray(v, dtype=float) for v in samples]
    values = [v[np.isfinite(v)] for v in values]
    values = [v for v in values if v.size]
    if not values:
        return {"value": math.nan, "ci_low": math.nan, "ci_high": math.nan, "n": 0}
    stat = _mean_of_means(values) if aggregate == "mean" else _pooled_iqm(values)
    full = tuple(np.arange(v.size) for v in values)
    lo, hi = stratified_interval(stat, [v.size for v in values], rng)
    return {"value": float(stat(*full)), "ci_low": lo, "ci_high": hi,
            "n": int(sum(v.size for v in values))}  # fmt: skip


def _mean_of_means(values: list[np.ndarray]) -> Statistic:
    def stat(*idx: np.ndarray) -> np.ndarray:
        return np.mean([v[i].mean(axis=-1) for v, i in zip(values, idx, strict=True)], axis=0)

    return stat


def _pooled_iqm(values: list[np.ndarray]) -> Statistic:
    def stat(*idx: np.ndarray) -> np.ndarray:
        return iqm(np.concatenate([v[i] for v, i in zip(values, idx, strict=True)], axis=-1))

    return stat


def composite(
    time_s: np.ndarray, cross_m: np.ndarray, energy: np.ndarray, success: np.ndarray,
    ref: dict[str, float],
) -> np.ndarray:  # fmt: skip
    """Composite scores (see the module docstring) against the reference medians ``ref``
    (``time_s``, ``cross_track_rms_m``, ``source_energy_kwh_per_km`` of the navigator)."""
    cost = (
        WEIGHTS["time"] * np.asarray(time_s) / ref["time_s"]
        + WEIGHTS["cross_track"]
        * np.asarray(cross_m)
        / max(ref["cross_track_rms_m"], CROSS_TRACK_FLOOR_M)
        + WEIGHTS["energy"] * np.asarray(energy) / ref["source_energy_kwh_per_km"]
    )
    score = np.maximum(1.0 - cost, FAIL_SCORE)
    return np.where(np.asarray(success) > 0.5, np.nan_to_num(score, nan=FAIL_SCORE), FAIL_SCORE)


def prob_improvement_point(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """P(X > Y) + P(X = Y) / 2 over all pairs along the last axis (batched)."""
    gt = (x[..., :, None] > y[..., None, :]).mean(axis=(-2, -1))
    eq = (x[..., :, None] == y[..., None, :]).mean(axis=(-2, -1))
    return gt + 0.5 * eq


def paired_comparison(
    policy: Sequence[np.ndarray], reference: Sequence[np.ndarray], rng: np.random.Generator
) -> dict[str, float]:
    """For paired scores per stratum (a policy's and the reference's on the same seeds): the
    mean paired difference (mean over strata) and the probability of improvement (mean over
    strata), each with its stratified bootstrap interval."""
    pairs = [
        (np.asarray(p, float), np.asarray(r, float)) for p, r in zip(policy, reference, strict=True)
    ]
    sizes = [p.size for p, _ in pairs]

    def delta(*idx: np.ndarray) -> np.ndarray:
        return np.mean(
            [(p[i] - r[i]).mean(axis=-1) for (p, r), i in zip(pairs, idx, strict=True)], axis=0
        )

    def prob(*idx: np.ndarray) -> np.ndarray:
        return np.mean([prob_improvement_point(p[i], r[i]) for (p, r), i in zip(pairs, idx,
                                                                                  strict=True)],
                       axis=0)  # fmt: skip

    full = tuple(np.arange(n) for n in sizes)
    d_lo, d_hi = stratified_interval(delta, sizes, rng)
    p_lo, p_hi = stratified_interval(prob, sizes, rng)
    return {
        "delta": float(delta(*full)), "delta_ci_low": d_lo, "delta_ci_high": d_hi,
        "p_improvement": float(prob(*full)), "p_ci_low": p_lo, "p_ci_high": p_hi,
        "beats": bool(d_lo > 0.0), "n": int(sum(sizes)),
    }  # fmt: skip


# ------------------------------------------------------------ rliable's aggregate estimates
# Agarwal, Schwarzer, Castro, Courville, Bellemare (2021), "Deep reinforcement learning at the
# edge of the statistical precipice", NeurIPS: median, IQM, mean and optimality gap of the
# pooled scores with stratified bootstrap intervals, and performance profiles (the fraction of
# episodes scoring above tau, as a function of tau). The estimators are theirs; the code ours.
OPTIMALITY_THRESHOLD = 0.0  # gamma: the navigator's typical episode
PROFILE_TAUS = np.linspace(-1.0, 1.0, 401)


def optimality_gap(x: np.ndarray, axis: int = -1) -> np.ndarray:
    """gamma - mean(min(x, gamma)): how far the scores fall short of gamma (0, the
    navigator's typical episode) on average; a failed episode (-1) adds 1 / n. Lower is
    better; 0 when no episode scores below gamma."""
    return OPTIMALITY_THRESHOLD - np.mean(np.minimum(x, OPTIMALITY_THRESHOLD), axis=axis)


AGGREGATES: dict[str, Callable[..., np.ndarray]] = {
    "median": lambda x, axis=-1: np.median(x, axis=axis),
    "iqm": iqm,
    "mean": lambda x, axis=-1: np.mean(x, axis=axis),
    "optimality_gap": optimality_gap,
}


def aggregate_intervals(
    samples: Sequence[np.ndarray], rng: np.random.Generator
) -> dict[str, dict[str, float]]:
    """Each of :data:`AGGREGATES` over the pooled ``samples`` (one array per stratum; NaN left
    out) with its 95 % stratified bootstrap interval: ``{name: {value, ci_low, ci_high}}``."""
    values = [v[np.isfinite(v)] for v in (np.asarray(s, dtype=float) for s in samples)]
    values = [v for v in values if v.size]
    if not values:
        return {k: {"value": math.nan, "ci_low": math.nan, "ci_high": math.nan}
                for k in AGGREGATES}  # fmt: skip
    pooled = np.concatenate(values)
    resampled = _resampled(values, rng)
    out = {}
    for name, estimator in AGGREGATES.items():
        boot = estimator(resampled, axis=-1)
        lo, hi = np.quantile(boot, [(1 - CONFIDENCE) / 2, (1 + CONFIDENCE) / 2])
        out[name] = {"value": float(estimator(pooled)), "ci_low": float(lo),
                     "ci_high": float(hi)}  # fmt: skip
    return out


def performance_profile(
    samples: Sequence[np.ndarray], rng: np.random.Generator, taus: np.ndarray = PROFILE_TAUS
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The fraction of pooled scores above each tau, with its 95 % stratified bootstrap band:
    ``(fraction, low, high)``, each shaped like ``taus``."""
    values = [v for v in (np.asarray(s, dtype=float) for s in samples) if v.size]
    pooled = np.concatenate(values)
    resampled = _resampled(values, rng)  # (R, n)
    fraction = (pooled[:, None] > taus[None, :]).mean(axis=0)
    boot = np.concatenate([(resampled[:, :, None] > part[None, None, :]).mean(axis=1)
                           for part in np.array_split(taus, max(1, taus.size // 50))],
                          axis=1)  # (R, T), in blocks of taus to bound the memory  # fmt: skip
    lo, hi = np.quantile(boot, [(1 - CONFIDENCE) / 2, (1 + CONFIDENCE) / 2], axis=0)
    return fraction, lo, hi


def _resampled(values: list[np.ndarray], rng: np.random.Generator) -> np.ndarray:
    """(RESAMPLES, n) pooled scores, each row every stratum resampled with replacement within
    itself (sizes kept)."""
    return np.concatenate(
        [v[rng.integers(0, v.size, size=(RESAMPLES, v.size))] for v in values], axis=1
    )
