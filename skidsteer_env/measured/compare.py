"""Compare a measured test with the model's replay of it: where, how much and how they differ.

Per measured channel (samples where the measurement has a value): bias (mean of model minus
measurement), RMSE, normalised RMSE (RMSE over the channel's scale), Pearson correlation, the
measurement's noise floor (:mod:`.noise`) and, where the optional ``objective-rating-metrics``
package is installed, the ISO/TS 18571 rating (corridor, phase, magnitude and slope scores in
[0, 1], on both curves resampled to at most 400 even steps; the standard is meant for
transients such as crash pulses, so read it for maneuvers of a few seconds).

Every channel has a **resolution** q: the smallest change its sensor resolves (test.yaml
``resolution``, else :data:`DEFAULT_RESOLUTION` by the channel's unit: the class of an
automotive GNSS/INS as the OxTS RT3000 v3 datasheet gives it, roll and pitch 0.03 deg, heading
0.1 deg, velocity 0.05 km/h, RTK position 0.01-0.02 m; a motor inverter's torque and speed
estimates; a BMS's current, voltage and 0.1% SOC). A likelihood (calibrate, discover) counts at
least the quantisation noise q / sqrt(12) as a channel's noise: a channel that moves less than
its sensor can see (roll in a straight run) carries no information, and its numerical chatter
must not outweigh the channels that do.

The channel scale is the standard deviation of the measured channel, but at least its noise
floor, its resolution and 1e-9 of its magnitude (a channel that hardly moves is not divided by
~0). The overall **gap** is the weighted root mean square of the channels' normalised RMSE
(weights from the test's ``weights``, default 1); the **noise floor** is the same mean of the
channels' noise over their scale, so a model that is right up to measurement noise has a gap
at the noise floor. Yaw is compared as an angle (the residual wrapped to +-180 deg).

The **headline** is a likelihood figure: per channel the residual over the channel's noise
sigma (the estimated noise, at least the quantisation noise q / sqrt(12) of its resolution),
its reduced chi-square ``chi2 = mean((r / sigma)^2)`` (1 for a model right up to white
measurement noise), and their mean weighted by the information each channel carries, the
Shannon information of a Gaussian channel per sample, ``0.5 log2(1 + s^2 / sigma^2)`` bits for
a measured signal of variance ``s^2 + sigma^2`` (Shannon, Bell Syst. Tech. J. 27 (1948) 623,
Sec. 25), times the test's weight: a channel that moves no more than its noise (y in a straight
run) carries ~0 bits and cannot dominate, one that moves far above it (a motor torque, the
distance run) carries many. Its **floor** is the same mean of ``(noise / sigma)^2``: 1 where the
noise estimate is above the quantisation floor. With it, each channel's **effective samples**
(the residual's lag-1 autocorrelation, :func:`.noise.effective_samples`) and an excess that is
**significant** when its chi2 exceeds its floor by more than 3 standard errors of a chi-square
of that many degrees of freedom, ``3 sqrt(2 / n_eff)`` (a residual that keeps structure has few
independent samples, so chance stays plausible for longer).

Targets (summary statistics of a channel over a window) give z-scores, (model - value) / sigma;
a test with targets only has its gap as their root mean square and a noise floor of 1.

The **worst windows** are the three disjoint windows (a tenth of the test, 0.5-5 s) with the
largest weighted mean squared normalised residual. The **signatures** are, per channel, the
correlations of its residual with the model's speed, acceleration, yaw rate, wheel torque,
wheel load and slip (the wheel's own for a per-wheel channel, else the mean over the wheels):
the fingerprints by which missing effects differ (a rolling resistance follows the load, a drag
the speed squared, a hub friction the spin).
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from skidsteer_env.measured.noise import effective_samples, noise_sigma
from skidsteer_env.measured.replay import Replay
from skidsteer_env.measured.spec import MeasuredTest, Target
from skidsteer_env.wheels import WHEELS

ANGLES = ("yaw_deg",)  # compared as wrapped angles
# sensor resolution by the channel's unit suffix (module docstring); most specific first
DEFAULT_RESOLUTION: tuple[tuple[str, float], ...] = (
    ("yaw_deg", 0.1), ("_deg", 0.03), ("_rate_rad_s", 1e-3), ("_rad_s", 0.01),
    ("_angle_rad", 1e-3), ("_m_s2", 0.01), ("_m_s", 0.014), ("_deflection_m", 1e-4),
    ("_sinkage_m", 1e-3), ("_m", 0.02), ("_nm", 1.0), ("_n", 10.0), ("_a", 0.1), ("_v", 0.1),
    ("soc", 1e-3), ("_kw", 0.01), ("_w", 10.0), ("_c", 0.1), ("_slip", 1e-3),
    ("_slip_lat", 1e-3), ("_kg_s", 1e-5), ("_l", 1e-3),
)  # fmt: skip
# attitude quaternion components: 0.03 deg of attitude moves one by about half that in rad
QUATERNION_RESOLUTION = 0.5 * 0.03 * math.pi / 180.0
ISO_POINTS = 400
SIGNIFICANT = 3.0  # standard errors of a channel's chi2 beyond its floor that are not chance
REGRESSORS = ("speed", "acceleration", "yaw_rate", "wheel_torque", "wheel_load", "slip")


@dataclass
class ChannelMetrics:
    """How one channel of the model differs from its measurement (units of the channel)."""

    name: str
    samples: int
    bias: float
    rmse: float
    nrmse: float
    correlation: float | None
    scale: float
    noise: float
    weight: float
    iso_18571: float | None = None
    resolution: float = 0.0
    sigma: float = 0.0  # the likelihood's noise (module docstring), channel unit
    chi2: float = 0.0  # reduced chi-square of the residual over sigma
    information: float = 0.0  # bits per sample the channel carries (module docstring)
    effective_samples: float = 0.0
    significant: bool = False  # chi2 above its floor beyond chance

    @property
    def floor(self) -> float:
        """The chi2 of a model right up to the measurement's noise."""
        return (self.noise / self.sigma) ** 2 if self.sigma > 0.0 else 1.0


