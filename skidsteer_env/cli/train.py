"""``skidsteer train``: train a stable-baselines3 agent on the environment; its options are
those of :mod:`agents.train` (``skidsteer train --help``), passed on as they are."""

from __future__ import annotations

import argparse

HELP = "train an RL agent (PPO or SAC) on the course-following environment"


def add(sub: argparse._SubParsersAction) -> None:
    """Register ``train`` (its options are parsed by :func:`agents.train.main`)."""
    train = sub.add_parser("train", help=HELP, add_help=False)
    train.set_defaults(handler=_train, options=[])


def _train(args: argparse.Namespace) -> int:
    from agents.train import main

    try:
        return main(args.options, prog="skidsteer train")
    except SystemExit as exc:  # its --help (0), a bad flag (2) or a missing extra (message)
        if isinstance(exc.code, str):
            raise
        return int(exc.code or 0)
