"""Whole-vehicle physics on PyBullet: equilibrium, symmetry, holding on a slope, coast-down,
skid-turn roll direction, determinism and time-step convergence."""

from __future__ import annotations

import math

import numpy as np
import pybullet as pb
import pytest

from skidsteer_env.config import SimConfig, with_overrides
from skidsteer_env.scenarios import ScenarioOptions, run_scenario
from skidsteer_env.sim import Simulator
from skidsteer_env.terrain.surface import PlaneSurface
from skidsteer_env.vehicle.drive import DriveCommand
from skidsteer_env.wheels import WHEELS


def test_multibody_carries_the_configured_inertias(prototype):
    with Simulator(prototype) as sim:
        body, cid = sim.body.body, sim.client
        info = pb.getDynamicsInfo(body, -1, physicsClientId=cid)
        assert info[0] == pytest.approx(prototype.chassis.mass)
        np.testing.assert_allclose(info[2], prototype.chassis.inertia)
        # the wheel spins with its motor rotor reflected through the hub gear: J + J_r G^2
        rotor = prototype.power.motor.rotor_inertia_kg_m2 * prototype.drive.gear_ratio**2
        for link in sim.body.wheel_joints:
            info = pb.getDynamicsInfo(body, link, physicsClientId=cid)
            assert info[0] == pytest.approx(prototype.wheel.mass)
            assert info[2][1] == pytest.approx(prototype.wheel.spin_inertia + rotor)
        for link in sim.body.arm_joints:
            assert pb.getDynamicsInfo(body, link, physicsClientId=cid)[0] == prototype.roadarm.mass


def test_wheels_sit_at_their_design_positions(prototype):
    with Simulator(prototype) as sim:
        centres = sim.substep_state.centre - sim.state.position
        np.testing.assert_allclose(centres, sim.body.wheel_centres, atol=1e-9)


def test_free_body_is_not_dragged_by_pybullet_damping(prototype):
    """PyBullet's default damping (0.04) would slow a coasting body; ours is zero."""
    with Simulator(prototype, SimConfig(gravity=0.0)) as sim:
        sim.reset()
        body, cid = sim.body.body, sim.client
        pb.resetBasePositionAndOrientation(body, [0, 0, 5.0], [0, 0, 0, 1], physicsClientId=cid)
        pb.resetBaseVelocity(body, [3.0, 0, 0], [0, 0, 0], physicsClientId=cid)
        for _ in range(250):
            pb.stepSimulation(physicsClientId=cid)
        lin, ang = pb.getBaseVelocity(body, physicsClientId=cid)
        assert lin[0] == pytest.approx(3.0, rel=1e-6)


def test_static_equilibrium_loads_sum_to_weight():
    result = run_scenario("settle")
    s = result.summary
    assert s["at_rest"]
    assert abs(s["total_normal_load_n"] - s["weight_n"]) / s["weight_n"] < 0.005
    # left-right symmetric vehicle: mirror wheels carry the same load
    loads = s["wheel_normal_load_n"]
    for left, right in (("LF", "RF"), ("LM", "RM"), ("LR", "RR")):
        assert loads[left] == pytest.approx(loads[right], rel=1e-3)


def test_equal_torques_drive_straight(prototype):
    with Simulator(prototype) as sim:
        sim.reset()
        sim.run(4.0, DriveCommand.sides(2500.0, 2500.0))
        s = sim.state
        assert s.position[0] > 5.0
        assert abs(s.position[1]) < 1e-3 * s.position[0]
        assert abs(math.degrees(s.rpy[2])) < 0.05


