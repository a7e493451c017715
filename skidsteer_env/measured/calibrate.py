"""Calibrate: fit named model parameters to one or more measured tests.

Bounded nonlinear least squares (scipy.optimize.least_squares, trust-region reflective) over
the parameters mapped to [0, 1] between their bounds. The residual vector holds, for every test,
every compared channel's samples of model minus measurement over the channel's scale (times the
square root of its weight; :mod:`.compare`) and every target's z-score; time series and targets
are fitted together. The Jacobian is taken by forward differences (a step of 1% of each
parameter's range), its columns evaluated in parallel processes, each replaying the tests with
its own simulator.

Uncertainty, from the Jacobian J at the solution: covariance s^2 (J^T J)^-1 with
s^2 = RSS / (n - p), inflated by n / n_eff, where n_eff counts the independent samples of the
residuals' lag-1 autocorrelation (:func:`.noise.effective_samples`: model error is not white,
and the n samples of a smooth residual are worth far fewer); standard errors and correlations
from it (a pseudo-inverse where J^T J is singular: parameters the tests cannot tell apart show
correlations near +-1 and large standard errors).

That covariance is honest only if the model can represent the data; three checks say whether
it can, and widen the interval when it cannot:

* **structure**: per test and channel, a Wald-Wolfowitz runs test on the signs of the fitted
  residual (:func:`.noise.runs_z`); a channel whose chi2 is beyond chance above its noise floor
  (:mod:`.compare`) *and* whose runs z is below -:data:`RUNS_Z` keeps structure: the fit left a
  systematic error, not noise;
* **consistency** (two or more tests): each test is fitted alone from the joint solution; per
  parameter, Cochran's Q = sum((x_i - x_w)^2 / s_i^2) about the inverse-variance mean x_w is
  chi-square with k - 1 degrees of freedom for tests that agree (Cochran, Biometrics 10 (1954)
  101); p below :data:`CONSISTENT_P` is a disagreement;
* **interval**: the estimate +- 1.96 standard errors, the standard error multiplied by the
  scale factor S = sqrt(Q / (k - 1)) where S > 1 (the Birge ratio, as the Particle Data Group
  scales an average of inconsistent measurements: PDG, Review of Particle Physics,
  Introduction, Sec. 5.2.2), and at least spanning every test's own 95% interval.

When structure or disagreement is found the report says plainly that the model cannot
represent the data: the fitted value then compensates for what the model lacks (a shifted
centre of gravity fitted as a mass) and its interval is no measurement of the parameter.
"""

from __future__ import annotations

import math
import time as clock
from collections.abc import Iterable, Mapping, Sequence
from concurrent.futures import ProcessPoolExecutor, ThreadPoolExecutor
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from scipy.optimize import least_squares

from skidsteer_env.config import VehicleConfig, load_vehicle, with_overrides
from skidsteer_env.errors import ConfigError
from skidsteer_env.measured.compare import Comparison, compare, residual, target_stat
from skidsteer_env.measured.noise import effective_samples, runs_z
from skidsteer_env.measured.replay import replay, vehicle_for
from skidsteer_env.measured.spec import MeasuredTest

DIFF_STEP = 0.01  # of each parameter's range
# A channel's noise is taken as at least this share of its spread: the 9 significant digits of
# a CSV and the replay's interpolation between substeps resolve no finer, and no sensor does.
NOISE_RESOLUTION = 1e-3
RUNS_Z = 3.0  # runs-test z below -RUNS_Z: a residual that keeps structure
CONSISTENT_P = 0.01  # Cochran's Q p-value below which the tests disagree
Z95 = 1.959964  # two-sided 95% normal quantile
PER_TEST_EVALUATIONS = 12  # budget of each test's own fit (from the joint solution)
CONFOUNDED = 0.95  # |correlation| from which two fitted parameters are reported as confounded
FAILED = 1e3  # residual of a sample whose model value is not finite


