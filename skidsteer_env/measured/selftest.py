"""Discover's self-test: measured tests made by the model with one hidden effect (or none),
then named by ``discover`` without being told.

Each trial draws an effect of the library (or none) and a size uniformly within its range (in
its fitted units, so a log-sized effect spans its decades), runs the training and holdout
maneuvers with it at the physics rate, and degrades the recordings as a field test would:
Gaussian noise of a drawn share of each channel's spread, an odd sample rate with jitter,
dropouts, and a drawn subset of the channels (the commands kept whole). Then ``discover`` runs
on the training tests (the holdout given too), and its answer is scored: the right name (or
``none``), or the hidden effect in a confusion set of at most :data:`MAX_CONFUSION`, and how much
of the holdout gap above the noise floor the added effect removed. Each trial is reported as it
ends (hidden and fitted sizes), under a progress bar (tqdm) that shows the stage of the running
trial.
"""

from __future__ import annotations

import math
import time as clock
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from skidsteer_env.config import SimConfig
from skidsteer_env.measured.candidates import candidates_of
from skidsteer_env.measured.discover import discover
from skidsteer_env.measured.separate import CHANNELS
from skidsteer_env.measured.spec import load_test
from skidsteer_env.measured.synthetic import degrade

Maneuver = tuple[str, str | None, dict[str, Any]]
TRAIN: tuple[Maneuver, ...] = (
    ("skid-turn", None, {"duration": 3.0}),
    ("accel", "sandy-loam", {"speed": 8.0, "throttle": 0.4, "duration": 20.0}),
)
HOLDOUT: tuple[Maneuver, ...] = (("brake", "sandy-loam", {"speed": 10.0, "brake": 0.15}),)
MAX_CONFUSION = 3  # a confusion set larger than this does not count as an answer


def make_test(folder: Path, maneuver: Maneuver, hidden: dict[str, float], seed: int,
              noise: float, rate_hz: float, dropout: float, jitter: float,
              channels: Sequence[str] | None, time_step: float | None = None) -> Path:  # fmt: skip
    """A measured test of ``maneuver`` run with the ``hidden`` vehicle changes (recorded at
    every physics step of ``time_step``, default the simulator's), degraded; its test.yaml names
    the plain vehicle (the hidden changes are what discover must find)."""
    from skidsteer_env.scenarios import ScenarioOptions, run_scenario, write_result

    name, terrain, params = maneuver
    dt = time_step if time_step is not None else SimConfig().time_step
    opts = ScenarioOptions(overrides=hidden or None, terrain=terrain,
                           sim=SimConfig(time_step=dt, log_rate=1.0 / dt),
                           params=dict(params))  # fmt: skip
    truth = folder.with_name(folder.name + "-truth")
    result = run_scenario(name, opts)
    result.plots = {}  # a measured test is its data: the scenario's figures cost half the time
    write_result(result, truth)
    spec = yaml.safe_load((truth / "test.yaml").read_text())
    spec["overrides"] = {}
    (truth / "test.yaml").write_text(yaml.safe_dump(spec, sort_keys=False))
    degrade(load_test(truth), folder, rate_hz=rate_hz, noise=noise, dropout=dropout,
            jitter=jitter, channels=channels, seed=seed)  # fmt: skip
    return folder


@dataclass
class Trial:
    hidden: str
    size: dict[str, float]
    named: str
    confounded_with: list[str]
    holdout_shrink: float | None
    runtime_s: float
    noise: float
    rate_hz: float
    channels: int
    verdict: str = "none"
    fitted: dict[str, float] = field(default_factory=dict)
    rejected: dict[str, str] = field(default_factory=dict)

    @property
    def correct(self) -> bool:
        """The right name, or the hidden effect in a confusion set of at most 3."""
        group = [self.named, *self.confounded_with]
        return self.named == self.hidden or (
            self.hidden != "none" and self.named != "none" and self.hidden in group
            and len(group) <= MAX_CONFUSION
        )  # fmt: skip

    def line(self) -> str:
        """One line for the progress log: the hidden effect and size, what was found."""
        mark = "ok" if self.correct else "MISS"
        found = self.named if self.verdict != "confused" else "{" + ", ".join(
            [self.named, *self.confounded_with]) + "}"  # fmt: skip
        shrink = "-" if self.holdout_shrink is None else f"{self.holdout_shrink:.0%}"
        return (f"{mark:4s} hidden {self.hidden} {_short(self.size)} -> {self.verdict} "
                f"{found} {_short(self.fitted)}; holdout shrink {shrink}; "
                f"{self.runtime_s:.0f} s")  # fmt: skip


def _short(size: dict[str, float]) -> str:
    return "(" + ", ".join(f"{k.split('.')[-1]} {v:.4g}" for k, v in size.items()) + ")"


