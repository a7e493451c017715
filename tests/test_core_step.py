"""The fused core step (skidsteer_env.core_step) is the element loop, bit for bit: every
recorded signal and the energy books of a run are those of the same run through the force
elements one by one, on each path the fused kernel has (speed loop, fixed torques, braking with
regeneration and the friction brakes' fade, soft soil, no power system)."""

from __future__ import annotations

import numpy as np
import pytest

from skidsteer_env import core_step
from skidsteer_env.scenarios import ScenarioOptions, run_scenario
from skidsteer_env.sim import Simulator
from skidsteer_env.vehicle.drive import DriveCommand

CASES = {
    "skid turn (speed loop)": ("skid-turn", None, {"duration": 1.5}, {}),
    "accel (fixed torques)": ("accel", None, {"speed": 6.0, "duration": 3.0}, {}),
    "brake (regeneration, fade)": ("brake", None, {"speed": 4.0}, {}),
    "accel on sand (soil tables)": ("accel", "sand", {"speed": 4.0, "duration": 2.0}, {}),
    "accel without power system": ("accel", None, {"speed": 6.0, "duration": 2.0},
                                   {"power": None}),
}  # fmt: skip


def _run(case, element_loop: bool, monkeypatch) -> tuple[dict, dict]:
    name, terrain, params, overrides = CASES[case]
    with monkeypatch.context() as m:
        if element_loop:
            m.setattr(core_step.CoreStep, "of", classmethod(lambda cls, *args: None))
        opts = ScenarioOptions(terrain=terrain, params=params, overrides=overrides or None)
        result = run_scenario(name, opts)
    return result.signals, result.summary["energy"]


@pytest.mark.parametrize("case", sorted(CASES))
def test_fused_core_step_is_the_element_loop_bit_for_bit(case, monkeypatch):
    fused, fused_energy = _run(case, False, monkeypatch)
    loop, loop_energy = _run(case, True, monkeypatch)
    assert list(fused) == list(loop)
    changed = [k for k in loop if not np.array_equal(fused[k], loop[k], equal_nan=True)]
    assert changed == []
    assert fused_energy == loop_energy


def test_the_fused_step_runs_where_only_core_elements_compute():
    with Simulator("prototype") as sim:
        assert sim._core is not None
    with Simulator("prototype", overrides={"effects.payload.mass_kg": 300.0}) as sim:
        assert sim._core is not None  # a configuring effect: folded into the parameters
    with Simulator("prototype", overrides={"effects.rolling_resistance.coefficient": 0.01}) as s:
        assert s._core is None  # an effect that computes: the element loop


def test_a_new_soil_under_the_wheels_reaches_the_fused_kernel():
    """Soft-soil tables set after the first substep are a new argument type of the kernel: the
    next substep must use them (the sinkage appears), not the call resolved for hard ground."""
    with Simulator("prototype") as sim:
        sim.reset()
        sim.run(0.2, DriveCommand.speeds(2.0, 2.0))
        assert float(np.max(sim.tire_out.sinkage)) == 0.0
        sim.set_terrain("sand")
        sim.reset()
        sim.run(0.5, DriveCommand.speeds(2.0, 2.0))
        assert float(np.min(sim.tire_out.sinkage)) > 1e-3


def test_the_read_by_address_keeps_pybullets_numbers():
    """The compiled read takes PyBullet's answers by address: the state records hold exactly
    the numbers PyBullet returned (position, velocity and applied torque of every joint, the
    base's pose and velocity), none taken from the wrong item of a row."""
    import pybullet as pb

    with Simulator("prototype") as sim:
        sim.reset(speed=3.0)
        sim.run(0.3, DriveCommand(brake_torque=3000.0))  # the friction brakes on
        body, cid = sim.body.body, sim.client
        pose, velocity = pb.getBasePositionAndOrientation(body, cid), pb.getBaseVelocity(body, cid)
        rows = pb.getJointStates(body, sim._joints, cid)
        sim._query()
        st = sim.st
        assert st.joints["position"].tolist() == [r[0] for r in rows]
        assert st.joints["velocity"].tolist() == [r[1] for r in rows]
        assert st.joints["applied_torque"].tolist() == [r[3] for r in rows]
        assert any(r[3] != 0.0 for r in rows)  # (the brakes hold: a torque to read)
        assert (st.com.tolist(), st.quat.tolist()) == (list(pose[0]), list(pose[1]))
        assert (st.lin.tolist(), st.ang.tolist()) == (list(velocity[0]), list(velocity[1]))


@pytest.mark.parametrize("terrain", [None, "sand"])
def test_the_fused_substeps_are_the_read_then_the_core_step(terrain):
    """The substeps run in one loop with the read and the core chain in one call are, bit for
    bit, substeps whose read and core chain are separate calls (the simulator's path where
    Python comes between them)."""
    command = DriveCommand.speeds(9.0, 6.0)
    runs = []
    for fused in (True, False):
        with Simulator("prototype", terrain=terrain) as sim:
            sim.reset(speed=2.0)
            sim._fused = fused
            state = sim.step(command, 250)
            runs.append((state, sim.tire_out.fz.copy(), sim.energy()))
    (a, fz_a, energy_a), (b, fz_b, energy_b) = runs
    for name in ("position", "rotation", "velocity_body", "omega_body", "wheel_speed"):
        assert getattr(a, name).tobytes() == getattr(b, name).tobytes(), name
    assert fz_a.tobytes() == fz_b.tobytes()
    assert energy_a == energy_b


@pytest.mark.parametrize("overrides", [None, {"effects.rolling_resistance.coefficient": 0.01}])
def test_pybullets_lists_hold_the_loads(overrides):
    """The lists the loads' PyBullet calls take (refilled in place by the compiled assembly,
    on the fused path and in the element loop) hold exactly the summed loads: each point
    force and its point, and the joint torques."""
    with Simulator("prototype", terrain="sand", overrides=overrides) as sim:
        sim.reset(speed=2.0)
        sim.run(0.2, DriveCommand.speeds(8.0, 5.0))
        loads = sim.loads
        n = int(loads.data["n_forces"])
        assert (sim._core is None) == (overrides is not None)
        assert loads._force_rows == loads.pairs[:n, 0].tolist()
        assert loads._point_rows == loads.pairs[:n, 1].tolist()
        assert loads._torque_row == loads.joint_total.tolist()
        assert any(f != 0.0 for row in loads._force_rows for f in row)
