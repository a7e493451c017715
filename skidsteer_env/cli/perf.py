"""The speed and memory figures: ``perf`` gives substeps per second, the real-time factor and
the overhead over a bare PyBullet step; ``perf-env`` adds environment steps per second (one, N
in one process, P processes of N); ``perf-memory`` the memory per environment and first-reset
time per course; ``perf-discover`` the time of one discover run.
``perf --env``, ``perf --memory`` and ``perf --discover`` are the same commands as flags."""

from __future__ import annotations

import argparse
import json

from skidsteer_env.cli.common import (
    add_jobs,
    add_json,
    add_set,
    add_time_step,
    count_arg,
    number,
    sim_config,
)
from skidsteer_env.errors import ConfigError

MAX_PERF_DURATION_S = 3600.0


def add(sub: argparse._SubParsersAction) -> None:
    """Register ``perf``, ``perf-env``, ``perf-memory`` and ``perf-discover``."""
    perf = sub.add_parser("perf", help="substeps per second, real-time factor, overhead")
    _add_sim_options(perf)
    perf.add_argument("--env", action="store_true",
                      help="also environment steps per second (as perf-env)")  # fmt: skip
    _add_vector_options(perf, "--env: ")
    perf.add_argument(
        "--memory", action="store_true",
        help="instead: memory per environment and first-reset time per course (as perf-memory)",
    )  # fmt: skip
    _add_courses(perf, "--memory: ")
    perf.add_argument(
        "--discover", action="store_true",
        help="instead: one discover run (as perf-discover)",
    )  # fmt: skip
    add_jobs(perf, 2, "--discover: parallel processes")
    add_json(perf, "print one JSON object")
    perf.set_defaults(handler=_perf)

    env = sub.add_parser("perf-env", help="perf, and environment steps per second")
    _add_sim_options(env)
    _add_vector_options(env)
    add_json(env, "print one JSON object")
    env.set_defaults(handler=_perf, env=True, memory=False, discover=False)

    mem = sub.add_parser(
        "perf-memory",
        help="memory per environment and first-reset time per course (fresh processes)",
    )
    _add_courses(mem)
    add_json(mem, "print the rows as JSON")
    mem.set_defaults(handler=_perf, memory=True)

    dis = sub.add_parser(
        "perf-discover",
        help="the time of one discover run (two 20 s tests, a holdout, the whole effect library)",
    )
    add_jobs(dis, 2, "parallel processes")
    add_json(dis, "print one JSON line")
    dis.set_defaults(handler=_perf, memory=False, discover=True)


def _add_sim_options(p: argparse.ArgumentParser) -> None:
    p.add_argument("--duration", type=number(0.0, MAX_PERF_DURATION_S, lo_open=True),
                   default=20.0, help="simulated seconds")  # fmt: skip
    add_time_step(p)
    p.add_argument("--vehicle", default="prototype", help="vehicle name or YAML path")
    p.add_argument("--terrain", default=None, help="soil of the flat ground")
    add_set(p)


def _add_vector_options(p: argparse.ArgumentParser, prefix: str = "") -> None:
    p.add_argument(
        "--vector",
        type=count_arg,
        default=None,
        metavar="N",
        help=f"{prefix}also the vector environment of N vehicles in one process",
    )
    p.add_argument(
        "--processes",
        type=count_arg,
        default=None,
        metavar="P",
        help=f"{prefix}--vector N: also P worker processes of N vehicles each",
    )


def _add_courses(p: argparse.ArgumentParser, prefix: str = "") -> None:
    p.add_argument("--courses", default="all", help=f"{prefix}all, or ids separated by commas")


def _perf(args: argparse.Namespace) -> int:
    if args.memory:
        return _perf_memory(args)
    if args.discover:
        return _perf_discover(args)
    from skidsteer_env.config import load_vehicle
    from skidsteer_env.perf import measure
    from skidsteer_env.terrain.ground import as_terrain

    sim_config(args)  # the time step's range, before anything runs
    if args.vector is not None and not args.env:
        raise ConfigError("--vector", "vector", f"{args.vector} without --env", "with --env")
    if args.processes is not None and args.vector is None:
        raise ConfigError("--processes", "processes", f"{args.processes} without --vector",
                          "with --env --vector N")  # fmt: skip
    load_vehicle(args.vehicle, args.overrides)
    if args.terrain is not None:
        as_terrain(args.terrain)
    figures = measure(
        duration=args.duration,
        vehicle=args.vehicle,
        time_step=args.time_step,
        overrides=args.overrides,
        terrain=args.terrain,
    )
    if args.env:
        from skidsteer_env.perf import measure_env

        figures |= measure_env(vector=args.vector, processes=args.processes)
    if args.json:
        print(json.dumps(figures))
    else:
        for key, value in figures.items():
            print(
                f"  {key:22s} {value:.4g}" if isinstance(value, float) else f"  {key:22s} {value}"
            )
    return 0


def _perf_discover(args: argparse.Namespace) -> int:
    from skidsteer_env.io import to_jsonable
    from skidsteer_env.perf_discover import measure_discover

    figures = measure_discover(args.jobs)
    print(json.dumps(to_jsonable(figures), indent=None if args.json else 1))
    return 0


def _perf_memory(args: argparse.Namespace) -> int:
    from skidsteer_env.bench import course_list
    from skidsteer_env.courses import load_course
    from skidsteer_env.perf_memory import markdown, measure_courses

    courses = course_list(args.courses)
    for course in courses:  # a bad id fails here, not in a child process
        load_course(course)
    rows = measure_courses(courses, progress=not args.json)
    print(json.dumps(rows) if args.json else markdown(rows), end="" if not args.json else "\n")
    return 0
