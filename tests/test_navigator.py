"""The waypoint navigator (baseline driver) follows a path with a curve at the user's speed."""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
import pytest

from skidsteer_env.config import load_vehicle
from skidsteer_env.config.navigator import NavigatorConfig
from skidsteer_env.control.navigator import Navigator
from skidsteer_env.control.path import Path
from skidsteer_env.sim import Simulator
from skidsteer_env.vehicle.drive import DriveCommand
from skidsteer_env.wheels import WHEELS


def _l_path() -> Path:
    """30 m straight, a 20 m radius quarter turn to the left, 50 m straight."""
    th = np.linspace(0.0, math.pi / 2, 40)
    return Path(
        np.vstack(
            [
                np.c_[np.linspace(0, 30, 31), np.zeros(31)],
                np.c_[30 + 20 * np.sin(th), 20 - 20 * np.cos(th)],
                np.c_[np.full(50, 50.0), 20 + np.linspace(1, 50, 50)],
            ]
        )
    )


def test_path_projection_and_lateral_sign():
    path = _l_path()
    p = path.project(10.0, 1.5)
    assert p.s == pytest.approx(10.0)
    assert p.lateral == pytest.approx(1.5)  # left of the path is positive
    assert path.project(10.0, -2.0).lateral == pytest.approx(-2.0)
    assert path.length == pytest.approx(30 + 20 * math.pi / 2 + 50, rel=1e-3)


def test_points_along_the_path_lie_on_it_at_their_arc_length():
    path = _l_path()
    s = np.array([-5.0, 0.0, 10.0, 30.0 + 10 * math.pi, path.length, path.length + 9.0])
    pts = path.points_at(s)
    np.testing.assert_allclose(pts[:3], [[0, 0], [0, 0], [10, 0]], atol=1e-9)
    for point, arc in zip(pts, np.clip(s, 0, path.length), strict=True):
        proj = path.project(*point)
        assert proj.s == pytest.approx(arc, abs=1e-6) and abs(proj.lateral) < 1e-9
    np.testing.assert_allclose(pts[-1], path.points[-1], atol=1e-9)  # clamped at the end


def test_the_look_ahead_and_the_windowed_projection_agree_with_the_plain_ones():
    path = _l_path()
    ahead = np.array([5.0, 10.0, 15.0, 20.0, 25.0])
    for s, x, y in ((0.0, 0.5, -0.3), (28.0, 27.0, 1.0), (path.length - 7.0, 3.0, 4.0)):
        expected = path.points_at(s + ahead) - np.array([x, y])
        assert np.array_equal(path.points_in_frame(s, ahead, x, y, 0.0), expected.ravel())
        turned = expected @ np.array([[0.0, -1.0], [1.0, 0.0]])  # a frame facing +y
        in_frame = path.points_in_frame(s, ahead, x, y, 0.5 * math.pi)
        np.testing.assert_allclose(in_frame, turned.ravel(), rtol=0.0, atol=1e-12)
        point = path.points_at(np.array([s]))[0] + [0.2, -0.1]
        near, full = path.project(*point, s_hint=s), path.project(*point)
        assert (near.s, near.lateral, near.index) == (full.s, full.lateral, full.index)
    # a hint keeps the search near it: from the far end, the start of the path is out of reach
    assert path.project(0.0, 0.0, s_hint=path.length).s > path.length - 60.0


@pytest.mark.parametrize(("speed", "rms_bound"), [(5.0, 0.15), (10.0, 0.35)])
def test_navigator_tracks_a_curve_smoothly(speed, rms_bound):
    path = _l_path()
    with Simulator() as sim:
        nav = Navigator(path, sim.cfg, speed=speed)
        sim.reset()
        every = round(1.0 / (nav.cfg.control_rate * sim.dt))
        errors, torques = [], []

        def controller(s):
            cmd = nav(s)
            errors.append(nav.errors.cross_track)
            torques.append(WHEELS.side_values(cmd.wheel_torque))
            return cmd

        sim.run(60.0, controller, control_every=every, stop=lambda s: nav.done)
    assert nav.done
    e = np.array(errors)
    assert np.sqrt(np.mean(e**2)) < rms_bound
    assert np.abs(e).max() < 3 * rms_bound
    # no chatter: the steering (differential) torque moves smoothly, without step-to-step jumps
    # and with a total variation of a few swings of its range, not a saw tooth
    diff = np.diff([left - right for left, right in torques])
    span = np.ptp([left - right for left, right in torques])
    assert np.abs(diff).max() < 0.25 * span
    assert np.abs(diff).sum() < 8.0 * span


