"""``skidsteer demo``: the main job, headless: the navigator on the first 800 m of perryman-a,
then every standard maneuver, each into its folder under ``--out``."""

from __future__ import annotations

import argparse
from pathlib import Path

from skidsteer_env.cli.common import command_line, staged_folder
from skidsteer_env.cli.summary import print_summary

DEMO_DISTANCE_M = 800.0


def add(sub: argparse._SubParsersAction) -> None:
    """Register ``demo``."""
    demo = sub.add_parser("demo", help="the main job: run the standard maneuvers headless")
    demo.add_argument("--out", default="runs/demo", help="output folder (one folder a run)")
    demo.set_defaults(handler=_demo)


def _demo(args: argparse.Namespace) -> int:
    from skidsteer_env.scenarios import SCENARIOS, ScenarioOptions, run_scenario, write_result
    from skidsteer_env.scenarios.course_run import run_course

    root = Path(args.out)
    print(f"== run: the navigator on perryman-a (first {DEMO_DISTANCE_M:.0f} m)")
    options = ScenarioOptions(command_line=command_line(args))
    result = run_course(
        "perryman-a", options, max_distance=DEMO_DISTANCE_M, progress=True, spool=True
    )
    with staged_folder(root / "perryman-a") as tmp:
        write_result(result, tmp)
    print_summary(result.summary, root / "perryman-a")
    for name in SCENARIOS:
        print(f"== {name}")
        result = run_scenario(name, options)
        with staged_folder(root / name) as tmp:
            write_result(result, tmp)
        print_summary(result.summary, root / name)
    return 0
