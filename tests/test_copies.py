"""Copies of environments and simulators: refused while they hold a PyBullet world, real before;
and no simulator ever disconnects a world it does not own (a stale copy, a reused client id)."""

from __future__ import annotations

import copy
import gc
import pickle

import cloudpickle
import gymnasium as gym
import numpy as np
import pybullet as pb
import pytest

import skidsteer_env  # noqa: F401  (registers the environment)
from skidsteer_env.envs import ENV_ID
from skidsteer_env.sim import Simulator
from skidsteer_env.vehicle.drive import DriveCommand

SHORT = {"course": "flat", "max_distance": 40.0}
COPIES = {
    "deepcopy": copy.deepcopy,
    "copy": copy.copy,
    "pickle": pickle.dumps,
    "cloudpickle": cloudpickle.dumps,
}
PUSH = DriveCommand(wheel_torque=np.full(6, 500.0))


@pytest.mark.parametrize("how", list(COPIES))
def test_a_reset_environment_refuses_copies_and_keeps_stepping(how):
    env = gym.make(ENV_ID, **SHORT)
    env.reset(seed=3)
    with pytest.raises(TypeError, match="gym.make"):
        COPIES[how](env.unwrapped)
    if how != "copy":  # a shallow copy of a wrapper shares its env: nothing of ours is copied
        with pytest.raises(TypeError, match="cannot be copied or pickled"):
            COPIES[how](env)
    env.step(np.zeros(2, dtype=np.float32))
    assert pb.isConnected(env.unwrapped.sim.client)
    env.close()


def test_an_environment_without_a_world_copies_and_the_copy_is_its_own():
    """Before the first reset and after close an environment holds options only: its copies
    are real, and a copy's close leaves the original stepping."""
    env = gym.make(ENV_ID, **SHORT)
    twin = pickle.loads(pickle.dumps(env))
    other = copy.deepcopy(env)
    a, _ = env.reset(seed=5)
    b, _ = twin.reset(seed=5)
    np.testing.assert_array_equal(a, b)
    assert env.unwrapped.sim.client != twin.unwrapped.sim.client
    twin.close()
    other.close()
    env.step(np.zeros(2, dtype=np.float32))
    assert pb.isConnected(env.unwrapped.sim.client)
    env.close()
    pickle.dumps(env)


@pytest.mark.parametrize("how", list(COPIES))
def test_a_simulator_refuses_copies(how):
    sim = Simulator()
    with pytest.raises(TypeError, match="Simulator\\(sim.vehicle_cfg"):
        COPIES[how](sim)
    sim.close()


def test_a_stale_duplicate_never_disconnects_the_world_it_points_at():
    """An object that shares a simulator's client id (forged: copies are refused) closes
    nothing when it is garbage-collected, and the simulator steps on."""
    sim = Simulator()
    forged = object.__new__(Simulator)
    forged.__dict__.update(sim.__dict__)
    forged.close()
    del forged
    gc.collect()
    assert pb.isConnected(sim.client)
    sim.step(PUSH, 10)
    assert sim.time > 0.0
    sim.close()


def test_a_reused_client_id_is_not_disconnected_by_its_former_holder():
    """A world closed under its simulator (an outside ``pybullet.disconnect``) gives its id to
    the next simulator; the stale one's close and garbage collection leave the new one alone."""
    stale = Simulator()
    number = stale.client
    pb.disconnect(number)
    fresh = Simulator()
    assert fresh.client == number  # PyBullet hands the number out again
    stale.close()
    del stale
    gc.collect()
    assert pb.isConnected(fresh.client)
    fresh.step(PUSH, 10)
    fresh.close()
    assert not pb.isConnected(number)


def test_a_stale_environment_never_disconnects_the_one_that_reused_its_client_id():
    stale = gym.make(ENV_ID, **SHORT)
    stale.reset(seed=1)
    number = stale.unwrapped.sim.client
    pb.disconnect(number)  # its world closed under it
    fresh = gym.make(ENV_ID, **SHORT)
    fresh.reset(seed=1)
    assert fresh.unwrapped.sim.client == number
    stale.close()
    del stale
    gc.collect()
    fresh.step(np.zeros(2, dtype=np.float32))
    assert pb.isConnected(number)
    fresh.close()
