"""Is the simulated state physical? One check for the environment, ``skidsteer run`` and the
scenarios, so that a diverged simulation ends as a ``numerical failure`` instead of running on
with garbage.

A state fails when any of its numbers is not finite, or when it is beyond what this vehicle can
physically reach (each bound is several times the most the model can produce, so that a hard
but real event never trips it):

* speed of the CG above :data:`MAX_SPEED_M_S` (4 x the 25 m/s top speed the motors' governor
  allows);
* body rotation rate above :data:`MAX_RATE_RAD_S` (a 9 t vehicle rolling over turns at a few
  rad/s);
* roadarm angle beyond :data:`MAX_ARM_ANGLE_RAD` from design (the bump stops end the travel
  at about +-12 deg; an arm past 90 deg has gone through the body);
* a wheel's normal load above :data:`MAX_LOAD_FACTOR` x its static share of the weight (landing
  a drop or hitting a bump at speed gives a few times static).

Wheel spin is only required to be finite: without a power system (``power: null``) the wheel
torque is ideal and a lifted wheel spins up without limit (658 rad/s in ``accel`` at half
throttle, a wheelie), which is the model, not a numerical failure.

It reads only ``sim.state`` (position, rpy, velocity_body, omega_body, arm_angle, wheel_speed)
and the tire loads ``sim.tire_loads``.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from skidsteer_env.errors import NumericalFailure
from skidsteer_env.kernel import kernel

MAX_SPEED_M_S = 100.0
MAX_RATE_RAD_S = 20.0
MAX_ARM_ANGLE_RAD = 0.5 * math.pi
MAX_LOAD_FACTOR = 20.0

_STATE_FIELDS = ("position", "rpy", "velocity_body", "omega_body", "arm_angle", "wheel_speed")


def state_problem(sim: Any) -> str | None:
    """What is unphysical about the simulator's current state (a sentence), or None if nothing.

    ``sim`` is a :class:`~skidsteer_env.sim.Simulator` (only ``state``, ``tire_loads`` and
    ``static_wheel_load`` are read). A healthy state is told by one compiled check;
    only a failing one is examined in Python for the sentence.
    """
    st = sim.state
    fz = sim.tire_loads
    static = sim.static_wheel_load
    if _healthy(
        st.position,
        st.rpy,
        st.velocity_body,
        st.omega_body,
        st.arm_angle,
        st.wheel_speed,
        fz,
        MAX_LOAD_FACTOR * static if static > 0.0 else math.inf,
    ):
        return None  # fmt: skip
    return _problem(st, fz, static)


def _problem(st: Any, fz: np.ndarray, static: float) -> str | None:
    """The sentence of :func:`state_problem` for a state that failed its compiled check
    (``fz`` the wheel loads, ``static`` a wheel's static share of the weight, N)."""
    for name in _STATE_FIELDS:
        if not np.all(np.isfinite(getattr(st, name))):
            return f"non-finite {name.replace('_', ' ')}"
    if not np.all(np.isfinite(fz)):
        return "non-finite wheel loads"
    speed = float(np.linalg.norm(st.velocity_body))
    if speed > MAX_SPEED_M_S:
        return f"speed {speed:.4g} m/s beyond {MAX_SPEED_M_S:g} m/s"
    rate = float(np.linalg.norm(st.omega_body))
    if rate > MAX_RATE_RAD_S:
        return f"body rotation {rate:.4g} rad/s beyond {MAX_RATE_RAD_S:g} rad/s"
    arm = float(np.max(np.abs(st.arm_angle)))
    if arm > MAX_ARM_ANGLE_RAD:
        return f"roadarm at {math.degrees(arm):.4g} deg beyond 90 deg"
    load = float(np.max(fz))
    if static > 0.0 and load > MAX_LOAD_FACTOR * static:
        return f"wheel load {load:.4g} N beyond {MAX_LOAD_FACTOR:g} x static ({static:.4g} N)"
    return None


def check_state(sim: Any, hint: str = "") -> None:
    """Raise :class:`NumericalFailure` if the simulator's state is unphysical (see the module)."""
    problem = state_problem(sim)
    if problem is not None:
        raise NumericalFailure(sim.time, problem, sim.dt, hint)


@kernel
def _all_finite(x):
    for v in x:  # noqa: SIM110 (numba compiles the loop; a generator in all() it does not)
        if not math.isfinite(v):
            return False
    return True


@kernel
def _norm_above(x, limit):
    return math.sqrt(x[0] * x[0] + x[1] * x[1] + x[2] * x[2]) > limit


@kernel
def _healthy(position, rpy, velocity, omega, arm, spin, fz, max_load):
    """True when every bound of the module holds (the same tests as :func:`_problem`)."""
    if not (
        _all_finite(position)
        and _all_finite(rpy)
        and _all_finite(velocity)
        and _all_finite(omega)
        and _all_finite(arm)
        and _all_finite(spin)
        and _all_finite(fz)
    ):
        return False  # fmt: skip
    if _norm_above(velocity, MAX_SPEED_M_S) or _norm_above(omega, MAX_RATE_RAD_S):
        return False
    for a in arm:
        if abs(a) > MAX_ARM_ANGLE_RAD:
            return False
    for f in fz:  # noqa: SIM110 (as above)
        if f > max_load:
            return False
    return True


class HealthGuard:
    """A ``stop`` callable for ``Simulator.run`` that checks the state every ``every`` substeps
    (raising :class:`NumericalFailure`) and otherwise defers to ``stop``."""

    def __init__(self, stop: Any = None, every: int = 10) -> None:
        self.stop, self.every, self.calls = stop, max(1, int(every)), 0

    def __call__(self, sim: Any) -> bool:
        self.calls += 1
        if self.calls % self.every == 0:
            check_state(sim)
        return bool(self.stop(sim)) if self.stop is not None else False
