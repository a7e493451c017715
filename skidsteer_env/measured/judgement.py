"""Discover's judgement of refined candidates (:mod:`.discover`, steps 5 and 6): which can be
named, which are rejected by their holdout, and which the tests cannot tell apart (a confusion
set: close scores, Vuong's test, or predicted changes one reproduces of the other)."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from scipy.stats import chi2 as chi2_dist

from skidsteer_env.measured.candidates import Candidate
from skidsteer_env.measured.evidence import SIZE_CONFIDENCE, Centre
from skidsteer_env.measured.noise import effective_samples

NAME_EVIDENCE = 10.0  # BIC below "none" by more than this ("very strong", Kass-Raftery)


CONFUSION_MARGIN = 6.0  # scores within this of the best: "strong" evidence not reached


HOLDOUT_EVIDENCE = 6.0  # holdout gain (2 ln of the likelihood ratio) to confirm a name


# Vuong's test of two fits against each other over the segments: the better one stands apart
# only beyond this normal quantile (two-sided 5%, Vuong, Econometrica 57 (1989) 307)
VUONG_Z = 1.96


AT_BOUND = 1e-3  # a size within this of the end of its range (in units of it) is at its bound


VISIBLE_SIGMA = 1.0  # a named effect changes some channel by at least its noise (RMS)


def _predicted_change(c: Candidate, w: np.ndarray,
                      centre: Centre = np.asarray) -> np.ndarray | None:  # fmt: skip
    """The residual change the linearised candidate predicts at its fitted size, noise units,
    pose offsets profiled out (``centre``)."""
    if c.signature is None or c.u is None:
        return None
    change = centre((c.signature @ (c.u - c.u_null)) * w)
    return change if float(change @ change) > 0.0 else None


def alike(a: np.ndarray | None, b: np.ndarray | None, weights: np.ndarray | float) -> bool:
    """Whether a change ``b`` (noise units) is one that ``a``, at some size, reproduces: what is
    left of ``b`` outside ``a``'s direction is worth less than :data:`CONFUSION_MARGIN` in the
    deviance (a unit of chi2 at an entry worth ``weights`` there, :meth:`Evidence.weights`),
    while ``b`` itself is worth more (a candidate fitted to nearly nothing is no look-alike).
    A plain cosine would call two resistances collinear at 0.995 whatever the noise."""
    if a is None or b is None or a.shape != b.shape:
        return False
    aa = float((a * weights) @ a)
    if aa <= 0.0 or float((b * weights) @ b) < CONFUSION_MARGIN:
        return False
    rest = b - float((b * weights) @ a) / aa * a
    return float((rest * weights) @ rest) < CONFUSION_MARGIN


def at_bound(c: Candidate) -> list[str]:
    """The size parameters fitted to the end of their range away from the null: no interior
    optimum, so neither the Wald nor the likelihood-ratio asymptotics hold there (Self and
    Liang, JASA 82 (1987) 605), and the data ask for a size the effect's physical range does
    not allow (a drag of 20 m^2 standing in for a resistance whose form the holdout refuted,
    a wheel radius at -0.05 m)."""
    if c.u is None:
        return []
    out = []
    for p, u, u0, amount in zip(c.params, c.u, c.u_null, c.amounts, strict=True):
        if not amount:
            continue
        for end in (0.0, 1.0):
            if abs(u - end) < AT_BOUND and abs(u0 - end) >= AT_BOUND:
                out.append(p.key.split(".")[-1])
    return out


def vuong_z(a: Candidate, b: Candidate, units: Sequence[slice]) -> float:
    """Vuong's statistic of ``a`` against ``b`` (positive: ``a`` fits better): their score
    difference (deviance, the BIC's parameter charge, holdout gains) over the standard error of
    the deviance difference (Vuong, Econometrica 57 (1989) 307, eq. 5.6). The entries of a
    channel (a ``unit``) are autocorrelated: its variance is the long-run one, n^2 var(d) /
    n_eff(d), n_eff from the lag-1 autocorrelation of the differences d
    (:func:`.noise.effective_samples`); channels add as independent. Two fits that each miss
    the data (any library effect does, for a field vehicle) can differ by hundreds in the
    deviance through a slow stretch of one channel; the statistic says whether the
    difference holds over the data or rests on a few independent pieces of it. inf without
    the terms."""
    if a.terms is None or b.terms is None or a.terms.shape != b.terms.shape:
        return math.inf
    d = b.terms - a.terms
    var = 0.0
    for s in units:
        ds = d[s]
        if len(ds) >= 2:
            var += len(ds) ** 2 * float(np.var(ds)) / effective_samples(ds)
    total = b.score - a.score
    return total / math.sqrt(var) if var > 0.0 else math.copysign(math.inf, total)


@dataclass
class Judgement:
    """The outcome of :func:`judge`: the confusion set (best first; one member: named), the
    rejected candidates with the reason."""

    confusion_set: list[Candidate]
    rejected: dict[str, str]


def judge(cands: Sequence[Candidate], none_bic: float, w: np.ndarray,
          weights: np.ndarray | float, has_holdout: bool,
          centre: Centre = np.asarray, units: Sequence[slice] = ()) -> Judgement:  # fmt: skip
    """Statuses of the refined candidates and the confusion set (module docstring, steps 5 and
    6); ``w`` the noise factors, ``weights`` the deviance's worth of a unit of chi2 per entry
    (:meth:`Evidence.weights` of the model as it is), ``centre`` the pose offsets' profiling
    (:meth:`Evidence.centre`), ``units`` the channels of the candidates' deviance ``terms``
    (training, then holdout: :func:`vuong_z`)."""
    eligible, rejected = [], {}
    for c in (c for c in cands if c.refined):
        evidence = none_bic - c.bic
        threshold = float(chi2_dist.ppf(SIZE_CONFIDENCE, int(c.amounts.sum())))
        gain = c.holdout_gain or 0.0
        if evidence <= NAME_EVIDENCE:
            c.status, c.reason = "weak", f"BIC only {evidence:.3g} below none"
        elif c.visible < VISIBLE_SIGMA:
            c.status = "weak"
            c.reason = (f"its change is below the noise in every channel (at most "
                        f"{c.visible:.2g} sigma RMS)")  # fmt: skip
        elif c.wald <= threshold:
            c.status = "weak"
            c.reason = f"size not significantly nonzero (Wald {c.wald:.3g} <= {threshold:.3g})"
        elif has_holdout and gain <= HOLDOUT_EVIDENCE and c.holdout_sees:
            c.status = "rejected"
            c.reason = (
                f"fits the training tests (BIC {evidence:.3g} below none) but makes the "
                f"holdout worse (gain {gain:.3g})" if gain < 0.0 else
                f"the holdout does not confirm it (gain {gain:.3g} <= {HOLDOUT_EVIDENCE:g})"
            )  # fmt: skip
            rejected[c.effect] = c.reason
        elif at_bound(c):
            c.status = "weak"
            c.reason = (f"{', '.join(at_bound(c))} at the end of its range: the data ask for "
                        "more of it than the effect can be, a misfit of another kind")  # fmt: skip
        else:
            eligible.append(c)
    eligible.sort(key=lambda c: c.score)
    if not eligible:
        return Judgement([], rejected)
    best = eligible[0]
    a = _predicted_change(best, w, centre)
    group = [best]
    for c in eligible[1:]:
        close = c.score - best.score < CONFUSION_MARGIN or vuong_z(best, c, units) < VUONG_Z
        separated = has_holdout and (best.holdout_gain or 0.0) - (c.holdout_gain or 0.0) >= (
            CONFUSION_MARGIN
        )
        if close or (alike(a, _predicted_change(c, w, centre), weights) and not separated):
            group.append(c)
        else:
            c.status, c.reason = "weak", f"score {c.score - best.score:.3g} behind {best.effect}"
    status = "named" if len(group) == 1 else "confused"
    for c in group:
        c.status, c.reason = status, ""
    return Judgement(group, rejected)