def test_braked_vehicle_holds_on_a_ten_percent_slope(prototype):
    with Simulator(prototype, terrain=PlaneSurface(grade=0.10)) as sim:
        sim.reset()
        brake = DriveCommand(brake_torque=prototype.drive.max_brake_torque)
        # the suspension takes the slope's load distribution in ~10 s (roadarms turn ~0.2 deg
        # while the locked wheels' treads take up the shift), then the vehicle stands
        sim.run(12.0, brake)
        x0 = sim.state.position.copy()
        sim.run(10.0, brake)
        creep = np.linalg.norm(sim.state.position - x0)
        assert creep < 1e-3  # m in 10 s
        assert np.linalg.norm(sim.state.velocity_body) < 1e-3
        # the slope is really there: the tires hold the downhill weight component
        fx = sim.tire_out.fx.sum()
        weight_along = prototype.total_mass * 9.81 * math.sin(math.atan(0.10))
        assert fx == pytest.approx(weight_along, rel=0.02)


def test_coast_down_matches_rolling_resistance_and_drag(prototype):
    """Deceleration = (f_r sum Fz + drag) / (m + sum J / r^2) (PHYSICS.md sections 2, 3)."""
    v0 = 15.0
    with Simulator(prototype) as sim:
        sim.reset(speed=v0)
        sim.run(1.0, DriveCommand())
        v1 = sim.state.speed
        sim.run(4.0, DriveCommand())
        v2 = sim.state.speed
        spin = [
            pb.getDynamicsInfo(sim.body.body, j, physicsClientId=sim.client)[2][1]
            for j in sim.body.wheel_joints
        ]
    decel = (v1 - v2) / 4.0
    v_mean = 0.5 * (v1 + v2)
    m = prototype.total_mass
    r = prototype.tire.radius - m * 9.81 / 6 / prototype.tire.radial_stiffness / 3
    inertia = sum(spin) / r**2  # wheels with their reflected motor rotors
    drag = 0.5 * prototype.aero.air_density * prototype.aero.cd_a * v_mean**2
    expected = (prototype.tire.rolling_resistance * m * 9.81 + drag) / (m + inertia)
    assert decel == pytest.approx(expected, rel=0.05)
    # and without drag and rolling resistance the vehicle would barely slow down
    assert decel > 0.5 * expected


def _skid_roll(cfg) -> float:
    opts = ScenarioOptions(vehicle=cfg, params={"duration": 4.0})
    return run_scenario("skid-turn", opts).summary["mean_roll_deg"]


def _jacking_roll_sign(cfg) -> float:
    """Roll sign the roadarm geometry implies for a clockwise spin: a forward tire force
    compresses a leading arm and extends a trailing one (hub motors on the arms); the left
    wheels push forward, the right ones backward; positive roll lifts the left side."""
    lift = 0.0
    for name in WHEELS.names:
        force = 1.0 if name.startswith("L") else -1.0
        extends = 1.0 if cfg.roadarms[name].orientation == "trailing" else -1.0
        lift += (1.0 if name.startswith("L") else -1.0) * extends * force
    return math.copysign(1.0, lift)


def test_skid_turn_rolls_the_way_the_roadarms_imply(prototype):
    roll = _skid_roll(prototype)
    assert math.copysign(1.0, roll) == _jacking_roll_sign(prototype)
    assert abs(roll) > 1.0
    mirrored = with_overrides(prototype, _mirror_arms(prototype))
    roll_m = _skid_roll(mirrored)
    assert (
        math.copysign(1.0, roll_m) == _jacking_roll_sign(mirrored) == -_jacking_roll_sign(prototype)
    )


def _mirror_arms(cfg) -> dict:
    """Leading <-> trailing on every arm, keeping the wheel centres where they are."""
    out = {}
    for n, a in cfg.roadarms.items():
        ang = math.radians(a.design_angle)
        sign = 1.0 if a.orientation == "leading" else -1.0
        wheel_x = a.pivot[0] + sign * a.length * math.cos(ang)
        new_pivot_x = 2 * wheel_x - a.pivot[0]
        strut_arm_x = a.pivot[0] + sign * a.strut_arm_point * math.cos(ang)
        new_strut_x = new_pivot_x - sign * a.strut_arm_point * math.cos(ang)
        top = list(a.strut_chassis_point)
        top[0] = top[0] - strut_arm_x + new_strut_x
        out[f"roadarms.{n}.orientation"] = "trailing" if sign > 0 else "leading"
        out[f"roadarms.{n}.pivot"] = [new_pivot_x, a.pivot[1], a.pivot[2]]
        out[f"roadarms.{n}.strut_chassis_point"] = top
    return out


