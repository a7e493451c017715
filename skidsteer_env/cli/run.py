"""``skidsteer run --course C``: the waypoint navigator drives a course (optionally a video)."""

from __future__ import annotations

import argparse
from pathlib import Path

from skidsteer_env.cli.common import (
    add_sim,
    command_line,
    distance_arg,
    number,
    sim_config,
    staged_folder,
)
from skidsteer_env.cli.summary import print_summary
from skidsteer_env.cli.views import camera_arg, check_video, make_video, speed_arg


def add(sub: argparse._SubParsersAction) -> None:
    """Register ``run``."""
    run = sub.add_parser("run", help="the waypoint navigator drives a course")
    run.add_argument("--course", required=True, help="course id (skidsteer courses) or YAML path")
    run.add_argument("--speed", type=number(0.0, 25.0, lo_open=True), default=None,
                     help="m/s (default: course profile)")  # fmt: skip
    run.add_argument("--terrain", default=None, help="cover the whole course with this soil")
    run.add_argument("--max-distance", type=distance_arg, default=None,
                     help="stop after this many m")  # fmt: skip
    run.add_argument("--out", default=None, help="output folder (default runs/COURSE)")
    run.add_argument("--video", action="store_true", help="also OUT/run.mp4 (the video extra)")
    run.add_argument("--video-speed", type=speed_arg, default=4.0, help="playback speed (4x)")
    run.add_argument("--camera", type=camera_arg, default="chase", help="chase, side, top or free")
    add_sim(run)
    run.set_defaults(handler=_run)


def _run(args: argparse.Namespace) -> int:
    from skidsteer_env.courses import load_course
    from skidsteer_env.scenarios import ScenarioOptions, write_result
    from skidsteer_env.scenarios.course_run import run_course
    from skidsteer_env.terrain.ground import as_terrain

    options = ScenarioOptions(
        vehicle=args.vehicle, overrides=args.overrides, terrain=args.terrain,
        sim=sim_config(args), command_line=command_line(args),
    )  # fmt: skip
    load_course(args.course)  # every input checked before the terrain is built (run_course
    # takes the id or file, not the loaded course, so that the run writes its test.yaml)
    options.vehicle_config()
    if args.terrain is not None:
        as_terrain(args.terrain)
    if args.video:
        check_video()
    result = run_course(
        args.course, options, args.speed, args.max_distance, progress=True, spool=True
    )
    out = Path(args.out or f"runs/{Path(args.course).stem}")
    with staged_folder(out) as tmp:
        write_result(result, tmp)
        if args.video:
            from skidsteer_env.view.cameras import Camera

            make_video(tmp, tmp / "run.mp4", Camera(args.camera), 30.0, args.video_speed)
    print_summary(result.summary, out, speed_given=args.speed is not None)
    return 0
