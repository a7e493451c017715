"""``skidsteer sweep STUDY.yaml``: a trade study (its options and handler live with the study,
:mod:`skidsteer_env.study.command`)."""

from __future__ import annotations

import argparse


def add(sub: argparse._SubParsersAction) -> None:
    """Register ``sweep``."""
    from skidsteer_env.study.command import add_arguments

    p = sub.add_parser("sweep", help="a trade study: runs over a grid or samples")
    add_arguments(p)
    p.set_defaults(handler=_sweep)


def _sweep(args: argparse.Namespace) -> int:
    from skidsteer_env.study.command import sweep

    return sweep(args)