@dataclass(frozen=True)
class Parameter:
    """A model parameter to fit: a dotted vehicle key and its bounds, fitted in units u in
    [0, 1] from ``lo`` to ``hi``, linearly or (``log``) geometrically (for a stiffness or a time
    constant over decades); ``lo`` may exceed ``hi`` (u = 0 is then the upper value)."""

    key: str
    lo: float
    hi: float
    log: bool = False

    def value(self, u: float) -> float:
        u = float(u)
        if self.log:
            return self.lo * (self.hi / self.lo) ** u
        return self.lo + (self.hi - self.lo) * u

    def unit(self, x: float) -> float:
        if self.log:
            return math.log(float(x) / self.lo) / math.log(self.hi / self.lo)
        return (float(x) - self.lo) / (self.hi - self.lo)

    def slope(self, u: float) -> float:
        """d value / d u at ``u``."""
        if self.log:
            return self.value(u) * math.log(self.hi / self.lo)
        return self.hi - self.lo

    @property
    def bounds(self) -> tuple[float, float]:
        return (min(self.lo, self.hi), max(self.lo, self.hi))


def _lookup(data: Any, key: str) -> Any:
    if key.startswith("layout."):  # wheelbase, track: read from the roadarms
        from skidsteer_env.config.layout import layout_value

        return layout_value(data, key.split(".", 1)[1])
    node = data
    for part in key.split("."):
        if not isinstance(node, dict) or part not in node:
            return None
        node = node[part]
    return node


def _field_bounds(key: str) -> tuple[float, float] | None:
    """Bounds an effect parameter declares (``effects.<id>.<param>``)."""
    parts = key.split(".")
    if len(parts) != 3 or parts[0] != "effects":
        return None
    from skidsteer_env.effects import library

    cls = library().get(parts[1])
    field_info = cls.Params.model_fields.get(parts[2]) if cls is not None else None
    if field_info is None:
        return None
    lo = hi = None
    for m in field_info.metadata:
        lo = getattr(m, "ge", lo)
        hi = getattr(m, "le", hi)
    return (float(lo), float(hi)) if lo is not None and hi is not None else None


def parse_parameters(text: str | Sequence[str], vehicle: VehicleConfig) -> list[Parameter]:
    """``KEY[=LO:HI],KEY...`` (or a list of such items) as parameters of ``vehicle``; a key that
    does not exist, is not a number, or has no bounds (given or declared) is refused."""
    items = text.split(",") if isinstance(text, str) else list(text)
    params = []
    for item in (i.strip() for i in items):
        if not item:
            continue
        key, _, bounds = item.partition("=")
        key = key.strip()
        if bounds:
            try:
                lo, hi = (float(b) for b in bounds.split(":"))
            except ValueError:
                raise ConfigError("--params", key, f"bounds {bounds!r}", "LO:HI") from None
        else:
            declared = _field_bounds(key)
            if declared is None:
                raise ConfigError("--params", key, "has no bounds", "KEY=LO:HI")
            lo, hi = declared
        if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi):
            raise ConfigError("--params", key, f"bounds {lo}:{hi}", "finite LO < HI")
        p = Parameter(key, lo, hi)
        probe = with_overrides(vehicle, {key: p.value(0.5)}, source="--params")
        if not isinstance(_lookup(probe.model_dump(), key), (int, float)):
            raise ConfigError("--params", key, "is not a number of the vehicle", "a number key")
        params.append(p)
    if not params:
        raise ConfigError("--params", "", "no parameter given", "KEY[=LO:HI],...")
    if len({p.key for p in params}) != len(params):
        raise ConfigError("--params", "", "a parameter is given twice", "each key once")
    return params


def start_values(params: list[Parameter], vehicle: VehicleConfig) -> np.ndarray:
    """Each parameter's present value in the vehicle (or, for an effect not yet on, its
    default), clipped into its bounds, in [0, 1] units."""
    data = vehicle.model_dump()
    u = []
    for p in params:
        value = _lookup(data, p.key)
        if value is None:
            parts = p.key.split(".")
            from skidsteer_env.effects import library

            value = library()[parts[1]].Params.model_fields[parts[2]].default
        u.append(min(max(p.unit(value), 0.0), 1.0))
    return np.array(u)


