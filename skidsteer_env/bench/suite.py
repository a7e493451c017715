"""Benchmark suites as benchmarks: a suite file (:mod:`skidsteer_env.courses.suites`: named
courses driven whole and procedural cases with environment options of their own) becomes the
benchmark's :class:`~skidsteer_env.bench.protocol.Settings` (``skidsteer bench --suite NAME``);
everything else (pairing, store, resume, statistics) is the benchmark's own.

The shipped suites are written by :func:`heldout_suite` and :func:`validation_suite` (a test
checks the files are what these functions write): ``heldout`` holds the seven military
courses and 60 procedural cases (5 difficulties x 4 condition sets x 3 courses) whose seeds
lie in the held-out range of :mod:`skidsteer_env.courses.procedural`, never drawn in
training; ``validation`` holds 20 cases from the validation range, for checkpoint selection.
"""

from __future__ import annotations

import copy
import os
from pathlib import Path
from typing import Any

from skidsteer_env.courses.suites import SUITE_DIR, SuiteConfig, load_suite
from skidsteer_env.errors import ConfigError
from skidsteer_env.io import asset_path

__all__ = ["SHIPPED", "load_suite", "suite_settings", "write_shipped"]

DIFFICULTIES = (0.1, 0.3, 0.5, 0.7, 0.9)
CASE_LENGTH_M = 400.0


PARTS = ("courses", "cases")


def suite_settings(
    suite: SuiteConfig, policies: tuple[str, ...], seed: int = 0,
    parts: tuple[str, ...] = PARTS, **shared: Any,
) -> Any:  # fmt: skip
    """The benchmark's settings for ``suite``, its named ``courses``, its ``cases`` or both
    (``parts``; an episode's numbers do not depend on which: a part run first is reused by a
    whole run with the same ``--out``); ``shared``: other Settings fields, e.g.
    ``observation_noise``."""
    from skidsteer_env.bench.protocol import Settings

    ids = {c.course for c in suite.cases}
    if len(ids) != len(suite.cases) or ids & set(suite.courses):
        raise ConfigError(suite.name, "cases", "a course appears twice", "each course once")
    cases = {c.course: c for c in suite.cases} if "cases" in parts else {}
    named = list(suite.courses) if "courses" in parts else []
    if not cases and not named:
        raise ConfigError(suite.name, "--only", f"the suite has no {', '.join(parts)}",
                          "a part the suite has")  # fmt: skip
    episodes = {c: suite.course_episodes for c in named}
    episodes |= {c: suite.case_episodes for c in cases}
    return Settings(
        policies, (*named, *cases), suite.course_episodes, None, seed,
        course_options={c: dict(case.options) for c, case in cases.items() if case.options},
        course_episodes=episodes, suite=suite.name,
        course_conditions={c: case.conditions for c, case in cases.items()}, **shared,
    )  # fmt: skip


# ------------------------------------------------------------------- the shipped suites
def condition_sets() -> dict[str, dict[str, Any]]:
    """The four condition sets of the shipped suites' cases, over the protocol's own draws
    (chassis mass +-10 %, friction +-15 %, soil strength 0.7-1.3, start SOC 0.3-0.9):
    ``nominal``; ``heavy``, the chassis 20 % heavier (a payload); ``slippery``, hard-ground
    friction +-35 % and soil strength 0.5-1.5; ``noisy``, Gaussian observation noise of 0.05
    (in the observation's scaled units)."""
    from skidsteer_env.config import load_vehicle

    mass = load_vehicle("prototype").chassis.mass
    return {
        "nominal": {},
        "heavy": {"overrides": {"chassis.mass": round(1.2 * mass, 1)}},
        "slippery": {"randomise": {"friction": 0.35, "soil": 0.5}},
        "noisy": {"observation_noise": 0.05},
    }


def _cases(base: int, per_cell: int) -> list[dict[str, Any]]:
    """``per_cell`` cases for every (difficulty, condition set), seeds ``base``, ``base + 1``..."""
    from skidsteer_env.courses.procedural import procedural_id

    out, k = [], 0
    for difficulty in DIFFICULTIES:
        for label, options in condition_sets().items():
            for _ in range(per_cell):
                out.append({"course": procedural_id(base + k, difficulty, CASE_LENGTH_M),
                            "conditions": label, "options": copy.deepcopy(options)})  # fmt: skip
                k += 1
    return out


def heldout_suite() -> dict[str, Any]:
    """The ``heldout`` suite: the seven military courses whole (10 seeds each) and 60 held-out
    procedural cases (one seed each)."""
    from skidsteer_env.courses import COURSE_IDS
    from skidsteer_env.courses.procedural import HELDOUT_SEED_BASE

    return {
        "name": "heldout",
        "description": "The benchmark: the seven military courses whole, and 60 procedural "
        "courses from the held-out seed range (never drawn in training nor used to select a "
        "checkpoint), 5 difficulties x 4 condition sets x 3 courses.",
        "courses": list(COURSE_IDS),
        "course_episodes": 10,
        "cases": _cases(HELDOUT_SEED_BASE, 3),
        "case_episodes": 1,
    }


def validation_suite() -> dict[str, Any]:
    """The ``validation`` suite: 20 procedural cases from the validation seed range (checkpoint
    selection; never a benchmark result)."""
    from skidsteer_env.courses.procedural import VALIDATION_SEED_BASE

    return {
        "name": "validation",
        "description": "Checkpoint selection: 20 procedural courses from the validation seed "
        "range, 5 difficulties x 4 condition sets.",
        "courses": [],
        "course_episodes": 1,
        "cases": _cases(VALIDATION_SEED_BASE, 1),
        "case_episodes": 1,
    }


SHIPPED = {"heldout": heldout_suite, "validation": validation_suite}


def write_shipped(folder: str | os.PathLike | None = None) -> list[Path]:
    """Write the shipped suite files (``python -m skidsteer_env.bench.suite``)."""
    import yaml

    out = Path(folder) if folder is not None else asset_path(*SUITE_DIR)
    out.mkdir(parents=True, exist_ok=True)
    written = []
    for name, build in SHIPPED.items():
        path = out / f"{name}.yaml"
        header = f"# Written by skidsteer_env.bench.suite.{build.__name__}; do not edit.\n"
        path.write_text(header + yaml.safe_dump(build(), sort_keys=False, width=100))
        written.append(path)
    return written


if __name__ == "__main__":
    for p in write_shipped():
        print(p)
