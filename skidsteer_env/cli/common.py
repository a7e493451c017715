"""What the commands share: value types (numbers with bounds, counts and seeds from
:mod:`skidsteer_env.value_types`; distances), the
options several commands take (``--set``, ``--jobs``, ``--seed``, ``--json``, the vehicle and
the simulation settings), each added by one function, the summary printed after a run and the
staged output folder.

A value type is an argparse ``type``: a bad value is refused while the command line is read
(exit 2, the option and what is allowed named), before anything runs.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any

from skidsteer_env.value_types import count_arg, number, seed_arg

EXIT_BAD_INPUT = 2
EXIT_NUMERICAL_FAILURE = 3
SUMMARY_KEYS_SHOWN = 16
MAX_DISTANCE_M = 100_000.0


def distance_arg(text: str) -> float:
    """An argparse type for ``--max-distance``, m: from the shortest run a course allows
    (``scenarios.course_run.MIN_DISTANCE_M``) to 100 km."""
    from skidsteer_env.scenarios.course_run import MIN_DISTANCE_M

    return number(MIN_DISTANCE_M, MAX_DISTANCE_M)(text)


def add_set(p: argparse.ArgumentParser) -> None:
    """``--set KEY=VALUE`` (repeatable) into ``args.overrides``; checked by the vehicle schema."""
    p.add_argument(
        "--set",
        dest="overrides",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="override a vehicle parameter, e.g. chassis.mass=9500 (repeatable)",
    )


def add_jobs(p: argparse.ArgumentParser, default: int, help: str = "worker processes") -> None:
    """``--jobs N``: a whole number >= 1."""
    p.add_argument("--jobs", type=count_arg, default=default, metavar="N", help=help)


def add_seed(p: argparse.ArgumentParser, default: int | None, help: str = "the seed") -> None:
    """``--seed S``: a whole number in [0, 2^31 - 1]."""
    p.add_argument("--seed", type=seed_arg, default=default, metavar="S", help=help)


def add_json(p: argparse.ArgumentParser, help: str = "print the result as JSON") -> None:
    """``--json``: print one JSON document instead of the table."""
    p.add_argument("--json", action="store_true", help=help)


def add_vehicle(p: argparse.ArgumentParser, default: str | None = "prototype") -> None:
    """``--vehicle`` (a name or a YAML path) and ``--set``."""
    text = "vehicle name or YAML path" + ("" if default else " (default the test's)")
    p.add_argument("--vehicle", default=default, help=text)
    add_set(p)


def add_time_step(p: argparse.ArgumentParser) -> None:
    """``--time-step`` (checked by the simulation settings' schema)."""
    p.add_argument("--time-step", type=float, default=None, help="physics substep, s")


def add_sim(p: argparse.ArgumentParser) -> None:
    """The vehicle and the simulation settings of a run: ``--vehicle``, ``--set``,
    ``--time-step``, ``--log-rate``, ``--seed``."""
    add_vehicle(p)
    add_time_step(p)
    p.add_argument("--log-rate", type=float, default=None, help="signal rate, Hz")
    add_seed(p, None, "seed of every random draw in the run")


def sim_config(args: argparse.Namespace):
    """The simulation settings of the command line (time step, log rate, seed), checked."""
    from skidsteer_env.config import SimConfig, validate

    data: dict[str, Any] = {}
    for key in ("time_step", "log_rate", "seed"):
        value = getattr(args, key, None)
        if value is not None:
            data[key] = value
    return validate(SimConfig, data, "command line")


def command_line(args: argparse.Namespace) -> list[str]:
    """The command as typed: ``skidsteer`` and its arguments (set by ``main``)."""
    return list(getattr(args, "command_line", ["skidsteer"]))


# in summary.json, not worth a console line each
_NOT_SHOWN = ("paper", "package_version", "command_line", "overrides")


def print_summary(summary: dict[str, Any], out: Path) -> None:
    """The first lines of a run's summary and where its files are."""
    shown = {k: v for k, v in summary.items() if k not in _NOT_SHOWN}
    for key, value in list(shown.items())[:SUMMARY_KEYS_SHOWN]:
        if isinstance(value, float):
            value = f"{value:.4g}"
        elif isinstance(value, dict):
            value = json.dumps(_rounded(value))[:110]
        elif isinstance(value, list):
            value = f"[{len(value)} values]"
        print(f"  {key:28s} {value}")
    print(f"results in {out}/ (summary.json, signals.csv, *.png)")


def _rounded(value: Any) -> Any:
    if isinstance(value, float):
        return round(value, 3)
    if isinstance(value, dict):
        return {k: _rounded(v) for k, v in value.items()}
    return value


def print_json(value: Any, indent: int | None = None) -> None:
    """``value`` as JSON on stdout (dataclasses, arrays and paths made plain first)."""
    from skidsteer_env.io import to_jsonable

    print(json.dumps(to_jsonable(value), indent=indent))


def staged_folder(path: str | Path):
    """:func:`skidsteer_env.io.staged_folder` (imported when a command writes): the folder is
    written beside its place and moved there when done, so an interrupted command leaves none."""
    from skidsteer_env.io import staged_folder as staged

    return staged(path)
