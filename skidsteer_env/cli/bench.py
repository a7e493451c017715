"""``skidsteer bench``: policies against the navigator over paired seeds, per course."""

from __future__ import annotations

import argparse
from pathlib import Path

from skidsteer_env.cli.common import (
    add_jobs,
    add_json,
    add_seed,
    command_line,
    count_arg,
    distance_arg,
    number,
    print_json,
)
from skidsteer_env.errors import ConfigError


def add(sub: argparse._SubParsersAction) -> None:
    """Register ``bench``."""
    bench = sub.add_parser("bench", help="policies against the navigator over seeds, per course")
    bench.add_argument("--policy", default="navigator",
                       help="navigator, stanley or mpc (each :KEY=VALUE,... for other settings, "
                       "e.g. navigator:slip_limit=0.5, or :tuned for the shipped tuned ones, "
                       "env.KEY=VALUE for an environment option, e.g. "
                       "mpc:tuned,env.slip_limit=0.5) or a saved SB3 model")  # fmt: skip
    bench.add_argument("--vs", action="append", default=[], metavar="POLICY",
                       help="another policy, side by side (repeat for more)")  # fmt: skip
    bench.add_argument("--suite", default=None,
                       help="a benchmark suite (heldout, validation, or a suite YAML): its "
                       "courses, cases and episodes instead of --courses/--episodes")  # fmt: skip
    bench.add_argument(
        "--only",
        choices=("courses", "cases"),
        default=None,
        help="with --suite: its named courses or its procedural cases alone",
    )
    bench.add_argument("--courses", default=None,
                       help="all (the default), or ids separated by commas (built-in, a YAML "
                       "path, or procedural:SEED:DIFFICULTY[:LENGTH_M])")  # fmt: skip
    bench.add_argument("--episodes", type=count_arg, default=None, help="seeds per course (10)")
    bench.add_argument("--max-distance", type=distance_arg, default=None, help="m of each course")
    add_seed(bench, 0, "the benchmark's seed")
    add_jobs(bench, 1)
    bench.add_argument("--randomise", action="append", default=[], metavar="KEY=VALUE",
                       help="randomisation half-width (mass, friction, soil, soc, cg_height, "
                       "speed), replacing the protocol's")  # fmt: skip
    bench.add_argument(
        "--perturb",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="start perturbation (lateral_m, heading_deg, speed_m_s)",
    )
    bench.add_argument(
        "--observation-noise",
        type=number(0.0, 1.0),
        default=0.0,
        help="std of the observation noise (every policy; trackers filter their sensors)",
    )
    bench.add_argument(
        "--no-reference",
        action="store_true",
        help="do not add the navigator (no composite score then)",
    )
    bench.add_argument("--out", default="runs/bench",
                       help="output folder; finished episodes are kept in OUT/episodes and a "
                       "rerun with the same OUT resumes")  # fmt: skip
    add_json(bench, "print the scores as JSON")
    bench.set_defaults(handler=_bench)


def _bench(args: argparse.Namespace) -> int:
    from skidsteer_env.bench import bench
    from skidsteer_env.bench.output import markdown, write_bench

    settings = _bench_settings(args)
    results = bench(settings, args.jobs, progress=True, command_line=command_line(args),
                    out_dir=args.out)  # fmt: skip
    out = write_bench(results, args.out)
    if args.json:
        print_json(results.to_dict())
    else:
        print(markdown(results) + f"results in {out}/")
    return 0


def _bench_settings(args: argparse.Namespace):
    """The benchmark's settings from the flags, every input checked (policies loaded, courses
    and environment options built) before an episode runs."""
    from skidsteer_env.bench import (
        DEFAULT_RANDOMISE,
        DEFAULT_START,
        REFERENCE,
        Settings,
        course_list,
    )
    from skidsteer_env.courses import load_course
    from skidsteer_env.envs.options import CourseFollowingConfig

    policies = list(dict.fromkeys([args.policy, *args.vs]))
    if not args.no_reference and REFERENCE not in policies:
        policies.append(REFERENCE)
    for p in policies:
        check_policy(p)
    randomise = dict(DEFAULT_RANDOMISE) | _numbers("--randomise", args.randomise)
    start = dict(DEFAULT_START) | _numbers("--perturb", args.perturb)
    shared = {"randomise": randomise, "start_perturbation": start,
              "observation_noise": args.observation_noise}  # fmt: skip
    if args.only is not None and args.suite is None:
        raise ConfigError("--only", args.only, "given without --suite", "--suite NAME --only ...")
    if args.suite is not None:
        settings = _suite_settings(args, tuple(policies), shared)
    else:
        courses = course_list(args.courses or "all")
        if not courses:
            raise ConfigError("--courses", args.courses, "no course named",
                              "all, or ids with commas")  # fmt: skip
        for course in courses:
            load_course(course)
        settings = Settings(tuple(policies), tuple(courses), args.episodes or 10,
                            args.max_distance, args.seed, **shared)  # fmt: skip
    for course in dict.fromkeys([None, *settings.course_options]):
        try:
            CourseFollowingConfig.from_kwargs(settings.env_options(course))
        except TypeError as exc:
            raise ConfigError("skidsteer bench", course or "options", str(exc),
                              "see --help") from None  # fmt: skip
    return settings


def _suite_settings(args: argparse.Namespace, policies: tuple[str, ...], shared: dict):
    """The settings of ``--suite`` (which decides the courses, episodes and distances)."""
    from skidsteer_env.bench.suite import PARTS, load_suite, suite_settings

    given = [flag for flag, value in (("--courses", args.courses), ("--episodes", args.episodes),
             ("--max-distance", args.max_distance)) if value is not None]  # fmt: skip
    if given:
        raise ConfigError("--suite", given[0], "the suite decides it", "leave it out with --suite")
    parts = (args.only,) if args.only else PARTS
    return suite_settings(load_suite(args.suite), policies, args.seed, parts, **shared)


def check_policy(policy: str, flag: str = "--policy") -> None:
    """A classical tracker (``navigator``, ``stanley``, ``mpc``, each ``[:KEY=VALUE,...]`` or
    ``:tuned``) or a loadable SB3 model file (a ConfigError naming ``flag`` otherwise)."""
    from agents.policies import is_tracker, tracker_config, tracker_env_options

    if is_tracker(policy):
        tracker_config(policy)
        tracker_env_options(policy)
        return
    if not Path(policy).is_file():
        raise ConfigError(policy, flag, "no such policy",
                          "navigator, stanley, mpc, or a saved model file")  # fmt: skip
    import importlib.util

    if importlib.util.find_spec("stable_baselines3") is None:
        raise ConfigError(
            policy,
            flag,
            "stable-baselines3 is not installed",
            "the train extra: pip install -c constraints.txt -e '.[train]'",
        )
    from agents import SB3Policy

    try:
        SB3Policy(policy)
    except ConfigError:
        raise
    except ValueError as exc:
        raise ConfigError(policy, flag, str(exc), "a PPO or SAC model .zip") from None


def _numbers(flag: str, items: list[str]) -> dict[str, float]:
    """``KEY=VALUE`` items as ``{key: float}`` (ranges are the environment options' check)."""
    out: dict[str, float] = {}
    for item in items:
        key, sep, value = item.partition("=")
        try:
            out[key.strip()] = float(value)
        except ValueError:
            sep = ""
        if not sep or not key.strip():
            raise ConfigError(flag, item, "not KEY=NUMBER", "e.g. mass=0.1")
    return out