@dataclass
class Comparison:
    """The comparison of one test (module docstring)."""

    test: str
    gap: float
    noise_floor: float
    channels: dict[str, ChannelMetrics]
    chi2: float = math.nan  # the headline (module docstring)
    chi2_floor: float = math.nan
    targets: list[dict[str, Any]] = field(default_factory=list)
    target_gap: float | None = None
    windows: list[dict[str, Any]] = field(default_factory=list)
    signatures: dict[str, dict[str, float | None]] = field(default_factory=dict)
    unknown_columns: list[str] = field(default_factory=list)
    residuals: dict[str, np.ndarray] = field(default_factory=dict)  # normalised, on ``time``
    time: np.ndarray = field(default_factory=lambda: np.zeros(0))

    def to_dict(self) -> dict[str, Any]:
        return {
            "test": self.test,
            "chi2": self.chi2,
            "chi2_floor": self.chi2_floor,
            "gap": self.gap,
            "noise_floor": self.noise_floor,
            "target_gap": self.target_gap,
            "channels": {n: vars(m) | {"floor": m.floor} for n, m in self.worst_first()},
            "targets": self.targets,
            "windows": self.windows,
            "signatures": self.signatures,
            "unknown_columns": self.unknown_columns,
        }

    def worst_first(self) -> list[tuple[str, ChannelMetrics]]:
        """The channels by their share of the headline's excess over its floor, largest first
        (then by chi2)."""
        return sorted(self.channels.items(), key=lambda kv: (-_excess(kv[1]), -kv[1].chi2))


def _excess(m: ChannelMetrics) -> float:
    return m.weight * m.information * max(m.chi2 - m.floor, 0.0)


def information_bits(measured: np.ndarray, sigma: float) -> float:
    """Shannon information per sample of a channel measured with noise ``sigma`` (module
    docstring): 0.5 log2(1 + signal variance / sigma^2), the signal variance being the
    measured variance less sigma^2."""
    v = measured[np.isfinite(measured)]
    if len(v) < 2 or sigma <= 0.0:
        return 0.0
    signal = max(float(np.var(v)) - sigma * sigma, 0.0)
    return 0.5 * math.log2(1.0 + signal / (sigma * sigma))


def residual(name: str, model: np.ndarray, measured: np.ndarray) -> np.ndarray:
    """Model minus measurement (angles wrapped to +-180 deg)."""
    r = model - measured
    if name in ANGLES:
        r = (r + 180.0) % 360.0 - 180.0
    return r


def resolution(name: str, given: dict[str, float] | None = None) -> float:
    """The sensor resolution of channel ``name`` (its unit; 0 for a unit the table lacks)."""
    if given and name in given:
        return float(given[name])
    if name.startswith("quat_"):
        return QUATERNION_RESOLUTION
    return next((q for suffix, q in DEFAULT_RESOLUTION if name.endswith(suffix)), 0.0)


def channel_scale(measured: np.ndarray, noise: float, q: float = 0.0) -> float:
    """The channel's scale: the measured standard deviation, at least its noise, its resolution
    ``q`` and 1e-9 of its magnitude (module docstring)."""
    v = measured[np.isfinite(measured)]
    if not len(v):
        return 1.0
    return max(float(np.std(v)), noise, q, 1e-9 * (1.0 + float(np.max(np.abs(v)))))