def test_navigator_refuses_a_bad_speed(prototype):
    with pytest.raises(ValueError, match="speed"):
        Navigator(_l_path(), prototype, speed=-1.0)


def test_navigator_on_a_closed_loop_starts_at_the_start(prototype):
    """A closed course ends where it starts: the navigator must not take the start for the
    finish (the projection begins at the path start)."""
    th = np.linspace(0.0, 2 * math.pi, 200)
    loop = Path(np.c_[30 * np.sin(th), 30 - 30 * np.cos(th)])
    nav = Navigator(loop, prototype, speed=5.0)
    with Simulator(prototype) as sim:
        sim.reset(x=-0.3)  # a little behind the start line, i.e. at the very end of the lap
        nav.command(sim.state, 0.1)
    assert nav.errors.s < 1.0
    assert not nav.done


def test_locate_follows_the_vehicle_along_a_path_that_comes_back(prototype):
    """A hairpin, 100 m out and 100 m back 4 m beside: a point 1.5 m off the outward leg is
    2.5 m off the return leg. Located step by step along the way (the search moves on with
    each place found), it lies on the return leg; the plain projection puts it on the first."""
    out = np.c_[np.linspace(0.0, 100.0, 101), np.zeros(101)]
    back = np.c_[np.linspace(100.0, 0.0, 101), np.full(101, 4.0)]
    path = Path(np.vstack([out, back]))
    nav = Navigator(path, prototype, speed=5.0)
    for x, y in [*out[::5], *back[:71:5]]:  # the way, to 30 m from the end
        nav.locate(float(x), float(y))
    on_the_way_back = nav.locate(30.0, 1.5)
    assert on_the_way_back.s == pytest.approx(100.0 + 4.0 + 70.0)
    assert on_the_way_back.lateral == pytest.approx(2.5)  # left of the return leg
    assert path.project(30.0, 1.5).s == pytest.approx(30.0)


def _state(v: float, yaw_rate: float, left: float, right: float) -> SimpleNamespace:
    """A vehicle state with forward speed ``v`` (m/s), ``yaw_rate`` (rad/s) and the wheels of
    each side turning at the surface speeds ``left``, ``right`` (m/s)."""
    radius = load_vehicle("prototype").tire.radius
    wheels = np.where(WHEELS.left, left, right) / radius
    body_velocity, body_rates = np.array([v, 0.0, 0.0]), np.array([0.0, 0.0, yaw_rate])
    return SimpleNamespace(velocity_body=body_velocity, omega_body=body_rates, wheel_speed=wheels)


def test_traction_control_cuts_only_a_side_that_slips_past_its_limit(prototype):
    cfg = NavigatorConfig(slip_limit=0.5, slip_speed_floor=2.0, slip_gain=0.2)
    nav = Navigator(_l_path(), prototype, cfg, speed=5.0)
    top = nav.max_torque
    drive = np.array([0.5, 0.5]) * top
    # driving at 4 m/s: slip speed allowed 0.5 / 0.5 x 4 + 2 = 6 m/s; the left side slips 8
    out = nav.traction_limited(drive, _state(4.0, 0.0, 12.0, 4.0))
    np.testing.assert_allclose(out, [0.5 * top - 0.2 * top * 2.0, 0.5 * top])
    # a gross spin cuts the side to zero, never to a reverse torque
    np.testing.assert_allclose(nav.traction_limited(drive, _state(4.0, 0.0, 30.0, 4.0)),
                               [0.0, 0.5 * top])  # fmt: skip
    # braking at 5 m/s: a wheel skid of 0.5 x 5 + 2 = 4.5 m/s is allowed; locked wheels slip 5
    brake = np.array([-0.5, -0.5]) * top
    np.testing.assert_allclose(nav.traction_limited(brake, _state(5.0, 0.0, 0.0, 5.0)),
                               [-0.5 * top + 0.2 * top * 0.5, -0.5 * top])  # fmt: skip
    # a torque against the slip reduces it and is left alone
    np.testing.assert_allclose(nav.traction_limited(brake, _state(4.0, 0.0, 12.0, 4.0)), brake)
    # the side's own ground speed counts: turning left at 0.5 rad/s the right side moves faster
    half_track = 0.5 * nav.track
    turning = _state(4.0, 0.5, 4.0 - 0.5 * half_track, 4.0 + 0.5 * half_track + 5.0)
    np.testing.assert_allclose(nav.traction_limited(drive, turning), drive)
    # mirror image: the sides swap
    mirrored = nav.traction_limited(drive[::-1], _state(4.0, 0.0, 4.0, 12.0))
    np.testing.assert_allclose(mirrored, out[::-1])


