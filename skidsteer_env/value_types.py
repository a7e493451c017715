"""Command-line value types: argparse ``type`` callables for bounded numbers, counts and seeds.

A bad value is refused while the command line is read (argparse exits 2 naming the option and
what is allowed), before anything runs. The ``skidsteer`` commands and the trainer
(:mod:`agents.train`) share them.
"""

from __future__ import annotations

import argparse
import math
import sys
from collections.abc import Callable

MAX_SEED = 2**31 - 1  # numpy's and PyBullet's seeds are 32-bit


def number(lo: float, hi: float, lo_open: bool = False) -> Callable[[str], float]:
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
    return _whole_number(text, 0, MAX_SEED, "a whole number in [0, 2^31 - 1]")