def compared_channels(test: MeasuredTest, model: dict[str, np.ndarray]) -> list[str]:
    """The measured channels the model records, with at least 2 valid samples."""
    return [c for c in test.channels() if c in model and np.isfinite(test.columns[c]).sum() >= 2]


def target_stat(t: np.ndarray, values: np.ndarray, target: Target) -> float:
    """``target.stat`` of ``values`` over its window (samples in the window)."""
    t0, t1 = target.window
    sel = (t >= t0 - 1e-9) & (t <= t1 + 1e-9) & np.isfinite(values)
    v = values[sel]
    if not len(v):
        return math.nan
    return {
        "mean": lambda: float(np.mean(v)),
        "mean_abs": lambda: float(np.mean(np.abs(v))),
        "max_abs": lambda: float(np.max(np.abs(v))),
        "min": lambda: float(np.min(v)),
        "max": lambda: float(np.max(v)),
        "change": lambda: float(v[-1] - v[0]),
        "final": lambda: float(v[-1]),
    }[target.stat]()


def compare(test: MeasuredTest, rep: Replay, iso: bool = True) -> Comparison:
    """Compare ``test`` with its replay ``rep`` (module docstring)."""
    model, t = rep.signals, rep.time
    weights = test.spec.weights
    metrics: dict[str, ChannelMetrics] = {}
    normalised: dict[str, np.ndarray] = {}
    for name in compared_channels(test, model):
        meas = test.columns[name][: len(t)]
        ok = np.isfinite(meas)
        r = residual(name, model[name], meas)
        q = resolution(name, test.spec.resolution)
        noise = noise_sigma(t, meas)
        scale = channel_scale(meas, noise, q)
        rr = r[ok]
        corr = _correlation(model[name][ok], meas[ok])
        sigma = max(noise, q / math.sqrt(12.0), 1e-12 * scale)
        n_eff = effective_samples(rr)
        chi2 = float(np.mean((rr / sigma) ** 2))
        floor = (noise / sigma) ** 2
        metrics[name] = ChannelMetrics(
            name,
            int(ok.sum()),
            float(rr.mean()),
            float(np.sqrt(np.mean(rr * rr))),
            float(np.sqrt(np.mean(rr * rr)) / scale),
            corr,
            scale,
            noise,
            float(weights.get(name, 1.0)),
            resolution=q,
            sigma=sigma,
            chi2=chi2,
            information=information_bits(meas, sigma),
            effective_samples=n_eff,
            significant=bool(chi2 - floor > SIGNIFICANT * math.sqrt(2.0 / n_eff)),
        )
        normalised[name] = np.where(ok, r / scale, np.nan)
    if iso and metrics:
        _iso_ratings(metrics, test, model, t)
    gap, floor = _gap(metrics)
    chi2, chi2_floor = _headline(metrics)
    targets, target_gap = _targets(test, rep)
    if not metrics:
        gap, floor = (target_gap if target_gap is not None else math.nan), 1.0
        chi2 = target_gap**2 if target_gap is not None else math.nan
        chi2_floor = 1.0
    return Comparison(
        test=test.name,
        gap=gap,
        noise_floor=floor,
        channels=metrics,
        chi2=chi2,
        chi2_floor=chi2_floor,
        targets=targets,
        target_gap=target_gap,
        windows=_worst_windows(t, normalised, metrics),
        signatures={n: _signature(n, normalised[n], model) for n in metrics},
        unknown_columns=rep.unknown,
        residuals=normalised,
        time=t,
    )


def _correlation(a: np.ndarray, b: np.ndarray) -> float | None:
    """Pearson correlation, None where either side is (numerically) constant."""
    if len(a) < 3:
        return None
    sa, sb = np.std(a), np.std(b)
    if sa <= 1e-12 * (1.0 + np.max(np.abs(a))) or sb <= 1e-12 * (1.0 + np.max(np.abs(b))):
        return None
    with np.errstate(invalid="ignore", divide="ignore"):
        r = float(np.corrcoef(a, b)[0, 1])
    return r if math.isfinite(r) else None


def _gap(metrics: dict[str, ChannelMetrics]) -> tuple[float, float]:
    """(gap, noise floor): weighted RMS of the normalised RMSE and of noise over scale."""
    w = np.array([m.weight for m in metrics.values()])
    if not len(w) or w.sum() <= 0.0:
        return math.nan, math.nan
    nrmse = np.array([m.nrmse for m in metrics.values()])
    noise = np.array([m.noise / m.scale for m in metrics.values()])
    return (
        float(np.sqrt(np.sum(w * nrmse**2) / w.sum())),
        float(np.sqrt(np.sum(w * noise**2) / w.sum())),
    )