def test_traction_control_saves_the_energy_a_clay_launch_spins_away(prototype):
    """From rest on clay the paper's navigator asks for more torque than the soil carries and
    its wheels spin near slip 1; traction control drives on with far less wheel work per metre."""
    path = Path(np.c_[np.linspace(0, 200, 201), np.zeros(201)])
    result = {}
    for limit in (None, 0.5):
        with Simulator(prototype, terrain="clay", overrides={"power": None}) as sim:
            nav = Navigator(path, sim.cfg, NavigatorConfig(slip_limit=limit), speed=6.0)
            sim.reset()
            every = round(1.0 / (nav.cfg.control_rate * sim.dt))
            work, slips = [0.0], []

            def controller(s, nav=nav, work=work, slips=slips, dt=every * sim.dt):
                cmd = nav(s)
                work[0] += float(np.dot(cmd.wheel_torque, s.state.wheel_speed)) * dt
                surface = s.state.wheel_speed.max() * s.cfg.tire.radius
                if s.time > 1.0:
                    slips.append(1.0 - s.state.velocity_body[0] / surface)
                return cmd

            sim.run(8.0, controller, control_every=every)
            x = float(sim.state.position[0])
            result[limit] = (work[0] / x, float(np.mean(slips)), x)
    (free_work, free_slip, free_x), (tc_work, tc_slip, tc_x) = result[None], result[0.5]
    assert free_slip > 0.3 and tc_slip < 0.75 * free_slip
    assert tc_work < 0.5 * free_work  # J per m of wheel work
    assert tc_x > 0.7 * free_x  # it still drives off


def _turning(nav: Navigator, moment: float) -> None:
    """Set the navigator's last torques to those asking the yaw ``moment`` (N m) of the wheels."""
    side = moment * 2.0 / nav.track * nav.radius / 3.0
    nav._torque = np.array([-0.5 * side, 0.5 * side])


def test_turning_adaptation_learns_the_resistance_the_ground_shows(prototype):
    """The feed-forward's scale converges to the yaw moment the ground took (applied less I
    dr/dt) over the tire model's, holds on a straight and stays within its bounds."""
    dt, v = 0.05, 4.0

    def settle(ground_share: float, yaw_accel: float = 0.0, r0: float = 0.3) -> float:
        nav = Navigator(_l_path(), prototype, NavigatorConfig(turning_adaptation=0.2), speed=5.0)
        r = r0
        for _ in range(200):  # 10 s, 50 time constants
            nav.adapt_turning(r, v, dt)
            r_next = r + yaw_accel * dt
            resisted = ground_share * nav.turning_resistance(r_next, v)
            _turning(nav, resisted + nav.yaw_inertia * yaw_accel)
            r = r_next
        return nav.turning_scale

    assert settle(0.5) == pytest.approx(0.5, rel=1e-3)
    # the moment that went into yaw acceleration is not resistance
    assert settle(0.8, yaw_accel=0.02, r0=0.2) == pytest.approx(0.8, rel=0.02)
    lo, hi = Navigator.ADAPTATION_BOUNDS
    assert settle(0.0) == pytest.approx(lo) and settle(3.0) == pytest.approx(hi)
    # a turn too small to tell resistance from noise teaches nothing
    assert settle(0.5, r0=1e-4) == 1.0


@pytest.mark.slow("three 14 s drives on a plane")
@pytest.mark.parametrize("terrain", ["asphalt", "sandy-loam", "clay"])
def test_turning_adaptation_brings_the_yaw_rate_to_its_target_on_each_ground(prototype, terrain):
    """A 0.1 rad/s yaw-rate step at 4 m/s on a plane: the feed-forward models tires on hard
    ground, which on soft soil over-asks (on clay the rate settles at several times its
    target without adaptation); adapted, the loop settles at its target on every ground."""
    path = Path(np.c_[np.linspace(0, 200, 201), np.zeros(201)])
    step_at, target = 8.0, 0.1
    with Simulator(prototype, terrain=terrain, overrides={"power": None}) as sim:
        nav = Navigator(path, sim.cfg, NavigatorConfig(turning_adaptation=0.2), speed=4.0)
        sim.reset()
        every = round(1.0 / (nav.cfg.control_rate * sim.dt))
        rates = []

        def controller(s, nav=nav, rates=rates, dt=every * sim.dt):
            r_ref = target if s.time >= step_at else 0.0
            torque = nav.rate_loops(s.state, r_ref, 4.0, dt)
            if s.time >= step_at + 4.0:
                rates.append(float(s.state.omega_body[2]))
            return DriveCommand.sides(float(torque[0]), float(torque[1]))

        sim.run(step_at + 6.0, controller, control_every=every)
    assert np.mean(rates) == pytest.approx(target, rel=0.1)
