"""skidsteer-env: a six-wheeled, skid-steered, series hybrid-electric vehicle on PyBullet.

Subpackages: ``config`` (typed configuration), ``vehicle`` (multibody, suspension, tires),
``terrain`` (surfaces, soils, terramechanics), ``power`` (hybrid power system), ``control``
(navigator), ``courses``, ``scenarios`` (standard maneuvers) and ``envs`` (Gymnasium).

Importing the package imports PyBullet with its build banner ("pybullet build time: ...",
printed by its C code to file descriptor 2 in pybullet 3.2.7, to 1 in some builds) silenced, so
no command prints it.
"""

from __future__ import annotations

import contextlib
import os
import sys


def _import_pybullet_quietly() -> None:
    """Import PyBullet with fds 1 and 2 on /dev/null, flushing C's stdio buffers before
    restoring them (piped, a buffered banner would otherwise appear later)."""
    if "pybullet" in sys.modules:
        return
    try:
        for stream in (sys.stdout, sys.stderr):
            stream.flush()
        saved = [os.dup(1), os.dup(2)]
    except (OSError, ValueError, AttributeError):  # no usable fds: nothing to protect
        import pybullet  # noqa: F401

        return
    try:
        with open(os.devnull, "wb") as devnull:
            os.dup2(devnull.fileno(), 1)
            os.dup2(devnull.fileno(), 2)
        import pybullet  # noqa: F401

        with contextlib.suppress(Exception):
            import ctypes

            ctypes.CDLL(None).fflush(None)
    finally:
        for fd, copy in zip((1, 2), saved, strict=True):
            os.dup2(copy, fd)
            os.close(copy)


_import_pybullet_quietly()

from skidsteer_env import effects  # noqa: E402, F401  (checks every vehicle's effects section)
from skidsteer_env.envs import register_envs  # noqa: E402
from skidsteer_env.errors import ConfigError, NumericalFailure, SkidSteerError  # noqa: E402
from skidsteer_env.version import __version__  # noqa: E402

register_envs()

__all__ = ["ConfigError", "NumericalFailure", "SkidSteerError", "__version__"]