def base_vehicle(
    test: MeasuredTest,
    vehicle: str | VehicleConfig | None,
    overrides: Mapping[str, Any] | Iterable[str] | None,
) -> VehicleConfig:
    """The vehicle to calibrate: ``vehicle`` (default the test's) with the user's overrides; a
    test's own overrides are its conditions and are applied per test on top."""
    cfg = (
        vehicle
        if isinstance(vehicle, VehicleConfig)
        else load_vehicle(vehicle if vehicle is not None else test.vehicle_ref())
    )
    return with_overrides(cfg, overrides) if overrides else cfg


@dataclass
class Layout:
    """What a test's residual vector holds: its compared channels, their scales (the residual
    unit) and noise (for likelihoods: at least the quantisation noise of its resolution), and how
    many samples each has."""

    channels: list[str]
    scales: dict[str, float]
    weights: dict[str, float]
    noise: dict[str, float]
    samples: dict[str, int]
    targets: int

    def noise_factors(self) -> np.ndarray:
        """Per residual entry, channel scale over channel noise (targets: 1, already in sigma)."""
        parts = [
            np.full(self.samples[c], self.scales[c] / max(self.noise[c],
                    NOISE_RESOLUTION * self.scales[c]) / math.sqrt(self.weights[c]))
            for c in self.channels
        ]  # fmt: skip
        return np.concatenate(parts + [np.ones(self.targets)])


def layout_of(test: MeasuredTest, vehicle: VehicleConfig) -> tuple[Layout, Any]:
    """The residual layout of a test and its comparison with ``vehicle``."""
    c = compare(test, replay(test, vehicle), iso=False)
    layout = Layout(
        list(c.channels),
        {n: m.scale for n, m in c.channels.items()},
        {n: m.weight for n, m in c.channels.items()},
        {n: max(m.noise, m.resolution / math.sqrt(12.0)) for n, m in c.channels.items()},
        {n: m.samples for n, m in c.channels.items()},
        len(test.spec.targets),
    )
    return layout, c


def test_residuals(test: MeasuredTest, vehicle: VehicleConfig, layout: Layout) -> np.ndarray:
    """The residual vector of one test for ``vehicle`` (module docstring)."""
    rep = replay(test, vehicle)
    parts = []
    n = len(rep.time)
    for name in layout.channels:
        meas = test.columns[name][:n]
        ok = np.isfinite(meas)
        r = residual(name, rep.signals[name][ok], meas[ok]) / layout.scales[name]
        parts.append(np.where(np.isfinite(r), r, FAILED) * math.sqrt(layout.weights[name]))
    for target in test.spec.targets:
        z = (target_stat(rep.time, rep.signals[target.channel], target) - target.value) / (
            target.sigma
        )
        parts.append(np.array([z if math.isfinite(z) else FAILED]))
    return np.concatenate(parts) if parts else np.zeros(0)


def _evaluate(task: tuple) -> np.ndarray:
    """Worker: the residuals of one test for one vehicle (a picklable task)."""
    test, vehicle, layout = task
    return test_residuals(test, vehicle, layout)


