"""``skidsteer scenario NAME``: a standard maneuver (settle, accel, brake, skid-turn, wheel-rig,
lane-change) written to a folder: summary, signals, plot."""

from __future__ import annotations

import argparse
from pathlib import Path

from skidsteer_env.cli.common import add_sim, command_line, sim_config, staged_folder
from skidsteer_env.cli.summary import print_summary


def add(sub: argparse._SubParsersAction) -> None:
    """Register ``scenario``."""
    from skidsteer_env.scenarios import SCENARIOS

    sc = sub.add_parser("scenario", help="run a standard maneuver")
    sc.add_argument("name", choices=sorted(SCENARIOS))
    add_sim(sc)
    sc.add_argument("--out", default=None, help="output folder (default runs/NAME)")
    sc.add_argument("--terrain", default=None, help="soil of the flat ground (skidsteer terrains)")
    # checked by each scenario's settings (--param keys), which know their ranges
    sc.add_argument("--load", default=None, help="wheel-rig normal load, N")
    sc.add_argument("--rigid-wheel", action="store_true", help="wheel-rig: rigid wheel")
    sc.add_argument("--speed", default=None, help="accel target / brake start, m/s")
    sc.add_argument("--duration", default=None, help="s")
    sc.add_argument(
        "--param", action="append", default=[], metavar="KEY=VALUE", help="maneuver setting"
    )
    sc.set_defaults(handler=_scenario)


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
        sim=sim_config(args),
        params=params,
        command_line=command_line(args),
    )
    check_params(args.name, options)  # every setting before anything is built
    options.vehicle_config()
    if args.terrain is not None:
        as_terrain(args.terrain)
    result = run_scenario(args.name, options)
    out = Path(args.out or f"runs/{args.name}")
    with staged_folder(out) as tmp:
        write_result(result, tmp)
    print_summary(result.summary, out)
    return 0
