"""Traction control (``skidsteer_env.control.traction``): the slip-speed rule, and the
course-following environment's per-wheel ``slip_limit`` on a wheel-spinning launch."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import skidsteer_env  # noqa: F401  (registers the environment)
from skidsteer_env.control.traction import slip_limited
from skidsteer_env.envs import ENV_ID


def test_only_the_slip_beyond_the_allowed_speed_cuts_the_torque_and_never_past_zero():
    # driving at 2 m/s, ratio 0.5: allowed slip speed 0.5 / 0.5 * 2 + 1 = 3 m/s
    torque = np.array([1000.0, 1000.0, 1000.0, 1000.0])
    slip = np.array([2.0, 3.5, 50.0, -4.0])  # under, 0.5 over, far over, against the torque
    out = slip_limited(torque, slip, np.full(4, 2.0), 0.5, 400.0, 1.0)
    np.testing.assert_allclose(out, [1000.0, 1000.0 - 0.5 * 400.0, 0.0, 1000.0])


def test_braking_allows_the_slip_ratio_itself_and_keeps_the_torque_s_sign():
    # braking at 4 m/s (wheel slower than the ground), ratio 0.25: allowed 0.25 * 4 + 0.5 = 1.5
    out = slip_limited(np.array([-800.0]), np.array([-2.5]), np.array([4.0]), 0.25, 300.0, 0.5)
    np.testing.assert_allclose(out, [-800.0 + 300.0 * 1.0])


def _launch(slip_limit: float | None) -> tuple[float, float]:
    """Full torque from rest on hard ground for 3 s: the largest wheel slip speed (m/s) and the
    distance covered (m)."""
    env = gym.make(ENV_ID, course="flat", max_distance=200.0, slip_limit=slip_limit).unwrapped
    env.reset(seed=0)
    radius, start, slips = env.sim.cfg.tire.radius, env.sim.state.position[:2].copy(), []
    for _ in range(60):
        env.step(np.ones(2, dtype=np.float32))
        state = env.sim.state
        slips.append(np.max(state.wheel_speed * radius - state.velocity_body[0]))
    distance = float(np.linalg.norm(env.sim.state.position[:2] - start))
    env.close()
    return max(slips), distance


def test_per_wheel_traction_control_holds_the_launch_s_wheel_spin_without_losing_thrust():
    free_slip, free_distance = _launch(None)
    held_slip, held_distance = _launch(0.3)
    assert free_slip > 6.0  # full torque spins the wheels on a hard surface from rest
    assert held_slip < 0.75 * free_slip
    assert held_distance >= free_distance - 0.5  # the spin carried no thrust


@pytest.mark.parametrize("bad", [{"slip_limit": 1.0}, {"slip_limit": 0.0},
                                 {"slip_limit": "abc"}, {"slip_gain": 0.0},
                                 {"slip_speed_floor": -1.0}])  # fmt: skip
def test_bad_traction_settings_are_refused_naming_the_option(bad):
    with pytest.raises(ValueError, match=next(iter(bad))):
        gym.make(ENV_ID, course="flat", **bad)
