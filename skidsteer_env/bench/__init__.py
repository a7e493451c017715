"""``skidsteer bench``: policies against the waypoint navigator on a set of courses, over seeds.

The protocol (``protocol``): every policy drives every course (whole, or its first
``max_distance`` m) for ``episodes`` seeds; episode k of a course has the same seed for every
policy (a paired comparison), which draws a start perturbation (offset across the path +-0.5 m,
heading +-3 deg, speed 0-1 m/s) and the vehicle and ground (chassis mass +-10 %, hard-ground
friction +-15 %, soft-soil strength 0.7-1.3, start state of charge 0.3-0.9), optionally with
observation noise. Each episode runs in a fresh environment, in this process or in ``jobs``
worker processes: the same numbers for any job count.

What is reported (``analysis``, ``stats``, ``weakness``): per policy and course, and overall,
success rate, time, mean speed, cross-track RMS and maximum, source and bus energy per km, fuel
per km (those over completed episodes only), max roll and the composite score, each as mean and
interquartile mean with 95 % stratified bootstrap intervals; per policy and course the mean
paired composite difference from the navigator and the probability of improvement over it, with
intervals; and the composite gain over the navigator by condition (soil strength, mass,
friction, start SOC, course curvature and grade; per 50 m segment: curvature, grade, soil,
SOC). The composite score is documented in ``stats``.

Writes (``output.write_bench``): ``bench.json`` (everything, with the package version, command
line and settings), ``bench.csv`` (one row per episode), ``summary.csv`` (policy x course x
metric with intervals), ``comparison.csv``, ``weakness.csv``, ``segments.csv``,
``unsolved.csv`` (the episodes no policy completes, the course where they ended and whether the
gradeability event climbs it there: ``feasibility``), ``bench.md``
and the figures ``metrics.png``, ``outcomes.png``, ``weakness.png``; a progress bar (metres
driven) goes to stderr. ``episodes/`` holds one file per finished episode as it ends
(``store``): a benchmark stopped part way and run again with the same output folder drives only
the episodes it had not finished; ``episodes.jsonl.xz`` packs them all when it ends, so that a
folder kept without ``episodes/`` (a report in git) is rebuilt, or given another policy,
without driving again what it holds.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from typing import Any

import pandas as pd

from skidsteer_env.bench import analysis, weakness
from skidsteer_env.bench.feasibility import with_climbs
from skidsteer_env.bench.protocol import (
    DEFAULT_RANDOMISE,
    DEFAULT_START,
    REFERENCE,
    Settings,
    check_options,
    episode_seed,
    tasks,
)
from skidsteer_env.bench.runner import run_all
from skidsteer_env.bench.store import EpisodeStore
from skidsteer_env.courses import COURSE_IDS

__all__ = [
    "DEFAULT_RANDOMISE",
    "DEFAULT_START",
    "REFERENCE",
    "BenchResult",
    "Settings",
    "bench",
    "course_list",
    "episode_seed",
]


@dataclass
class BenchResult:
    """A benchmark's tables (pandas) and how it was made."""

    settings: Settings
    metadata: dict[str, Any]
    episodes: pd.DataFrame
    segments: pd.DataFrame
    summary: pd.DataFrame
    comparison: pd.DataFrame
    weakness: pd.DataFrame
    gains: pd.DataFrame  # per-segment gains over the navigator
    aggregates: pd.DataFrame  # rliable's median, IQM, mean, optimality gap of the composite
    profiles: pd.DataFrame  # performance profiles of the composite
    conditions: pd.DataFrame  # a suite's procedural cases by condition set
    unsolved: pd.DataFrame  # the episodes no policy completes, with the climb event there

    def to_dict(self) -> dict[str, Any]:
        """Everything but the segments, for ``bench.json``."""
        from skidsteer_env.bench import stats

        protocol = {"weights": stats.WEIGHTS, "fail_score": stats.FAIL_SCORE,
                    "cross_track_floor_m": stats.CROSS_TRACK_FLOOR_M,
                    "confidence": stats.CONFIDENCE, "resamples": stats.RESAMPLES,
                    "interval": "percentile bootstrap, stratified by course",
                    "reference": REFERENCE}  # fmt: skip
        return self.metadata | self.settings.to_dict() | {
            "protocol": protocol,
            "reference_medians": analysis.reference_medians(self.episodes),
            "scores": analysis.scores(self.episodes),
            "summary": _records(self.summary), "comparison": _records(self.comparison),
            "weakness": _records(self.weakness), "aggregates": _records(self.aggregates),
            "conditions": _records(self.conditions), "unsolved": _records(self.unsolved),
            "episodes": _records(self.episodes),
        }  # fmt: skip


def _records(table: pd.DataFrame) -> list[dict[str, Any]]:
    return table.to_dict(orient="records") if not table.empty else []


def bench(
    settings: Settings, jobs: int = 1, progress: bool = False,
    command_line: list[str] | None = None, out_dir: str | os.PathLike | None = None,
) -> BenchResult:  # fmt: skip
    """Run the protocol and analyse it (``progress``: a bar on stderr). With ``out_dir``, each
    finished episode is kept in ``out_dir/episodes`` and episodes already there are not run
    again (:mod:`skidsteer_env.bench.store`): a stopped benchmark resumes."""
    from skidsteer_env.scenarios.base import run_metadata

    check_options(settings)
    store = EpisodeStore(out_dir, settings) if out_dir is not None else None
    todo = tasks(settings)
    results = run_all(settings, todo, jobs, progress, store)
    if store is not None:
        store.write_pack(todo, results)
    episodes = analysis.add_composite(pd.DataFrame([r["row"] for r in results]))
    if settings.course_conditions:  # a suite case's condition set ("" elsewhere)
        labels = settings.course_conditions
        episodes["case_conditions"] = [labels.get(c, "") for c in episodes.course]
    segments = pd.DataFrame([
        {"policy": r["row"]["policy"], "course": r["row"]["course"],
         "episode": r["row"]["episode"]} | s
        for r in results for s in r["segments"]
    ])  # fmt: skip
    table, gains = weakness.weakness(episodes, segments, settings.segment_m, settings.seed)
    return BenchResult(
        settings, run_metadata("prototype", None, command_line) | {"jobs": jobs}, episodes,
        segments, analysis.summary(episodes, settings.seed),
        analysis.comparison(episodes, settings.seed), table, gains,
        analysis.aggregates(episodes, settings.seed), analysis.profiles(episodes, settings.seed),
        analysis.by_condition_set(episodes, settings.seed),
        with_climbs(analysis.unsolved(episodes)),
    )  # fmt: skip


def course_list(spec: str) -> list[str]:
    """``all`` or a comma-separated list of course ids."""
    return list(COURSE_IDS) if spec == "all" else [c.strip() for c in spec.split(",") if c.strip()]