@dataclass
class SelfTest:
    trials: list[Trial] = field(default_factory=list)

    @property
    def success_rate(self) -> float:
        return float(np.mean([t.named == t.hidden for t in self.trials])) if self.trials else 0.0

    def confusion(self) -> dict[str, dict[str, int]]:
        table: dict[str, dict[str, int]] = {}
        for t in self.trials:
            row = table.setdefault(t.hidden, {})
            row[t.named] = row.get(t.named, 0) + 1
        return table

    def to_dict(self) -> dict[str, Any]:
        shrink = [t.holdout_shrink for t in self.trials if t.holdout_shrink is not None]
        none_trials = [t for t in self.trials if t.hidden == "none"]
        return {
            "trials": [vars(t) for t in self.trials],
            "success_rate": self.success_rate,
            "named_right_or_confounded": float(np.mean([t.correct for t in self.trials]))
            if self.trials
            else 0.0,  # fmt: skip
            "right_or_in_small_confusion_set": float(np.mean([t.correct for t in self.trials]))
            if self.trials
            else 0.0,  # fmt: skip
            "none_right": float(np.mean([t.named == "none" for t in none_trials]))
            if none_trials
            else None,  # fmt: skip
            "confusion": self.confusion(),
            "holdout_shrink_median": float(np.median(shrink)) if shrink else None,
            "holdout_shrink": shrink,
        }


def draw_effect(rng: np.random.Generator, none_share: float) -> tuple[str, dict[str, float]]:
    """An effect of the library and a size uniform in its fitted units, or ("none", {})."""
    cands = candidates_of(None)
    if rng.random() < none_share:
        return "none", {}
    c = cands[int(rng.integers(len(cands)))]
    u = c.u_null.copy()
    for j in range(len(u)):  # away from the null, at least a fifth of the way to a bound
        side = rng.choice([-1.0, 1.0]) if 0.0 < u[j] < 1.0 else (1.0 if u[j] <= 0 else -1.0)
        room = (1.0 - u[j]) if side > 0 else u[j]
        u[j] = u[j] + side * room * rng.uniform(0.2, 1.0)
    return c.effect, {p.key: p.value(v) for p, v in zip(c.params, u, strict=True)}


def run_trial(root: Path, k: int, rng: np.random.Generator, jobs: int,
              stage=None) -> Trial:  # fmt: skip
    hidden, size = draw_effect(rng, none_share=0.2)
    noise = float(rng.uniform(0.005, 0.03))
    rate = float(rng.uniform(25.0, 120.0))
    channels = [c for c in CHANNELS if rng.random() < 0.7] or list(CHANNELS[:5])
    seed = int(rng.integers(2**31))
    args = dict(noise=noise, rate_hz=rate, dropout=float(rng.uniform(0.0, 0.1)),
                jitter=float(rng.uniform(0.0, 0.3)), channels=channels)  # fmt: skip
    train = [load_test(make_test(root / f"{k}-train-{i}", m, size, seed + i, **args))
             for i, m in enumerate(TRAIN)]  # fmt: skip
    hold = [load_test(make_test(root / f"{k}-holdout-{i}", m, size, seed + 9 + i, **args))
            for i, m in enumerate(HOLDOUT)]  # fmt: skip
    started = clock.perf_counter()
    found = discover(train, hold, jobs=jobs, progress=stage)
    shrink = None
    g, floor = found.gap.get("holdout"), found.noise_floor.get("holdout")
    if g is not None and floor is not None and g["before"] > floor:
        excess_before = g["before"] ** 2 - floor**2
        excess_after = max(g["after"] ** 2 - floor**2, 0.0)
        shrink = 1.0 - math.sqrt(excess_after / excess_before)
    return Trial(hidden, size, found.named_effect, found.confounded_with, shrink,
                 clock.perf_counter() - started, noise, rate, len(channels), found.verdict,
                 found.parameters, found.rejected)  # fmt: skip


def self_test(out: Path, trials: int = 10, seed: int = 0, jobs: int = 2, progress=None,
              bar: bool = False) -> SelfTest:  # fmt: skip
    """Run ``trials`` self-test trials (module docstring) under ``out``; ``progress`` is given
    each trial as it ends; ``bar`` shows a progress bar (on stderr) with the running stage."""
    from tqdm import tqdm

    rng = np.random.default_rng(seed)
    result = SelfTest()
    work = out / "tests"
    work.mkdir(parents=True, exist_ok=True)
    with tqdm(total=trials, disable=not bar, unit="trial", dynamic_ncols=True) as pbar:

        def stage(what: str) -> None:
            pbar.set_postfix_str(what, refresh=True)

        for k in range(trials):
            stage("making the tests")
            result.trials.append(run_trial(work, k, rng, jobs, stage))
            pbar.update(1)
            if progress is not None:
                progress(result.trials[-1], pbar.write)
    return result