class ResidualModel:
    """The residual vectors of a set of tests for vehicle changes, evaluated in parallel.

    Built from the vehicle as given (``base``): its comparisons fix each test's layout (the
    channels, their scales and noise) and are kept as ``baseline``.
    """

    def __init__(self, tests: Sequence[MeasuredTest], base: VehicleConfig,
                 pool: ProcessPoolExecutor | None) -> None:  # fmt: skip
        self.tests, self.base, self.pool = list(tests), base, pool
        first = [layout_of(t, vehicle_for(t, base)) for t in self.tests]
        self.layouts = [f[0] for f in first]
        self.baseline = [f[1] for f in first]
        self.evaluations = len(self.tests)
        self.noise_factors = np.concatenate([lay.noise_factors() for lay in self.layouts])

    def residuals(self, changes: list[Mapping[str, Any]]) -> list[np.ndarray]:
        """One concatenated residual vector per set of vehicle ``changes``."""
        tasks = [
            (t, vehicle_for(t, self.base, c), lay)
            for c in changes
            for t, lay in zip(self.tests, self.layouts, strict=True)
        ]
        self.evaluations += len(changes)
        if self.pool is not None:
            results = list(self.pool.map(_evaluate, tasks))
        else:
            results = [_evaluate(t) for t in tasks]
        k = len(self.tests)
        return [np.concatenate(results[i * k : (i + 1) * k]) for i in range(len(changes))]

    def gaps(self, changes: Mapping[str, Any]) -> list[float]:
        """Each test's gap for one set of vehicle changes (a full comparison)."""
        return [c.gap for c in self.comparisons(changes)]

    def comparisons(self, changes: Mapping[str, Any]) -> list[Comparison]:
        """Each test's full comparison for one set of vehicle changes."""
        return [compare(t, replay(t, vehicle_for(t, self.base, changes)), iso=False)
                for t in self.tests]  # fmt: skip

    def subset(self, i: int) -> ResidualModel:
        """The model of test ``i`` alone (its layout and baseline kept, the pool shared)."""
        sub = object.__new__(ResidualModel)
        sub.tests, sub.base, sub.pool = [self.tests[i]], self.base, self.pool
        sub.layouts, sub.baseline = [self.layouts[i]], [self.baseline[i]]
        sub.evaluations = 0
        sub.noise_factors = self.layouts[i].noise_factors()
        return sub

    def chi_square(self, res: np.ndarray) -> float:
        """Sum of squared residuals in units of each channel's noise (targets in sigma)."""
        return float(np.sum((res * self.noise_factors) ** 2))

    def effective_samples(self, res: np.ndarray) -> float:
        return _effective(res, self.layouts, self.tests)


@dataclass
class Fit:
    """A least-squares fit of parameters: their units, values, residuals and Jacobian."""

    params: list[Parameter]
    u: np.ndarray
    residual: np.ndarray
    jac: np.ndarray
    cost: float

    @property
    def values(self) -> dict[str, float]:
        return {p.key: p.value(v) for p, v in zip(self.params, self.u, strict=True)}


def changes_of(params: list[Parameter], u: np.ndarray) -> dict[str, float]:
    return {p.key: p.value(v) for p, v in zip(params, u, strict=True)}


def fit(model: ResidualModel, params: list[Parameter], u0: np.ndarray, max_evaluations: int = 60,
        xtol: float = 1e-8, in_noise_units: bool = False) -> Fit:  # fmt: skip
    """Bounded least squares of ``params`` (units in [0, 1]) from ``u0`` (module docstring);
    ``in_noise_units`` minimises the chi2 (residuals over each channel's noise) instead of the
    residuals over each channel's scale. The Fit's residual is in scale units either way."""
    cache: dict[bytes, np.ndarray] = {}
    w = model.noise_factors if in_noise_units else 1.0

    def fun(u):
        key = np.asarray(u).tobytes()
        if key not in cache:
            cache[key] = model.residuals([changes_of(params, np.asarray(u))])[0] * w
        return cache[key]

    def jac(u):
        u = np.asarray(u, dtype=float)
        f0 = fun(u)
        points, steps = [], []
        for j in range(len(u)):
            h = DIFF_STEP if u[j] + DIFF_STEP <= 1.0 else -DIFF_STEP  # stay inside the bounds
            point = u.copy()
            point[j] += h
            points.append(point)
            steps.append(h)
        results = model.residuals([changes_of(params, pt) for pt in points])
        results = [r * w for r in results]
        for pt, r in zip(points, results, strict=True):
            cache[pt.tobytes()] = r
        return np.column_stack([(r - f0) / h for r, h in zip(results, steps, strict=True)])

    result = least_squares(
        fun, np.clip(u0, 0.0, 1.0), jac=jac, bounds=(0.0, 1.0), method="trf", x_scale=1.0,
        max_nfev=max_evaluations, xtol=xtol,
    )  # fmt: skip
    return Fit(params, result.x, result.fun / w, result.jac, float(result.cost))


