"""Struts and bump stops: torques are the gradient of the spring energy; stops bound travel."""

from __future__ import annotations

import numpy as np
import pytest

from skidsteer_env.config import with_overrides
from skidsteer_env.vehicle.multibody import _arm_direction
from skidsteer_env.vehicle.suspension import Suspension
from skidsteer_env.wheels import WHEELS


def _suspension(cfg):
    dirs = np.array([_arm_direction(cfg, n) for n in WHEELS.names])
    return Suspension(cfg, dirs)


def test_strut_torque_is_minus_energy_gradient(prototype):
    cfg = with_overrides(prototype, {"strut.damping": 0.0})
    susp = _suspension(cfg)
    q = np.linspace(-0.15, 0.15, 6)
    h = 1e-6

    def energy(angles):
        out = susp.forces(angles, np.zeros(6))
        return 0.5 * cfg.strut.rate * (out.strut_length - cfg.strut.free_length) ** 2

    grad = (energy(q + h) - energy(q - h)) / (2 * h)
    torque = susp.forces(q, np.zeros(6)).torque.copy()
    np.testing.assert_allclose(torque, -grad, rtol=1e-5, atol=1e-3)


def test_damper_dissipates(prototype):
    """Damper force times strut extension rate is negative for every wheel (no energy made)."""
    susp = _suspension(prototype)
    rate = 0.5
    still = susp.forces(np.zeros(6), np.zeros(6)).strut_force.copy()
    length0 = susp.forces(np.zeros(6), np.zeros(6)).strut_length.copy()
    length1 = susp.forces(np.full(6, 1e-5), np.zeros(6)).strut_length.copy()
    ldot = (length1 - length0) / 1e-5 * rate
    f_damp = susp.forces(np.zeros(6), np.full(6, rate)).strut_force - still
    assert np.all(f_damp * ldot < 0)
    np.testing.assert_allclose(np.abs(f_damp), prototype.strut.damping * np.abs(ldot), rtol=1e-4)


def test_bump_stops_engage_only_beyond_travel(prototype):
    susp = _suspension(prototype)
    travel = prototype.bump_stop.jounce
    lift = susp.wheel_lift(np.zeros(6))
    np.testing.assert_allclose(lift, 0.0, atol=1e-12)
    # find the joint angle giving a wheel lift just below and just beyond the jounce stop
    angles = np.linspace(-0.6, 0.6, 2401)
    for i in range(6):
        lifts = np.array([susp.wheel_lift(np.full(6, a))[i] for a in angles])
        inside = angles[np.argmin(np.abs(lifts - 0.9 * travel))]
        beyond = angles[np.argmin(np.abs(lifts - (travel + 0.02)))]
        f_in = susp.forces(np.full(6, inside), np.zeros(6)).bump_force[i]
        f_out = susp.forces(np.full(6, beyond), np.zeros(6)).bump_force[i]
        assert f_in == 0.0
        # 2 cm into the stop: k d (1 + (d/d0)^2) = 2 k d, pushing the wheel back down
        k = prototype.bump_stop.stiffness
        assert f_out == pytest.approx(-k * 0.02 * 2.0, rel=0.02)


def test_per_axle_preload_moves_static_load_to_that_axle(prototype):
    """A longer free length on the middle struts (more preload) lifts the chassis there: the
    middle wheels take more of the weight, the total stays the weight, left and right alike."""
    from skidsteer_env.scenarios import ScenarioOptions, run_scenario

    def loads(overrides):
        opts = ScenarioOptions(overrides=overrides, params={"duration": 6.0})
        return run_scenario("settle", opts).summary["wheel_normal_load_n"]

    base = loads(None)
    stiffer = loads({"strut.axles.middle.free_length": prototype.strut.free_length + 0.05})
    weight = sum(base.values())
    assert sum(stiffer.values()) == pytest.approx(weight, rel=0.005)
    assert stiffer["LM"] > base["LM"] + 0.05 * weight / 6
    assert stiffer["LF"] < base["LF"] and stiffer["LR"] < base["LR"]
    assert stiffer["LM"] == pytest.approx(stiffer["RM"], rel=1e-3)


def test_per_wheel_values_override_the_axle_ones(prototype):
    cfg = with_overrides(
        prototype,
        {"strut.axles.middle.rate": 2.0e5, "strut.wheels.LM.rate": 3.0e5,
         "bump_stop.axles.front.jounce": 0.2},
    )  # fmt: skip
    assert cfg.strut.for_wheel("LM").rate == 3.0e5
    assert cfg.strut.for_wheel("RM").rate == 2.0e5
    assert cfg.strut.for_wheel("LF").rate == prototype.strut.rate
    assert cfg.bump_stop.for_wheel("RF").jounce == 0.2
    params = Suspension(cfg, np.array([_arm_direction(cfg, n) for n in WHEELS.names])).params
    np.testing.assert_allclose(
        params["rate"],
        [
            prototype.strut.rate,
            3e5,
            prototype.strut.rate,
            prototype.strut.rate,
            2e5,
            prototype.strut.rate,
        ],
    )
