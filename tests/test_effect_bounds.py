"""Every effect of the library runs over its whole bound box: at the middle of its bounds, at
all-lo and all-hi, and with each parameter at either bound the others mid, a 1 s acceleration
and a 1 s skid turn end without a numerical failure (:mod:`skidsteer_env.health`) at the
default time step and at the largest one allowed. ``skidsteer effects`` publishes these bounds,
so a user may set any value inside them."""

from __future__ import annotations

import numpy as np
import pytest

from skidsteer_env.config import SimConfig
from skidsteer_env.config.sim import MAX_TIME_STEP_S
from skidsteer_env.effects import describe
from skidsteer_env.health import HealthGuard, check_state
from skidsteer_env.sim import Simulator
from skidsteer_env.vehicle.drive import DriveCommand

STEPS = (SimConfig().time_step, MAX_TIME_STEP_S)
SOFT = {"soil_strength": "sandy-loam"}  # an effect that acts only on deformable soil
RUN_S = 1.0
EFFECTS = describe()


def corners(parameters: dict) -> dict[str, dict[str, float]]:
    """Named parameter sets: mid, all-lo, all-hi and, with more than one parameter, each one
    at its lo and hi with the others mid."""
    lo = {n: p["bounds"][0] for n, p in parameters.items()}
    hi = {n: p["bounds"][1] for n, p in parameters.items()}
    mid = {n: 0.5 * (lo[n] + hi[n]) for n in parameters}
    sets = {"mid": mid, "all-lo": lo, "all-hi": hi}
    if len(parameters) > 1:
        for n in parameters:
            sets[f"{n}=lo"] = mid | {n: lo[n]}
            sets[f"{n}=hi"] = mid | {n: hi[n]}
    return sets


def _maneuver(sim: Simulator, turn: bool) -> None:
    sim.reset()
    sim.settle(0.3)
    check_state(sim)
    if turn:
        wheel = 80.0 / sim.cfg.drive.gear_ratio  # the paper's skid turn, 80 rad/s at the motor
        command = DriveCommand.speeds(wheel, -wheel)
    else:
        torque = 0.5 * sim.cfg.drive.max_wheel_torque
        command = DriveCommand.sides(torque, torque)
    sim.run(RUN_S, command, stop=HealthGuard(every=1))
    check_state(sim)


@pytest.mark.parametrize("time_step", STEPS, ids=lambda h: f"{h * 1000:g}ms")
@pytest.mark.parametrize("effect", sorted(EFFECTS))
def test_every_effect_runs_at_the_corners_of_its_bounds(effect, time_step):
    sets = corners(EFFECTS[effect]["parameters"])
    with Simulator("prototype", SimConfig(time_step=time_step), terrain=SOFT.get(effect)) as sim:
        for label, values in sets.items():
            sim.set_vehicle("prototype", {f"effects.{effect}.{k}": v for k, v in values.items()})
            for turn in (False, True):
                try:
                    _maneuver(sim, turn)
                except Exception as exc:
                    what = "skid turn" if turn else "acceleration"
                    raise AssertionError(f"{effect} {label} {values}: {what}: {exc}") from exc


def test_the_corner_sets_cover_each_bound():
    sets = corners({"a": {"bounds": [0, 2]}, "b": {"bounds": [10, 20]}})
    assert sets["mid"] == {"a": 1, "b": 15}
    assert sets["a=lo"] == {"a": 0, "b": 15} and sets["b=hi"] == {"a": 1, "b": 20}
    assert sets["all-hi"] == {"a": 2, "b": 20} and len(sets) == 7


def _flip_fraction(rates: np.ndarray) -> float:
    """Fraction of steps whose velocity increment changes sign from the step before (1: a
    period-2 chatter, a smooth motion: near 0)."""
    d = np.diff(rates, axis=0)
    return float(np.mean(np.sign(d[1:]) != np.sign(d[:-1])))


STIFF_FRICTION = {
    "suspension_friction": {"force_n": 10000.0},
    "drive_friction": {"coulomb_nm": 1000.0, "viscous_nm_s": 500.0},
}


@pytest.mark.parametrize("time_step", STEPS, ids=lambda h: f"{h * 1000:g}ms")
@pytest.mark.parametrize("effect", sorted(STIFF_FRICTION))
def test_coulomb_friction_at_its_bound_sticks_without_chatter(effect, time_step):
    ov = {f"effects.{effect}.{k}": v for k, v in STIFF_FRICTION[effect].items()}
    with Simulator("prototype", SimConfig(time_step=time_step), overrides=ov) as sim:
        sim.reset()
        sim.settle(0.5, brake_torque=0.0)
        arm, spin = [], []
        for _ in range(int(0.6 / time_step)):
            sim.advance()
            arm.append(sim.state.arm_rate.copy())
            spin.append(sim.state.wheel_speed.copy())
    assert _flip_fraction(np.array(arm)) < 0.5 and _flip_fraction(np.array(spin)) < 0.5
