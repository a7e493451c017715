"""The ``skidsteer`` command: scenarios, course runs, the demo, benchmarks, measured tests.

One module a command (or a family of commands), each with its options beside its handler and
an ``add(subparsers)`` that registers them; :mod:`~skidsteer_env.cli.common` holds the value
types and the options several commands share.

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
import signal
import sys
from collections.abc import Sequence
from typing import Any

from skidsteer_env.cli import (
    bench,
    demo,
    library,
    measured,
    mobility,
    perf,
    run,
    scenario,
    sweep,
    train,
    validate,
    views,
)
from skidsteer_env.cli.common import EXIT_BAD_INPUT, EXIT_NUMERICAL_FAILURE, count_arg, seed_arg
from skidsteer_env.errors import NumericalFailure, SkidSteerError
from skidsteer_env.version import __version__

__all__ = ["Interrupted", "count_arg", "main", "parser", "seed_arg"]

# in the order of ``skidsteer --help``
COMMAND_MODULES = (
    scenario, run, views, bench, library, measured, validate, demo, perf, sweep, train, mobility
)  # fmt: skip

DESCRIPTION = """\
The skidsteer command: scenarios, course runs, the demo, benchmarks, measured tests.
Every value is checked before anything runs: a bad one exits with code 2 and a message naming
the option and what is allowed, and nothing is written. A run whose state goes non-finite or
unphysical exits with code 3. Interrupted (SIGINT, SIGTERM: exit 130, 143), a command leaves no
output folder (bench and sweep keep their finished runs: a rerun resumes)."""


def parser() -> argparse.ArgumentParser:
    """The ``skidsteer`` argument parser: every command's options, each with its handler
    (``args.handler``)."""
    p = argparse.ArgumentParser(prog="skidsteer", description=DESCRIPTION)
    p.add_argument("--version", action="version", version=f"skidsteer {__version__}")
    sub = p.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for module in COMMAND_MODULES:
        module.add(sub)
    return p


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
    """Entry point of the ``skidsteer`` console script: 0 on success, 1 when ``validate`` misses
    a paper figure, 2 on bad input, 3 on a numerical failure (each with a message on stderr and
    nothing written)."""
    argv = list(sys.argv[1:] if argv is None else argv)
    try:
        p = parser()
        args, rest = p.parse_known_args(argv)
        if rest and not hasattr(args, "options"):
            p.error(f"unrecognized arguments: {' '.join(rest)}")
        if hasattr(args, "options"):  # a command that parses its own options (train)
            args.options = rest
    except SystemExit as exc:  # argparse: --help, --version (0) or a bad flag (2, printed)
        return int(exc.code or 0)
    args.command_line = ["skidsteer", *argv]
    try:
        with _terminate_as_interrupt():
            return args.handler(args)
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