def _headline(metrics: dict[str, ChannelMetrics]) -> tuple[float, float]:
    """(chi2, its floor): the channels' reduced chi-squares and floors, weighted by their
    information times their weight (module docstring); NaN when no channel carries any."""
    w = np.array([m.weight * m.information for m in metrics.values()])
    if not len(w) or w.sum() <= 0.0:
        return math.nan, math.nan
    chi2 = np.array([m.chi2 for m in metrics.values()])
    floor = np.array([m.floor for m in metrics.values()])
    return float(np.sum(w * chi2) / w.sum()), float(np.sum(w * floor) / w.sum())


def _targets(test: MeasuredTest, rep: Replay) -> tuple[list[dict[str, Any]], float | None]:
    rows = []
    for target in test.spec.targets:
        model = target_stat(rep.time, rep.signals[target.channel], target)
        z = (model - target.value) / target.sigma
        rows.append(
            {
                "channel": target.channel,
                "stat": target.stat,
                "window": list(target.window),
                "measured": target.value,
                "sigma": target.sigma,
                "model": model,
                "z": z,
            }
        )
    if not rows:
        return rows, None
    return rows, float(np.sqrt(np.mean([r["z"] ** 2 for r in rows])))


def _worst_windows(t: np.ndarray, normalised: dict[str, np.ndarray], metrics) -> list[dict]:
    """The three disjoint windows with the largest weighted mean squared normalised residual."""
    if not normalised or len(t) < 2:
        return []
    duration = float(t[-1] - t[0])
    width = min(max(duration / 10.0, 0.5), 5.0, duration)
    starts = np.arange(t[0], t[-1] - width + 1e-9, width / 4.0)
    scored = []
    for s in starts:
        sel = (t >= s) & (t <= s + width)
        per = {}
        for name, r in normalised.items():
            v = r[sel]
            v = v[np.isfinite(v)]
            if len(v):
                per[name] = metrics[name].weight * float(np.mean(v * v))
        if per:
            total = sum(per.values()) / sum(m.weight for m in metrics.values())
            worst = max(per, key=per.get)
            scored.append((total, float(s), worst))
    out: list[dict] = []
    for total, s, worst in sorted(scored, reverse=True):
        if all(abs(s - w["start_s"]) >= width for w in out):
            out.append(
                {
                    "start_s": s,
                    "end_s": s + width,
                    "score": math.sqrt(total),
                    "worst_channel": worst,
                }
            )
        if len(out) == 3:
            break
    return out


_WHEEL = re.compile(r"_(LF|LM|LR|RF|RM|RR)_")


def _regressors(name: str, model: dict[str, np.ndarray]) -> dict[str, np.ndarray | None]:
    """The model's quantities a residual is correlated with (module docstring)."""
    m = _WHEEL.search(f"_{name}_")
    wheels = [m.group(1)] if m else list(WHEELS.names)

    def wheel_mean(pattern: str, absolute: bool = False) -> np.ndarray | None:
        cols = [model.get(pattern.format(w)) for w in wheels]
        if any(c is None for c in cols):
            return None
        stack = np.abs(np.array(cols)) if absolute else np.array(cols)
        return stack.mean(axis=0)

    return {
        "speed": model.get("vx_m_s"),
        "acceleration": model.get("ax_m_s2"),
        "yaw_rate": model.get("yaw_rate_rad_s"),
        "wheel_torque": wheel_mean("wheel_{}_torque_nm", absolute=True),
        "wheel_load": wheel_mean("wheel_{}_fz_n"),
        "slip": wheel_mean("wheel_{}_slip", absolute=True),
    }


def _signature(name: str, r: np.ndarray, model: dict[str, np.ndarray]) -> dict[str, float | None]:
    ok = np.isfinite(r)
    out: dict[str, float | None] = {}
    for key, x in _regressors(name, model).items():
        out[key] = None if x is None else _correlation(r[ok], x[ok])
    return out


def _iso_ratings(metrics: dict[str, ChannelMetrics], test: MeasuredTest, model, t) -> None:
    """ISO/TS 18571 overall ratings (module docstring), if its package is installed."""
    try:
        from objective_rating_metrics.rating import ISO18571
    except ImportError:
        return
    grid = np.linspace(t[0], t[-1], min(ISO_POINTS, len(t)))
    dt = float(grid[1] - grid[0]) if len(grid) > 1 else 1.0
    for name, m in metrics.items():
        meas = test.columns[name][: len(t)]
        ok = np.isfinite(meas)
        ref = np.interp(grid, t[ok], meas[ok])
        cmp = np.interp(grid, t, model[name])
        if np.ptp(ref) == 0.0 or len(grid) < 10:
            continue
        try:
            rating = ISO18571(np.column_stack([grid, ref]), np.column_stack([grid, cmp]), dt=dt)
            m.iso_18571 = float(rating.overall_rating())
        except (ValueError, ZeroDivisionError, FloatingPointError):
            m.iso_18571 = None