@dataclass
class Calibration:
    """The fit: values, uncertainty, and each test's gap before and after."""

    parameters: dict[str, float]
    stderr: dict[str, float]
    correlation: dict[str, dict[str, float]]
    gap: dict[str, dict[str, float]]
    vehicle: VehicleConfig
    bounds: dict[str, tuple[float, float]]
    evaluations: int = 0
    runtime_s: float = 0.0
    cost: float = 0.0
    n_residuals: int = 0
    n_effective: float = 0.0
    at_bound: list[str] = field(default_factory=list)
    interval: dict[str, tuple[float, float]] = field(default_factory=dict)  # 95%
    chi2: dict[str, dict[str, float]] = field(default_factory=dict)  # per test: before, after
    per_test: dict[str, dict[str, dict[str, float]]] = field(default_factory=dict)
    consistency: dict[str, dict[str, float]] = field(default_factory=dict)
    structure: dict[str, list[dict[str, float]]] = field(default_factory=dict)

    @property
    def represents_data(self) -> bool:
        """No fitted residual keeps structure and the tests agree (module docstring)."""
        agree = all(c["p"] >= CONSISTENT_P for c in self.consistency.values())
        return agree and not any(self.structure.values())

    @property
    def verdict(self) -> str:
        """What the interval means, in a sentence or two."""
        if self.represents_data:
            return (
                "the model represents the data: residuals without structure"
                + (", the tests agree" if self.consistency else "")
                + "; the intervals are statistical"
            )
        why = [
            f"{t} leaves structure in {', '.join(c['channel'] for c in chans[:4])}"
            for t, chans in self.structure.items()
            if chans
        ]
        why += [
            f"the tests disagree on {k} (Cochran p = {c['p']:.2g})"
            for k, c in self.consistency.items()
            if c["p"] < CONSISTENT_P
        ]
        return (
            "THE MODEL CANNOT REPRESENT THE DATA: "
            + "; ".join(why)
            + ". The fitted values compensate for what the model lacks; the widened intervals "
            "are no measurement of the parameters. Add the missing effect (skidsteer discover)."
        )

    @property
    def confounded(self) -> list[list[str]]:
        """Pairs of parameters these tests cannot tell apart (|correlation| >= 0.95)."""
        keys = list(self.parameters)
        return [
            [a, b]
            for i, a in enumerate(keys)
            for b in keys[i + 1 :]
            if abs(self.correlation[a][b]) >= CONFOUNDED
        ]

    def to_dict(self) -> dict[str, Any]:
        return {
            "confounded": self.confounded,
            "parameters": self.parameters,
            "stderr": self.stderr,
            "correlation": self.correlation,
            "gap": self.gap,
            "bounds": {k: list(v) for k, v in self.bounds.items()},
            "at_bound": self.at_bound,
            "interval_95": {k: list(v) for k, v in self.interval.items()},
            "represents_data": self.represents_data,
            "verdict": self.verdict,
            "chi2": self.chi2,
            "per_test": self.per_test,
            "consistency": self.consistency,
            "structure": self.structure,
            "evaluations": self.evaluations,
            "residuals": self.n_residuals,
            "effective_samples": self.n_effective,
            "runtime_s": self.runtime_s,
        }


