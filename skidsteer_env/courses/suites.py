"""Suite files: a fixed set of courses and conditions that a policy is run over or evaluated on.

A suite file (``assets/suites/<name>.yaml``, or a path) names built-in courses driven whole for
``course_episodes`` seeds each, and procedural *cases*: a course id (usually
``procedural:SEED:DIFFICULTY:LENGTH_M``) with environment options of its own over the ones it
runs with (heavier chassis, wider friction and soil-strength draws, observation noise), each
driven for ``case_episodes`` seeds. The benchmark runs them (``skidsteer bench --suite``,
:mod:`skidsteer_env.bench.suite`, which also writes the shipped files) and training evaluates
on one (``eval_suite``, ``agents.suite_eval``).
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

from pydantic import Field

from skidsteer_env.config.base import Section, load_yaml, validate
from skidsteer_env.errors import ConfigError
from skidsteer_env.io import asset_path

SUITE_DIR = ("suites",)


class Case(Section):
    """A procedural course and the environment options it runs with."""

    course: str = Field(description="procedural:SEED:DIFFICULTY:LENGTH_M (or any course id)")
    conditions: str = Field("nominal", description="the case's condition set, a label")
    options: dict[str, Any] = Field(default_factory=dict, description="environment options")


class SuiteConfig(Section):
    """A suite file: named courses (whole) and procedural cases."""

    name: str
    description: str = ""
    courses: list[str] = Field(default_factory=list, description="built-in course ids, whole")
    course_episodes: int = Field(10, ge=1, le=1000, description="seeds per named course")
    cases: list[Case] = Field(default_factory=list)
    case_episodes: int = Field(1, ge=1, le=1000, description="seeds per procedural case")


def suite_path(name_or_path: str | os.PathLike) -> Path:
    """A shipped suite's file (``heldout``, ``validation``) or a YAML path."""
    text = os.fspath(name_or_path)
    shipped = asset_path(*SUITE_DIR, f"{text}.yaml")
    if shipped.is_file():
        return shipped
    path = Path(text)
    if path.suffix in (".yaml", ".yml"):
        return path
    names = sorted(p.stem for p in asset_path(*SUITE_DIR).glob("*.yaml"))
    raise ConfigError(text, "suite", "no such suite", ", ".join(names) + " or a YAML path")


def load_suite(name_or_path: str | os.PathLike) -> SuiteConfig:
    """The validated suite; each course id is loaded once to check it (ConfigError naming the
    file and the case)."""
    from skidsteer_env.courses import load_course

    path = suite_path(name_or_path)
    suite = validate(SuiteConfig, load_yaml(path), str(path))
    if not suite.courses and not suite.cases:
        raise ConfigError(str(path), "courses", "the suite has no course", "courses or cases")
    for i, course in enumerate([*suite.courses, *(c.course for c in suite.cases)]):
        try:
            load_course(course)
        except ConfigError as exc:
            raise ConfigError(str(path), f"course {i} ({course})", f"{exc.key}: {exc.problem}",
                              exc.allowed) from None  # fmt: skip
    return suite


def merged_options(base: dict[str, Any], over: dict[str, Any]) -> dict[str, Any]:
    """Environment options ``over`` on ``base``: a mapping in both (``randomise``, ``overrides``,
    ...) merged key by key, anything else replaced."""
    out = dict(base)
    for key, value in over.items():
        both = isinstance(value, dict) and isinstance(out.get(key), dict)
        out[key] = out[key] | value if both else value
    return out
