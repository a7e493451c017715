"""``skidsteer validate``: the paper's tests beside ours (Table 1, the lane change), pass or miss
per paper figure with the reason of each miss; ``--fit`` first fits the skid turn's unpublished
numbers. A test: exit 0 when every figure is met, 1 when one is missed, 2 on bad input."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from skidsteer_env.cli.common import add_json, add_seed, add_vehicle, number, staged_folder


def add(sub: argparse._SubParsersAction) -> None:
    """Register ``validate``."""
    val = sub.add_parser("validate", help="the paper's tests beside ours: Table 1, lane change")
    add_vehicle(val)
    val.add_argument("--spread", action="store_true", help="skid turn under small perturbations")
    val.add_argument("--fit", action="store_true",
                     help="first fit the skid turn's unpublished numbers to Table 1's calibration "
                          "targets (differential evolution, ~2000 runs, 15-30 min)")  # fmt: skip
    add_seed(val, 0, "of the --fit search")
    val.add_argument("--fit-params", default=None, metavar="NAME,...",
                     help="what --fit varies (default the nine of the shipped fit; also "
                          "end_arm_angle, middle_arm_angle, arm_length)")  # fmt: skip
    val.add_argument(
        "--ride-floor",
        type=number(0.0, 10.0, lo_open=True),
        default=None,
        metavar="HZ",
        help="--fit: penalise a ride frequency under HZ (a prior)",
    )
    val.add_argument("--out", required=True, help="output folder")
    add_json(val, "print the report as JSON")
    val.set_defaults(handler=_validate)


def _validate(args: argparse.Namespace) -> int:
    from skidsteer_env.config import load_vehicle
    from skidsteer_env.io import to_jsonable
    from skidsteer_env.validation.report import console, exit_code, validate

    vehicle = load_vehicle(args.vehicle, args.overrides)  # a bad key stops before any run
    names = _fit_names(args.fit_params) if args.fit else ()
    if names is None:
        return 2
    with staged_folder(args.out) as tmp:
        if args.fit:
            vehicle = _fit_skid_turn(vehicle, tmp, args.seed, names, args.ride_floor)
        report = validate(tmp, vehicle, spread=args.spread)
    print(json.dumps(to_jsonable(report)) if args.json else console(report, args.out))
    return exit_code(report)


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