def test_same_seed_same_signals():
    opts = ScenarioOptions(params={"duration": 2.0})
    a = run_scenario("skid-turn", opts).signals
    b = run_scenario("skid-turn", opts).signals
    assert a.keys() == b.keys()
    for key in a:
        np.testing.assert_array_equal(a[key], b[key])


def test_default_time_step_is_converged():
    """Halving the default time step changes the skid-turn summary by less than 2%.

    Per-motor torques are compared against the mean motor torque (a motor carrying almost
    nothing would make a relative error meaningless)."""
    summaries = []
    for dt in (SimConfig().time_step, SimConfig().time_step / 2):
        opts = ScenarioOptions(sim=SimConfig(time_step=dt))
        summaries.append(run_scenario("skid-turn", opts).summary)
    a, b = summaries
    assert a["yaw_total_deg"] == pytest.approx(b["yaw_total_deg"], rel=0.02)
    assert a["max_roll_deg"] == pytest.approx(b["max_roll_deg"], rel=0.02)
    scale = np.mean([abs(b["motors"][w]["mean_torque_nm"]) for w in WHEELS.names])
    for w in WHEELS.names:
        ta, tb = a["motors"][w]["mean_torque_nm"], b["motors"][w]["mean_torque_nm"]
        assert abs(ta - tb) < 0.02 * scale
        sa, sb = a["motors"][w]["mean_speed_rad_s"], b["motors"][w]["mean_speed_rad_s"]
        assert sa == pytest.approx(sb, rel=0.02)


def test_a_new_ground_is_what_the_wheels_stand_on():
    """A flat plane answers the wheels' query once per ground: after set_terrain the tires
    stand on the new plane (its height under every wheel, the vehicle resting at ride height
    over it), not on the answer kept from the old one."""
    with Simulator("prototype") as sim:
        sim.reset()
        sim.run(0.1, DriveCommand())
        assert np.all(sim.substep_state.ground_height == 0.0)
        sim.set_terrain(PlaneSurface(z0=0.5))
        sim.reset()
        sim.run(0.5, DriveCommand())
        assert np.all(sim.substep_state.ground_height == 0.5)
        assert np.all(sim.tire_loads > 0.0)
        assert abs(sim.state.velocity_body[2]) < 0.5  # resting on it, not falling through


def test_wheel_kinematics_match_pybullet_link_states():
    """The chain kinematics the hot path uses agree with PyBullet's own forward kinematics while
    the vehicle rolls, pitches, yaws and works its suspension over rough ground."""
    from skidsteer_env.courses import load_course
    from skidsteer_env.scenarios.course_run import course_terrain

    course = load_course("churchville-b").stretch(60.0)
    sim = Simulator("prototype", terrain=course_terrain(course, None))
    x, y, yaw = course.start_pose()
    sim.reset(x=x, y=y, yaw=yaw)
    sim.run(3.0, DriveCommand.sides(2500.0, 1500.0))
    worst = 0.0
    for _ in range(20):
        sim.step(DriveCommand.sides(2500.0, 1500.0), 5)
        sim._query()
        st = sim.substep_state
        links = pb.getLinkStates(
            sim.body.body,
            sim._wheels,
            computeLinkVelocity=1,
            computeForwardKinematics=1,
            physicsClientId=sim.client,
        )
        for i, ln in enumerate(links):
            worst = max(worst, float(np.max(np.abs(np.array(ln[0]) - st.centre[i]))),
                        float(np.max(np.abs(np.array(ln[6]) - st.wheel_velocity[i]))),
                        float(np.max(np.abs(np.array(ln[7]) - st.wheel_omega[i]))))  # fmt: skip
    assert np.ptp(sim.state.arm_rate) > 0.01 and abs(sim.state.omega_body[2]) > 0.01
    sim.close()
    assert worst < 1e-9