def calibrate(
    tests: Sequence[MeasuredTest],
    params: list[Parameter],
    vehicle: str | VehicleConfig | None = None,
    overrides: Mapping[str, Any] | Iterable[str] | None = None,
    jobs: int = 2,
    max_evaluations: int = 60,
) -> Calibration:
    """Fit ``params`` to ``tests`` (module docstring); the first test's vehicle unless
    ``vehicle`` is given, with ``overrides``."""
    started = clock.perf_counter()
    _check_not_set_by_tests(tests, params)
    base = base_vehicle(tests[0], vehicle, overrides)
    u0 = start_values(params, base)
    pool = ProcessPoolExecutor(max_workers=jobs) if jobs > 1 else None  # each its own PyBullet
    try:
        model = ResidualModel(tests, base, pool)
        result = fit(model, params, u0, max_evaluations)
        after = model.comparisons(result.values)
        per_test = _per_test_fits(model, params, result) if len(tests) > 1 else []
    finally:
        if pool is not None:
            pool.shutdown()
    stderr, corr, n_eff = _uncertainty(params, result, model)
    values = result.values
    consistency = _consistency(params, per_test, tests)
    names = [t.name for t in tests]
    return Calibration(
        parameters=values,
        stderr=stderr,
        correlation=corr,
        gap={
            n: {"before": b.gap, "after": a.gap}
            for n, b, a in zip(names, model.baseline, after, strict=True)
        },  # fmt: skip
        vehicle=with_overrides(base, values, source="calibrate"),
        bounds={p.key: p.bounds for p in params},
        evaluations=model.evaluations + sum(f[1] for f in per_test),
        runtime_s=clock.perf_counter() - started,
        cost=result.cost,
        n_residuals=int(len(result.residual)),
        n_effective=n_eff,
        at_bound=[
            p.key for p, v in zip(params, result.u, strict=True) if v <= 1e-6 or v >= 1 - 1e-6
        ],  # fmt: skip
        interval=_intervals(params, values, stderr, consistency, per_test),
        chi2={
            n: {"before": b.chi2, "after": a.chi2, "floor": a.chi2_floor}
            for n, b, a in zip(names, model.baseline, after, strict=True)
        },  # fmt: skip
        per_test={
            p.key: {
                n: {"value": f[0][0][p.key], "stderr": f[0][1][p.key]}
                for n, f in zip(names, per_test, strict=True)
            }
            for p in params
        }
        if per_test
        else {},  # fmt: skip
        consistency=consistency,
        structure=_structure(model, result.residual, after),
    )


def trust_lines(cal: Calibration) -> list[str]:
    """Markdown of the checks behind the verdict: each test alone, their agreement, and the
    channels whose residual keeps structure."""
    lines = []
    if cal.per_test:
        lines += ["", "| parameter | test alone | value | stderr |", "|---|---|---|---|"]
        for k, rows in cal.per_test.items():
            for name, r in rows.items():
                lines.append(f"| {k} | {name} | {r['value']:.6g} | {r['stderr']:.3g} |")
        for k, c in cal.consistency.items():
            lines.append(
                f"\n{k}: Cochran Q {c['q']:.3g} on {c['dof']} dof, p = {c['p']:.2g}; "
                f"scale factor {c['scale']:.3g}"
            )
    lines += ["", "| test | chi2 before | chi2 after | floor |", "|---|---|---|---|"]
    for name, x in cal.chi2.items():
        lines.append(f"| {name} | {x['before']:.4g} | {x['after']:.4g} | {x['floor']:.3g} |")
    for name, chans in cal.structure.items():
        if chans:
            worst = ", ".join(f"{c['channel']} (runs z {c['runs_z']:.1f})" for c in chans[:6])
            lines += ["", f"Residuals of {name} keep structure: {worst}"]
    return lines


def _per_test_fits(model: ResidualModel, params: list[Parameter], joint: Fit):
    """Per test: ((values, stderr), evaluations) of its own fit from the joint solution (the
    tests' fits side by side, each feeding the process pool its replays)."""

    def one(i: int):
        sub = model.subset(i)
        f = fit(sub, params, joint.u, PER_TEST_EVALUATIONS)
        stderr, _, _ = _uncertainty(params, f, sub)
        return (f.values, stderr), sub.evaluations

    if model.pool is None:  # replays in this process: one at a time
        return [one(i) for i in range(len(model.tests))]
    with ThreadPoolExecutor(max_workers=len(model.tests)) as threads:
        return list(threads.map(one, range(len(model.tests))))


def _consistency(params: list[Parameter], per_test, tests) -> dict[str, dict[str, float]]:
    """Cochran's Q of each parameter's per-test values (module docstring)."""
    from scipy.stats import chi2

    out: dict[str, dict[str, float]] = {}
    if len(per_test) < 2:
        return out
    for p in params:
        x = np.array([f[0][0][p.key] for f in per_test])
        s = np.array([max(f[0][1][p.key], 1e-12 * (1.0 + abs(v))) for f, v in
                      zip(per_test, x, strict=True)])  # fmt: skip
        w = 1.0 / s**2
        mean = float(np.sum(w * x) / np.sum(w))
        q = float(np.sum(w * (x - mean) ** 2))
        dof = len(x) - 1
        out[p.key] = {
            "q": q,
            "dof": dof,
            "p": float(chi2.sf(q, dof)),
            "scale": math.sqrt(max(q / dof, 1.0)),
            "weighted_mean": mean,
        }
    return out


