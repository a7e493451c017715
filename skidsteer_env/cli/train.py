"""``skidsteer train``: train a stable-baselines3 agent on the environment; its options are
those of :mod:`agents.train` (``skidsteer train --help``), passed on as they are.
``skidsteer select``: rank a training run's saved models on the benchmark's composite over the
validation suite and keep the best (:mod:`skidsteer_env.bench.selection`)."""

from __future__ import annotations

import argparse

from skidsteer_env.cli.common import add_jobs, add_seed

HELP = "train an RL agent (PPO or SAC) on the course-following environment"
SELECT_HELP = "rank a training run's checkpoints on the composite over the validation suite"


def add(sub: argparse._SubParsersAction) -> None:
    """Register ``train`` (its options are parsed by :func:`agents.train.main`) and ``select``."""
    train = sub.add_parser("train", help=HELP, add_help=False)
    train.set_defaults(handler=_train, options=[])
    select = sub.add_parser("select", help=SELECT_HELP, description=SELECT_HELP + (
        ": each model drives the suite's procedural cases beside the navigator; the table "
        "(best first) goes to RUN/selection.csv, the best to RUN/selected_model.zip; scored "
        "episodes are kept in RUN/selection/ (a rerun scores only new checkpoints)"))  # fmt: skip
    select.add_argument("run", metavar="RUN", help="a training run's folder (train.py --out)")
    select.add_argument(
        "--suite",
        default="validation",
        help="the suite whose procedural cases score the models (validation)",
    )
    select.add_argument("--model", action="append", default=None, metavar="ZIP",
                        help="score this saved model only (repeatable; default: every "
                        "checkpoint, best_model.zip and final_model.zip of RUN)")  # fmt: skip
    add_jobs(select, 1)
    add_seed(select, 0, help="the benchmark's seed")
    select.set_defaults(handler=_select)


def _train(args: argparse.Namespace) -> int:
    from agents.train import main

    try:
        return main(args.options, prog="skidsteer train")
    except SystemExit as exc:  # its --help (0), a bad flag (2) or a missing extra (message)
        if isinstance(exc.code, str):
            raise
        return int(exc.code or 0)


def _select(args: argparse.Namespace) -> int:
    from skidsteer_env.bench.selection import SELECTED, TABLE, select
    from skidsteer_env.courses.suites import load_suite

    load_suite(args.suite)  # a clear error before any driving
    models = None if args.model is None else [_saved_model(m) for m in args.model]
    table = select(args.run, args.suite, args.seed, args.jobs, progress=True, models=models)
    print(table.to_string(index=False, float_format=lambda x: f"{x:+.4f}"))
    print(f"wrote {args.run}/{TABLE}; {args.run}/{SELECTED} is {table.model.iloc[0]}")
    return 0


def _saved_model(path: str):
    """``--model``: a file the benchmark can load as a saved model (a ConfigError otherwise)."""
    from pathlib import Path

    from skidsteer_env.cli.bench import check_policy
    from skidsteer_env.errors import ConfigError

    model = Path(path)
    if not model.is_file():
        raise ConfigError("skidsteer select", "--model", f"{path}: no such file", "a saved .zip")
    check_policy(path, "--model")
    return model
