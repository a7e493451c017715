"""The ``skidsteer`` command: scenarios, course runs, the demo, benchmarks.

Every value is checked where it enters (flags here, ``--param`` by each scenario's settings,
``--set`` and files by the configuration schema) before anything runs; a bad one exits with
code 2 and a message naming the option and what is allowed, and writes nothing. A run whose
state goes non-finite or unphysical exits with code 3 (``numerical failure``), writing nothing.
A command that writes a folder writes it beside its place and moves it there when done
(:func:`skidsteer_env.io.staged_folder`): interrupted (SIGINT, SIGTERM: exit 130, 143), it leaves
no output folder. ``bench`` and ``sweep`` keep each finished run in their folder on purpose (a
rerun resumes).
"""

from __future__ import annotations

import argparse
import contextlib
import json
import math
import signal
import sys
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from skidsteer_env.errors import ConfigError, NumericalFailure, SkidSteerError

SUMMARY_KEYS_SHOWN = 16
DEMO_DISTANCE_M = 800.0
EXIT_BAD_INPUT = 2
EXIT_NUMERICAL_FAILURE = 3
MAX_DISTANCE_M = 100_000.0
MAX_PERF_DURATION_S = 3600.0


def _number(lo: float, hi: float, lo_open: bool = False) -> Callable[[str], float]:
    """An argparse type: a finite number in [lo, hi] (or (lo, hi] with ``lo_open``)."""
    op = ">" if lo_open else ">="

    def parse(text: str) -> float:
        try:
            value = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
        low_ok = value > lo if lo_open else value >= lo
        if not (math.isfinite(value) and low_ok and value <= hi):
            raise argparse.ArgumentTypeError(
                f"{text} is not allowed: a finite number {op} {lo:g} and <= {hi:g}"
            )
        return value

    return parse