def _intervals(params, values, stderr, consistency, per_test) -> dict[str, tuple[float, float]]:
    """95% intervals: +- 1.96 standard errors times the tests' scale factor, spanning every
    test's own interval, within the bounds (module docstring)."""
    out = {}
    for p in params:
        half = Z95 * stderr[p.key] * consistency.get(p.key, {}).get("scale", 1.0)
        lo, hi = values[p.key] - half, values[p.key] + half
        for (vals, errs), _ in per_test:
            lo = min(lo, vals[p.key] - Z95 * errs[p.key])
            hi = max(hi, vals[p.key] + Z95 * errs[p.key])
        b0, b1 = p.bounds
        out[p.key] = (max(lo, b0), min(hi, b1))
    return out


def _structure(model: ResidualModel, res: np.ndarray, after) -> dict[str, list[dict[str, float]]]:
    """Per test, the channels whose fitted residual keeps structure (module docstring), worst
    (most negative runs z) first."""
    out: dict[str, list[dict[str, float]]] = {}
    k = 0
    for test, layout, comp in zip(model.tests, model.layouts, after, strict=True):
        flagged = []
        for name in layout.channels:
            m = layout.samples[name]
            z = runs_z(res[k : k + m])
            k += m
            metrics = comp.channels.get(name)
            if metrics is not None and metrics.significant and z < -RUNS_Z:
                flagged.append({"channel": name, "runs_z": z, "chi2": metrics.chi2})
        k += layout.targets
        out[test.name] = sorted(flagged, key=lambda c: c["runs_z"])
    return out


def _check_not_set_by_tests(tests: Sequence[MeasuredTest], params: list[Parameter]) -> None:
    """Refuse a parameter a test's own ``overrides`` set (or a section holding it): the test's
    conditions are applied on top of every trial value, so the fit could not move it."""
    for test in tests:
        for key in test.spec.overrides or {}:
            for p in params:
                if p.key == key or p.key.startswith(key + ".") or key.startswith(p.key + "."):
                    raise ConfigError(
                        str(test.folder / "test.yaml"), f"overrides.{key}",
                        f"sets {p.key}, the parameter being calibrated: the fit could not move it",
                        "calibrate a parameter the tests do not set, or drop it from overrides",
                    )  # fmt: skip


def _uncertainty(params: list[Parameter], result: Fit, model: ResidualModel):
    """Standard errors and correlations in parameter units (module docstring); a parameter the
    residuals do not change at all (a zero column of the Jacobian) is not determined: inf."""
    jac, res = result.jac, result.residual
    n, p = jac.shape
    n_eff = model.effective_samples(res)
    s2 = float(np.dot(res, res)) / max(n - p, 1)
    cov_u = np.linalg.pinv(jac.T @ jac) * s2 * (n / max(n_eff, 1.0))
    scale = np.array([q.slope(v) for q, v in zip(params, result.u, strict=True)])
    cov = cov_u * np.outer(scale, scale)
    sd = np.sqrt(np.maximum(np.diag(cov), 0.0))
    sd[~np.any(jac != 0.0, axis=0)] = math.inf
    stderr = {q.key: float(s) for q, s in zip(params, sd, strict=True)}
    corr = {}
    for i, a in enumerate(params):
        corr[a.key] = {}
        for j, b in enumerate(params):
            denom = sd[i] * sd[j]
            corr[a.key][b.key] = float(cov[i, j] / denom) if denom > 0 else float(i == j)
    return stderr, corr, n_eff


def _effective(res: np.ndarray, layouts, tests) -> float:
    """Independent samples of the residual vector: per channel (its own autocorrelation),
    plus one per target."""
    total, k = 0.0, 0
    for test, layout in zip(tests, layouts, strict=True):
        n_test = len(test.time)
        for name in layout.channels:
            m = int(np.isfinite(test.columns[name][:n_test]).sum())
            total += effective_samples(res[k : k + m])
            k += m
        total += len(test.spec.targets)
        k += len(test.spec.targets)
    return total