def _whole_number(text: str, lo: int, hi: int, allowed: str) -> int:
    """``text`` as a whole number in [lo, hi], or an argparse error saying ``allowed``."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a whole number") from None
    if not lo <= value <= hi:
        raise argparse.ArgumentTypeError(f"{text} is not allowed: {allowed}")
    return value


def count_arg(text: str) -> int:
    """An argparse type: a whole number >= 1."""
    return _whole_number(text, 1, sys.maxsize, "a whole number >= 1")


def seed_arg(text: str) -> int:
    """An argparse type: a seed, a whole number in [0, 2^31 - 1]."""
    return _whole_number(text, 0, 2**31 - 1, "a whole number in [0, 2^31 - 1]")


def _add_common(p: argparse.ArgumentParser) -> None:
    p.add_argument("--vehicle", default="prototype", help="vehicle name or YAML path")
    p.add_argument(
        "--set",
        dest="overrides",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="override a vehicle parameter, e.g. chassis.mass=9500 (repeatable)",
    )
    p.add_argument("--time-step", type=float, default=None, help="physics substep, s")
    p.add_argument("--log-rate", type=float, default=None, help="signal rate, Hz")
    p.add_argument("--seed", type=int, default=None)


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="skidsteer", description=__doc__)
    sub = parser.add_subparsers(dest="command", required=True)
    from skidsteer_env.scenarios import SCENARIOS

    sc = sub.add_parser("scenario", help="run a standard maneuver")
    sc.add_argument("name", choices=sorted(SCENARIOS))
    _add_common(sc)
    sc.add_argument("--out", default=None, help="output folder (default runs/NAME)")
    sc.add_argument("--terrain", default=None, help="soil of the flat ground (skidsteer terrains)")
    # checked by each scenario's settings (``--param`` keys), which know their ranges
    sc.add_argument("--load", default=None, help="wheel-rig normal load, N")
    sc.add_argument("--rigid-wheel", action="store_true", help="wheel-rig: rigid wheel")
    sc.add_argument("--speed", default=None, help="accel target / brake start, m/s")
    sc.add_argument("--duration", default=None, help="s")
    sc.add_argument(
        "--param", action="append", default=[], metavar="KEY=VALUE", help="maneuver setting"
    )
    run = sub.add_parser("run", help="the waypoint navigator drives a course")
    run.add_argument("--course", required=True, help="course id (skidsteer courses) or YAML path")
    run.add_argument("--speed", type=_number(0.0, 25.0, lo_open=True), default=None,
                     help="m/s (default: course profile)")  # fmt: skip
    run.add_argument("--terrain", default=None, help="cover the whole course with this soil")
    run.add_argument("--max-distance", type=_distance, default=None, help="stop after this many m")
    run.add_argument("--out", default=None, help="output folder (default runs/COURSE)")
    run.add_argument("--video", action="store_true", help="also OUT/run.mp4 (the video extra)")
    run.add_argument("--video-speed", type=_speed, default=4.0, help="playback speed (4x)")
    run.add_argument("--camera", type=_camera, default="chase", help="chase, side, top or free")
    _add_common(run)
    _add_views(sub)
    bench = sub.add_parser("bench", help="policies against the navigator over seeds, per course")
    bench.add_argument("--policy", default="navigator",
                       help="navigator, navigator:KEY=VALUE,... (other navigator settings, e.g. "
                       "slip_limit=0.5) or a saved SB3 model")  # fmt: skip
    bench.add_argument("--vs", default=None, help="a second policy, side by side")
    bench.add_argument("--courses", default="all", help="all, or ids separated by commas")
    bench.add_argument("--episodes", type=count_arg, default=10, help="seeds per course")
    bench.add_argument("--max-distance", type=_distance, default=None, help="m of each course")
    bench.add_argument("--seed", type=seed_arg, default=0, help="the benchmark's seed")
    bench.add_argument("--jobs", type=count_arg, default=1, help="worker processes")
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
        type=_number(0.0, 1.0),
        default=0.0,
        help="std of the observation noise (learned policies only)",
    )
    bench.add_argument(
        "--no-reference",
        action="store_true",
        help="do not add the navigator (no composite score then)",
    )
    bench.add_argument("--out", default="runs/bench",
                       help="output folder; finished episodes are kept in OUT/episodes and a "
                       "rerun with the same OUT resumes")  # fmt: skip
    bench.add_argument("--json", action="store_true", help="print the scores as JSON")
    courses = sub.add_parser("courses", help="the course library")
    courses.add_argument("--json", action="store_true")
    terrains = sub.add_parser("terrains", help="the soil library, with parameters and sources")
    terrains.add_argument("--json", action="store_true")
    effects = sub.add_parser("effects", help="the optional effects a vehicle can switch on")
    effects.add_argument("--json", action="store_true")
    for name, text in (
        ("replay", "drive the model with a measured test's commands"),
        ("compare", "compare a measured test with the model: per channel, gap, signatures"),
    ):
        p = sub.add_parser(name, help=text)
        p.add_argument("--measured", required=True, help="measured-test folder (test.yaml)")
        p.add_argument("--vehicle", default=None, help="vehicle name or YAML (default the test's)")
        p.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE")
        p.add_argument("--out", required=True, help="output folder")
        if name == "compare":
            p.add_argument("--json", action="store_true", help="print the report as JSON")
            p.add_argument("--no-iso", action="store_true", help="skip the ISO/TS 18571 rating")
    dis = sub.add_parser("discover", help="name the effect the model misses, add it, show the gap")
    dis.add_argument("--measured", action="append", default=[], help="training test (repeat)")
    dis.add_argument("--holdout", action="append", default=[], help="holdout test (repeat)")
    dis.add_argument("--effects", default=None, help="candidate ids, comma-separated (default all)")
    dis.add_argument("--vehicle", default=None, help="vehicle name or YAML (default the test's)")
    dis.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE")
    dis.add_argument("--jobs", type=int, default=2, help="parallel processes")
    dis.add_argument("--out", required=True, help="output folder")
    dis.add_argument("--json", action="store_true", help="print the report as JSON")
    dis.add_argument("--self-test", action="store_true", help="hidden effects, then discover")
    dis.add_argument("--trials", type=int, default=10, help="--self-test: trials")
    dis.add_argument("--seed", type=int, default=0, help="--self-test: seed")
    cal = sub.add_parser("calibrate", help="fit named parameters to measured tests")
    cal.add_argument("--measured", action="append", required=True, help="test folder (repeat)")
    cal.add_argument(
        "--params",
        action="append",
        required=True,
        metavar="KEY[=LO:HI],...",
        help="parameters to fit, e.g. effects.payload.mass_kg,chassis.mass=8000:11000",
    )
    cal.add_argument("--vehicle", default=None, help="vehicle name or YAML (default the test's)")
    cal.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE")
    cal.add_argument("--jobs", type=int, default=None, help="parallel processes (default 2)")
    cal.add_argument("--out", required=True, help="output folder")
    cal.add_argument("--json", action="store_true", help="print the report as JSON")
    val = sub.add_parser("validate", help="the paper's tests beside ours: Table 1, lane change")
    val.add_argument("--vehicle", default="prototype", help="vehicle name or YAML path")
    val.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE")
    val.add_argument("--spread", action="store_true", help="skid turn under small perturbations")
    val.add_argument("--fit", action="store_true",
                     help="first fit the skid turn's unpublished numbers to Table 1's calibration "
                          "targets (differential evolution, ~2000 runs, 15-30 min)")  # fmt: skip
    val.add_argument("--seed", type=seed_arg, default=0, help="of the --fit search")
    val.add_argument("--fit-params", default=None, metavar="NAME,...",
                     help="what --fit varies (default the nine of the shipped fit; also "
                          "end_arm_angle, middle_arm_angle, arm_length)")  # fmt: skip
    val.add_argument(
        "--ride-floor",
        type=_number(0.0, 10.0, lo_open=True),
        default=None,
        metavar="HZ",
        help="--fit: penalise a ride frequency under HZ (a prior)",
    )
    val.add_argument("--out", required=True, help="output folder")
    val.add_argument("--json", action="store_true", help="print the report as JSON")
    demo = sub.add_parser("demo", help="the main job: run the standard maneuvers headless")
    demo.add_argument("--out", default="runs/demo")
    perf = sub.add_parser("perf", help="substeps per second, real-time factor, overhead")
    perf.add_argument("--json", action="store_true", help="print one JSON object")
    perf.add_argument("--duration", type=_number(0.0, MAX_PERF_DURATION_S, lo_open=True),
                      default=20.0, help="simulated seconds")  # fmt: skip
    perf.add_argument("--time-step", type=float, default=None)
    perf.add_argument("--vehicle", default="prototype")
    perf.add_argument("--terrain", default=None, help="soil of the flat ground")
    perf.add_argument("--env", action="store_true", help="also environment steps per second")
    perf.add_argument(
        "--vector",
        type=count_arg,
        default=None,
        metavar="N",
        help="--env: also the vector environment of N vehicles in one process",
    )
    perf.add_argument(
        "--processes",
        type=count_arg,
        default=None,
        metavar="P",
        help="--env --vector N: also P worker processes of N vehicles each",
    )
    perf.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE")
    perf.add_argument(
        "--memory", action="store_true",
        help="instead: memory per environment and first-reset time per course (fresh processes)",
    )  # fmt: skip
    perf.add_argument("--courses", default="all", help="--memory: all, or ids separated by commas")
    perf.add_argument(
        "--discover", action="store_true",
        help="instead: one discover run (two 20 s tests, a holdout, the whole effect library)",
    )  # fmt: skip
    perf.add_argument("--jobs", type=int, default=2, help="--discover: parallel processes")
    from skidsteer_env.study.command import add_arguments as add_sweep_arguments

    add_sweep_arguments(sub.add_parser("sweep", help="a trade study: runs over a grid or samples"))
    return parser


def _speed(text: str) -> float:
    from skidsteer_env.view.video import parse_speed

    return parse_speed(text)


def _camera(text: str) -> str:
    from skidsteer_env.view.cameras import parse_camera

    return parse_camera(text)


def _add_views(sub) -> None:
    """``view`` and ``video``: a recorded run in the GUI, or as a video (or rerun recording)."""
    for name, text in (
        ("view", "play a recorded run in the PyBullet GUI (needs a display)"),
        ("video", "a video of a recorded run (headless), a frame (X.png), a rerun file (X.rrd)"),
    ):
        p = sub.add_parser(name, help=text)
        p.add_argument("run_dir", help="a run folder (test.yaml and signals.csv)")
        p.add_argument("--camera", type=_camera, default="chase", help="chase, side, top or free")
        p.add_argument("--speed", type=_speed, default=1.0, help="playback speed, e.g. 4x")
        for flag, unit in (("distance", "m"), ("yaw", "deg"), ("pitch", "deg")):
            p.add_argument(f"--{flag}", type=float, default=None, help=f"camera {flag}, {unit}")
        if name == "video":
            p.add_argument(
                "--out",
                required=True,
                help="run.mp4, frame.png (one picture) or run.rrd (rerun recording)",
            )
            p.add_argument("--at", type=float, default=None, help="frame.png: run time, s")
            p.add_argument("--fps", type=_number(1.0, 120.0), default=30.0)
            p.add_argument("--width", type=count_arg, default=640, help="pixels (even)")
            p.add_argument("--height", type=count_arg, default=480, help="pixels (even)")
            p.add_argument("--no-overlay", action="store_true", help="no time/speed/SOC/power")


def _view_camera(args: argparse.Namespace, width: int = 640, height: int = 480):
    from skidsteer_env.view.cameras import Camera

    return Camera(
        args.camera,
        width,
        height,
        distance=getattr(args, "distance", None),
        yaw_deg=getattr(args, "yaw", None),
        pitch_deg=getattr(args, "pitch", None),
    )


def _view(args: argparse.Namespace) -> int:
    import os

    from skidsteer_env.measured.run_folder import load_run
    from skidsteer_env.view.gui import play
    from skidsteer_env.view.scene import NO_DISPLAY

    if not os.environ.get("DISPLAY"):  # before the run's world is built
        raise SkidSteerError(NO_DISPLAY)
    play(load_run(args.run_dir), _view_camera(args), args.speed)
    return 0


def _video(args: argparse.Namespace) -> int:
    from skidsteer_env.measured.run_folder import load_run

    camera = _view_camera(args, args.width, args.height)
    if Path(args.out).suffix.lower() == ".rrd":
        from skidsteer_env.view.rerun_export import write_rrd

        out = write_rrd(load_run(args.run_dir), args.out)
        print(f"rerun recording in {out} (open it with: rerun {out})")
        return 0
    if Path(args.out).suffix.lower() == ".png":
        from skidsteer_env.view.video import write_frame

        run = load_run(args.run_dir)
        out = write_frame(run, args.out, camera, args.at, not args.no_overlay)
        print(f"frame in {out}")
        return 0
    return _make_video(args.run_dir, args.out, camera, args.fps, args.speed, not args.no_overlay)


def _make_video(run_dir, out, camera, fps: float, speed: float, overlay: bool = True) -> int:
    from skidsteer_env.measured.run_folder import load_run
    from skidsteer_env.view.video import frame_times, render_video

    _check_video()
    run = load_run(run_dir)
    frame_times(run.track.start, run.track.end, fps, speed)  # the frame count's limit
    bar = _frame_bar()
    result = render_video(run, out, camera, fps, speed, overlay, bar)
    print(f"{result.frames} frames ({result.seconds:.1f} s at {fps:g} fps, {speed:g}x), "
          f"{result.wall_per_frame_s:.3f} s a frame; video in {result.path}")  # fmt: skip
    return 0


def _frame_bar():
    """A progress callback drawing a tqdm bar of frames on stderr (when it is a terminal)."""
    from tqdm import tqdm

    state: dict[str, Any] = {}

    def update(done: int, total: int) -> None:
        if "bar" not in state:
            state["bar"] = tqdm(total=total, unit="frame", leave=False,
                                disable=not sys.stderr.isatty())  # fmt: skip
        state["bar"].update(1)
        if done == total:
            state["bar"].close()

    return update


def _distance(text: str) -> float:
    """An argparse type for --max-distance (see ``scenarios.course_run.MIN_DISTANCE_M``)."""
    from skidsteer_env.scenarios.course_run import MIN_DISTANCE_M

    return _number(MIN_DISTANCE_M, MAX_DISTANCE_M)(text)


def _sim_config(args: argparse.Namespace):
    from skidsteer_env.config import SimConfig, validate

    data: dict[str, Any] = {}
    for key in ("time_step", "log_rate", "seed"):
        value = getattr(args, key, None)
        if value is not None:
            data[key] = value
    return validate(SimConfig, data, "command line")


def _scenario(args: argparse.Namespace) -> int:
    from skidsteer_env.config.base import parse_override
    from skidsteer_env.scenarios import ScenarioOptions, check_params, run_scenario, write_result
    from skidsteer_env.terrain.ground import as_terrain

    params = {}
    for text in args.param:
        key, value = parse_override(text, source="--param")
        params[key] = value
    for key in ("load", "speed", "duration"):  # the flags' text is read as YAML, as --param's
        if getattr(args, key) is not None:
            params[key] = parse_override(f"{key}={getattr(args, key)}", source=f"--{key}")[1]
    if args.rigid_wheel:
        params["rigid_wheel"] = True
    options = ScenarioOptions(
        vehicle=args.vehicle,
        overrides=args.overrides,
        terrain=args.terrain,
        sim=_sim_config(args),
        params=params,
        command_line=_command_line(),
    )
    check_params(args.name, options)  # every setting before anything is built
    options.vehicle_config()
    if args.terrain is not None:
        as_terrain(args.terrain)
    result = run_scenario(args.name, options)
    out = Path(args.out or f"runs/{args.name}")
    with staged_folder(out) as tmp:
        write_result(result, tmp)
    _print_summary(result.summary, out)
    return 0


def _command_line() -> list[str]:
    """The command as typed: ``skidsteer`` and its arguments."""
    return ["skidsteer", *_ARGV]


_ARGV: list[str] = []


# in summary.json, not worth a console line each
_NOT_SHOWN = ("paper", "package_version", "command_line", "overrides")


def _print_summary(summary: dict[str, Any], out: Path) -> None:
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


def _validate(args: argparse.Namespace) -> int:
    from skidsteer_env.config import load_vehicle
    from skidsteer_env.io import to_jsonable
    from skidsteer_env.validation.report import validate

    vehicle = load_vehicle(args.vehicle, args.overrides)  # a bad key stops before any run
    names = _fit_names(args.fit_params) if args.fit else ()
    if names is None:
        return 2
    with staged_folder(args.out) as tmp:
        if args.fit:
            vehicle = _fit_skid_turn(vehicle, tmp, args.seed, names, args.ride_floor)
        report = validate(tmp, vehicle, spread=args.spread)
    if args.json:
        print(json.dumps(to_jsonable(report)))
        return 0
    for c in report["checks"]:
        mark = "pass" if c["passed"] else "FAIL"
        ours = "-" if c["ours"] is None else f"{c['ours']:.4g}"
        print(f"  {mark}  {c['name']}: paper {c['paper']:.4g}, ours {ours}")
    passed = sum(c["passed"] for c in report["checks"])
    print(f"{passed} of {len(report['checks'])} paper figures met; report in {args.out}/")
    return 0


def _fit_names(text: str | None) -> tuple[str, ...] | None:
    """The --fit-params names (None after printing the error for an unknown one)."""
    from skidsteer_env.validation.skid_calibration import DEFAULT_NAMES, PARAMETERS

    if text is None:
        return DEFAULT_NAMES
    names = tuple(n.strip() for n in text.split(",") if n.strip())
    unknown = [n for n in names if n not in PARAMETERS]
    if unknown or not names:
        print(f"error: --fit-params: unknown {unknown or 'empty'}; known: "
              + ", ".join(PARAMETERS), file=sys.stderr)  # fmt: skip
        return None
    return names


def _fit_skid_turn(vehicle, out: str, seed: int, names: tuple[str, ...], ride_floor):
    """Fit the skid turn (``validation.skid_calibration``), write ``OUT/skid_calibration.json``
    and return ``vehicle`` with the fitted numbers."""
    from tqdm import tqdm

    from skidsteer_env.config import with_overrides
    from skidsteer_env.validation.skid_calibration import fit, overrides, write_record

    with tqdm(desc="skid-turn fit", unit=" runs") as bar:

        def progress(n: int, best: float) -> None:
            bar.update(1)
            bar.set_postfix(best=f"{best:.3g}", refresh=False)

        result = fit(vehicle, names, seed=seed, progress=progress, ride_floor_hz=ride_floor)
    write_record(result, vehicle, Path(out) / "skid_calibration.json")
    print("fitted: the skid turn's parameters (skid_calibration.json)")
    return with_overrides(vehicle, overrides(vehicle, result["best"].values))


def _demo(args: argparse.Namespace) -> int:
    from skidsteer_env.scenarios import SCENARIOS, ScenarioOptions, run_scenario, write_result
    from skidsteer_env.scenarios.course_run import run_course

    root = Path(args.out)
    print(f"== run: the navigator on perryman-a (first {DEMO_DISTANCE_M:.0f} m)")
    options = ScenarioOptions(command_line=_command_line())
    result = run_course(
        "perryman-a", options, max_distance=DEMO_DISTANCE_M, progress=True, spool=True
    )
    with staged_folder(root / "perryman-a") as tmp:
        write_result(result, tmp)
    _print_summary(result.summary, root / "perryman-a")
    for name in SCENARIOS:
        print(f"== {name}")
        result = run_scenario(name, options)
        with staged_folder(root / name) as tmp:
            write_result(result, tmp)
        _print_summary(result.summary, root / name)
    return 0


def _perf(args: argparse.Namespace) -> int:
    if args.memory:
        return _perf_memory(args)
    if args.discover:
        from skidsteer_env.io import to_jsonable
        from skidsteer_env.perf_discover import measure_discover

        if args.jobs < 1:
            raise ConfigError("--jobs", "jobs", f"{args.jobs}", ">= 1")
        figures = measure_discover(args.jobs)
        print(json.dumps(to_jsonable(figures), indent=None if args.json else 1))
        return 0
    from skidsteer_env.config import load_vehicle
    from skidsteer_env.perf import measure
    from skidsteer_env.terrain.ground import as_terrain

    _sim_config(args)  # the time step's range, before anything runs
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


def _run(args: argparse.Namespace) -> int:
    from skidsteer_env.courses import load_course
    from skidsteer_env.scenarios import ScenarioOptions, write_result
    from skidsteer_env.scenarios.course_run import run_course
    from skidsteer_env.terrain.ground import as_terrain

    options = ScenarioOptions(
        vehicle=args.vehicle, overrides=args.overrides, terrain=args.terrain,
        sim=_sim_config(args), command_line=_command_line(),
    )  # fmt: skip
    load_course(args.course)  # every input checked before the terrain is built (run_course
    # takes the id or file, not the loaded course, so that the run writes its test.yaml)
    options.vehicle_config()
    if args.terrain is not None:
        as_terrain(args.terrain)
    if args.video:
        _check_video()
    result = run_course(
        args.course, options, args.speed, args.max_distance, progress=True, spool=True
    )
    out = Path(args.out or f"runs/{Path(args.course).stem}")
    with staged_folder(out) as tmp:
        write_result(result, tmp)
        if args.video:
            from skidsteer_env.view.cameras import Camera

            _make_video(tmp, tmp / "run.mp4", Camera(args.camera), 30.0, args.video_speed)
    _print_summary(result.summary, out)
    return 0


def _check_video() -> None:
    """Before a run that will make a video: imageio-ffmpeg is there (else the install line)."""
    from skidsteer_env.view.video import INSTALL_VIDEO

    try:
        import imageio_ffmpeg  # noqa: F401
    except ImportError:
        raise SkidSteerError(f"a video needs imageio-ffmpeg: {INSTALL_VIDEO}") from None


def _bench(args: argparse.Namespace) -> int:
    from skidsteer_env.bench import bench
    from skidsteer_env.bench.output import markdown, write_bench

    settings = _bench_settings(args)
    results = bench(settings, args.jobs, progress=True, command_line=_command_line(),
                    out_dir=args.out)  # fmt: skip
    out = write_bench(results, args.out)
    if args.json:
        from skidsteer_env.io import to_jsonable

        print(json.dumps(to_jsonable(results.to_dict())))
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

    policies = list(dict.fromkeys([args.policy] + ([args.vs] if args.vs else [])))
    if not args.no_reference and REFERENCE not in policies:
        policies.append(REFERENCE)
    for p in policies:
        _check_policy(p)
    courses = course_list(args.courses)
    if not courses:
        raise ConfigError("--courses", args.courses, "no course named", "all, or ids with commas")
    for course in courses:
        load_course(course)
    randomise = dict(DEFAULT_RANDOMISE) | _numbers("--randomise", args.randomise)
    start = dict(DEFAULT_START) | _numbers("--perturb", args.perturb)
    settings = Settings(tuple(policies), tuple(courses), args.episodes, args.max_distance,
                        args.seed, randomise, start, args.observation_noise)  # fmt: skip
    try:
        CourseFollowingConfig.from_kwargs(settings.env_options())
    except TypeError as exc:
        raise ConfigError("skidsteer bench", "options", str(exc), "see --help") from None
    return settings


def _check_policy(policy: str) -> None:
    """``navigator[:KEY=VALUE,...]`` or a loadable SB3 model file (a ConfigError otherwise)."""
    from agents.policies import is_navigator, navigator_config

    if is_navigator(policy):
        navigator_config(policy)
        return
    if not Path(policy).is_file():
        raise ConfigError(policy, "--policy", "no such policy", "navigator, or a saved model file")
    import importlib.util

    if importlib.util.find_spec("stable_baselines3") is None:
        raise ConfigError(
            policy,
            "--policy",
            "stable-baselines3 is not installed",
            "the train extra: pip install -c constraints.txt -e '.[train]'",
        )
    from agents import SB3Policy

    try:
        SB3Policy(policy)
    except ConfigError:
        raise
    except ValueError as exc:
        raise ConfigError(policy, "--policy", str(exc), "a PPO or SAC model .zip") from None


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


def _courses(args: argparse.Namespace) -> int:
    from skidsteer_env.courses import list_courses

    courses = list_courses()
    if args.json:
        print(json.dumps(courses, indent=1))
        return 0
    print(f"{'id':18s} {'length m':>9s} {'speed m/s':>9s}  soils")
    for c in courses:
        soils = ", ".join(c["soils"])
        print(f"{c['id']:18s} {c['length_m']:9.0f} {c['default_speed_m_s']:9.1f}  {soils}")
    return 0


def _terrains(args: argparse.Namespace) -> int:
    from skidsteer_env.terrain.soils import load_soils

    soils = load_soils()
    if args.json:
        print(json.dumps({n: s.model_dump(mode="json") for n, s in soils.items()}, indent=1))
        return 0
    columns = (  # (title, attribute, format); numbers right-aligned under their titles
        ("n", "n", ".2f"), ("k_c", "k_c", ".0f"), ("k_phi", "k_phi", ".0f"), ("c Pa", "c", ".0f"),
        ("phi deg", "phi_deg", ".1f"), ("K m", "K", ".3f"), ("mu", "friction", ".2f"),
        ("f_r", "rolling_resistance", ".3f"),
    )  # fmt: skip
    cells = {
        name: [format(v, fmt) if (v := getattr(s, attr)) is not None else "-"
               for _, attr, fmt in columns]
        for name, s in soils.items()
    }  # fmt: skip
    widths = [
        max(len(title), *(len(row[k]) for row in cells.values()))
        for k, (title, _, _) in enumerate(columns)
    ]
    name_w = max(len("soil"), *map(len, soils))
    kind_w = max(len("kind"), *(len(s.kind) for s in soils.values()))
    titles = " ".join(t.rjust(w) for (t, _, _), w in zip(columns, widths, strict=True))
    print(f"{'soil':{name_w}s} {'kind':{kind_w}s} {titles}")
    for name, s in soils.items():
        row = " ".join(c.rjust(w) for c, w in zip(cells[name], widths, strict=True))
        print(f"{name:{name_w}s} {s.kind:{kind_w}s} {row}")
    print("sources: assets/soils.yaml (skidsteer terrains --json for every field)")
    return 0


def _effects(args: argparse.Namespace) -> int:
    from skidsteer_env.effects import describe

    effects = describe()
    if args.json:
        print(json.dumps(effects, indent=1))
        return 0
    for effect_id, e in effects.items():
        print(f"{effect_id}: {e['description']}")
        for name, p in e["parameters"].items():
            lo, hi = p["bounds"]
            print(f"    {name:24s} {p['default']:>10g} {p['unit']:10s} [{lo:g}, {hi:g}]")
    print("switch on: --set effects.<id>.<parameter>=VALUE, or effects: in the vehicle YAML")
    return 0


def _replay(args: argparse.Namespace) -> int:
    from skidsteer_env.measured.replay import replay
    from skidsteer_env.measured.spec import load_test
    from skidsteer_env.measured.writing import write_replay

    test = load_test(args.measured)
    rep = replay(test, args.vehicle, args.overrides)
    out = Path(args.out)
    with staged_folder(out) as tmp:
        write_replay(tmp, rep)
    print(f"replayed {test.name}: {len(rep.time)} samples, {rep.runtime_s:.2f} s; "
          f"model signals in {out}/signals.csv")  # fmt: skip
    if rep.unknown:
        print(f"  columns the model does not record (ignored): {', '.join(rep.unknown)}")
    return 0


def _compare(args: argparse.Namespace) -> int:
    from skidsteer_env.measured.compare import compare
    from skidsteer_env.measured.replay import replay
    from skidsteer_env.measured.report import write_comparison
    from skidsteer_env.measured.spec import load_test

    test = load_test(args.measured)
    _require_measured([test], args)
    rep = replay(test, args.vehicle, args.overrides)
    result = compare(test, rep, iso=not args.no_iso)
    out = Path(args.out)
    with staged_folder(out) as tmp:
        write_comparison(tmp, test, rep, result)
    if args.json:
        from skidsteer_env.io import to_jsonable

        print(json.dumps(to_jsonable(result.to_dict())))
    else:
        worst = [n for n, m in result.worst_first()[:3] if m.significant]
        print(f"{test.name}: chi2 {result.chi2:.4g} (noise floor {result.chi2_floor:.4g}); "
              f"gap {result.gap:.4g} (noise floor {result.noise_floor:.4g}); "
              f"{len(result.channels)} channels, beyond chance: {', '.join(worst) or 'none'}; "
              f"report in {out}/")  # fmt: skip
    return 0


def _discover(args: argparse.Namespace) -> int:
    from skidsteer_env.io import to_jsonable

    if args.jobs < 1:
        raise ConfigError("--jobs", "jobs", f"{args.jobs}", ">= 1")
    if args.self_test:
        return _self_test(args)
    from skidsteer_env.measured.discover import candidates_of, discover
    from skidsteer_env.measured.spec import load_test
    from skidsteer_env.measured.writing import write_discovery

    if not args.measured:
        raise ConfigError("--measured", "measured", "no training test", "--measured DIR")
    effects = [e.strip() for e in args.effects.split(",") if e.strip()] if args.effects else None
    candidates_of(effects)  # unknown ids stop here, before anything runs
    train = [load_test(m) for m in args.measured]
    hold = [load_test(m) for m in args.holdout]
    _require_measured(train + hold, args)
    found = discover(train, hold, effects, args.vehicle, args.overrides, jobs=args.jobs)
    out = Path(args.out)
    with staged_folder(out) as tmp:
        write_discovery(tmp, found)
    if args.json:
        print(json.dumps(to_jsonable(found.to_dict())))
        return 0
    for line in found.summary():
        print(line)
    for kind, g in found.gap.items():
        if g is not None:
            print(
                f"  gap {kind}: {g['before']:.4g} -> {g['after']:.4g} "
                f"(noise floor {found.noise_floor[kind]:.4g})"
            )
    print(f"{found.evaluations} model evaluations, {found.runtime_s:.0f} s; report in {out}/")
    return 0


def _self_test(args: argparse.Namespace) -> int:
    from skidsteer_env.io import write_json
    from skidsteer_env.measured.selftest import self_test

    if args.trials < 1:
        raise ConfigError("--trials", "trials", f"{args.trials}", ">= 1")
    out = Path(args.out)

    def show(t, write) -> None:
        write(f"  {t.line()}")

    with staged_folder(out) as tmp:
        result = self_test(tmp, args.trials, args.seed, args.jobs, progress=show, bar=True)
        report = result.to_dict()
        write_json(tmp / "self_test.json", report)
    shrink = report["holdout_shrink_median"]
    print(
        f"named right: {report['success_rate']:.0%}; right or in a confusion set of at most 3: "
        f"{report['right_or_in_small_confusion_set']:.0%}; median holdout shrink: "
        f"{'-' if shrink is None else f'{shrink:.0%}'}; report in {out}/self_test.json"
    )
    return 0


def _calibrate(args: argparse.Namespace) -> int:
    from skidsteer_env.measured.calibrate import base_vehicle, calibrate, parse_parameters
    from skidsteer_env.measured.spec import load_test
    from skidsteer_env.measured.writing import write_calibration

    tests = [load_test(m) for m in args.measured]
    jobs = args.jobs or 2
    if jobs < 1:
        raise ConfigError("--jobs", "jobs", f"{jobs}", ">= 1")
    _require_measured(tests, args)
    params = parse_parameters(
        ",".join(args.params), base_vehicle(tests[0], args.vehicle, args.overrides)
    )
    result = calibrate(tests, params, args.vehicle, args.overrides, jobs=jobs)
    out = Path(args.out)
    with staged_folder(out) as tmp:
        write_calibration(tmp, result)
    if args.json:
        from skidsteer_env.io import to_jsonable

        print(json.dumps(to_jsonable(result.to_dict())))
        return 0
    for key, value in result.parameters.items():
        lo, hi = result.interval[key]
        print(f"  {key:40s} {value:12.6g} +- {result.stderr[key]:.3g}  95%: [{lo:.6g}, {hi:.6g}]")
        for name, t in result.per_test.get(key, {}).items():
            print(f"    {name} alone: {t['value']:.6g} +- {t['stderr']:.3g}")
        if key in result.consistency:
            c = result.consistency[key]
            print(f"    tests agree? Cochran Q {c['q']:.3g} on {c['dof']} dof, p = {c['p']:.2g}")
    for name, g in result.gap.items():
        x = result.chi2[name]
        print(f"  {name}: chi2 {x['before']:.4g} -> {x['after']:.4g} (floor {x['floor']:.3g}), "
              f"gap {g['before']:.4g} -> {g['after']:.4g}")  # fmt: skip
    print(f"  {result.verdict}")
    print(f"{result.evaluations} model evaluations, {result.runtime_s:.1f} s; results in {out}/")
    return 0


def staged_folder(path: str | Path):
    """:func:`skidsteer_env.io.staged_folder` (imported when a command writes)."""
    from skidsteer_env.io import staged_folder as staged

    return staged(path)


def _require_measured(tests: list, args: argparse.Namespace) -> None:
    """Refuse a test with nothing the model can be compared with (before anything runs): no
    target and no measured channel the model records (its signals, from a vehicle built once
    per vehicle the tests name)."""
    from skidsteer_env.measured.replay import vehicle_for
    from skidsteer_env.measured.spec import require_measured
    from skidsteer_env.sim import Simulator

    known: dict[str, set[str]] = {}
    for test in tests:
        require_measured(test)
        cfg = vehicle_for(test, args.vehicle, args.overrides)
        key = cfg.model_dump_json()
        if key not in known:
            with Simulator(cfg) as sim:
                known[key] = set(sim.signal_names())
        require_measured(test, known[key])


def _sweep(args: argparse.Namespace) -> int:
    from skidsteer_env.study.command import sweep

    return sweep(args)


COMMANDS = {
    "scenario": _scenario,
    "demo": _demo,
    "validate": _validate,
    "perf": _perf,
    "terrains": _terrains,
    "effects": _effects,
    "replay": _replay,
    "compare": _compare,
    "calibrate": _calibrate,
    "discover": _discover,
    "run": _run,
    "courses": _courses,
    "bench": _bench,
    "sweep": _sweep,
    "view": _view,
    "video": _video,
}


class Interrupted(KeyboardInterrupt):
    """SIGTERM (or another signal) turned into an interrupt, so every ``finally`` runs."""

    def __init__(self, signum: int) -> None:
        super().__init__(signal.Signals(signum).name)
        self.signum = signum


def _raise_interrupted(signum: int, frame: Any) -> None:
    raise Interrupted(signum)


@contextlib.contextmanager
def _terminate_as_interrupt():
    """SIGTERM raises :class:`Interrupted` while the command runs (the main thread only)."""
    try:
        old = signal.signal(signal.SIGTERM, _raise_interrupted)
    except ValueError:  # not the main thread: leave the handler alone
        yield
        return
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, old)


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``skidsteer`` console script: 0 on success, 2 on bad input, 3 on a
    numerical failure (each with a message on stderr and nothing written)."""
    argv = list(sys.argv[1:] if argv is None else argv)
    _ARGV[:] = argv
    try:
        args = _parser().parse_args(argv)
    except SystemExit as exc:  # argparse: --help (0) or a bad flag (2, message printed)
        return int(exc.code or 0)
    try:
        with _terminate_as_interrupt():
            return COMMANDS[args.command](args)
    except KeyboardInterrupt as exc:
        signum = getattr(exc, "signum", signal.SIGINT)
        print(f"interrupted ({signal.Signals(signum).name}): no output written", file=sys.stderr)
        return 128 + int(signum)
    except NumericalFailure as exc:
        print(f"error: {exc}", file=sys.stderr)
        return EXIT_NUMERICAL_FAILURE
    except BrokenPipeError:  # the reader went away (`skidsteer courses | head`): not an error
        sys.stderr.close()
        return 0
    except SkidSteerError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT


if __name__ == "__main__":
    sys.exit(main())
