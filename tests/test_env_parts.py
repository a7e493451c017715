"""CourseFollowing-v0's parts: the observation blocks (their tables, structure and mirror maps),
the action types, the reward terms and their weights, and the task driven without the
environment."""

from __future__ import annotations

import itertools
import math

import gymnasium as gym
import numpy as np
import pytest

import skidsteer_env  # noqa: F401  (registers the environment)
from skidsteer_env.control.navigator import Navigator
from skidsteer_env.control.path import Path
from skidsteer_env.envs import ENV_ID, course_following, observations, rewards
from skidsteer_env.envs.actions import ACTION_CLASSES, ResidualAction, make_action_type
from skidsteer_env.envs.options import ACTION_TYPES, RewardWeights
from skidsteer_env.envs.task import CourseTask
from skidsteer_env.sim import Simulator
from skidsteer_env.vehicle.drive import DriveCommand
from skidsteer_env.wheels import WHEELS

EXTRAS = observations.OBSERVATION_EXTRAS


def test_the_docstring_tables_are_the_blocks_and_terms_themselves():
    """The observation and reward tables of the environment's docstring are made from the
    blocks and the term functions (a renamed block or a changed scale fails here)."""
    doc = course_following.__doc__
    optional = (*ResidualAction.blocks, *(observations.extra_block(n, 2, (1, 0)) for n in EXTRAS))
    assert observations.table(observations.SENSED_BLOCKS) in doc
    assert observations.table(optional, start=None) in doc
    assert rewards.table() in doc
    assert set(ACTION_TYPES) == set(ACTION_CLASSES)


@pytest.mark.parametrize("action_type", ACTION_TYPES)
def test_structure_and_mirror_maps_follow_the_blocks(action_type):
    """For every set of extras in every order: the structure adds up to the observation
    space, in the blocks' order; the mirror maps are an involution that swaps left and right
    wheels and actions, and changes the sign of the lateral quantities alone."""
    n_act = ACTION_CLASSES[action_type].size
    for k in range(len(EXTRAS) + 1):
        for extras in itertools.permutations(EXTRAS, k):
            env = gym.make(ENV_ID, course="flat", action_type=action_type,
                           observation_extras=list(extras)).unwrapped  # fmt: skip
            structure = env.observation_structure
            assert structure == course_following.observation_structure(action_type, extras)
            assert sum(structure.values()) == env.observation_space.shape[0]
            assert list(structure)[10:] == ["navigator_torque"] * env.residual + list(extras)
            perm, sign, action_perm = env.mirror_maps()
            np.testing.assert_array_equal(perm[perm], np.arange(perm.size))
            np.testing.assert_array_equal(sign * sign[perm], 1.0)
            np.testing.assert_array_equal(action_perm[action_perm], np.arange(n_act))
            start = dict(zip(structure, np.cumsum([0, *structure.values()]), strict=False))
            wheels = start["wheel_speeds"] + np.arange(6)
            mirrored = [WHEELS.index({"L": "R", "R": "L"}[n[0]] + n[1]) for n in WHEELS]
            np.testing.assert_array_equal(perm[wheels], wheels[mirrored])
            negative = {"velocity": [1], "yaw_rate": [0], "attitude": [0], "attitude_rate": [0],
                        "cross_track": [0], "heading_error": [0], "look_ahead": range(1, 10, 2),
                        "error_integrals": [1]}  # fmt: skip
            expected = np.ones(perm.size)
            for name, local in negative.items():
                if name in start:
                    expected[start[name] + np.asarray(local)] = -1.0
            np.testing.assert_array_equal(sign, expected)
            if "previous_action" in start:
                at = start["previous_action"] + np.arange(n_act)
                np.testing.assert_array_equal(perm[at], at[action_perm])


@pytest.mark.parametrize("name", ACTION_TYPES)
def test_the_mirror_of_an_action_drives_the_mirrored_wheels(name):
    """Each action type: an action's torques on the wheels, as the motors get them (within
    the maximum), and the mirrored action's are the same torques on the mirrored wheels."""
    act, max_torque = make_action_type(name, residual_scale=0.3), 1500.0
    rng = np.random.default_rng(1)
    a = rng.uniform(-1.0, 1.0, act.size).astype(np.float32)
    if name == "residual":
        act.base_torque = np.array([1400.0, -200.0])  # the navigator's, for this state
        torque = act.wheel_torque(a, max_torque)
        sides = np.clip(act.base_torque + 0.3 * max_torque * a.astype(float), -1500, 1500)
        np.testing.assert_allclose(torque, WHEELS.sides(*sides))
        np.testing.assert_array_equal(act.wheel_torque(np.zeros(2), max_torque),
                                      WHEELS.sides(*act.base_torque))  # fmt: skip
        act.base_torque = act.base_torque[::-1].copy()  # the mirrored state's navigator
    else:
        torque = act.wheel_torque(a, max_torque)
        expected = a.astype(float) * max_torque
        np.testing.assert_allclose(torque, WHEELS.sides(*expected) if act.size == 2 else expected)
    mirrored = [WHEELS.index({"L": "R", "R": "L"}[n[0]] + n[1]) for n in WHEELS]
    np.testing.assert_array_equal(act.wheel_torque(a[list(act.swap)], max_torque),
                                  torque[mirrored])  # fmt: skip
    assert act.space.shape == (act.size,) and np.all(np.abs(torque) <= max_torque)


def _terms(weights: dict) -> list[dict]:
    env = gym.make(ENV_ID, course="munson", max_distance=100.0, reward=weights)
    env.reset(seed=3)
    rng = np.random.default_rng(0)
    out = []
    for _ in range(25):
        _, reward, *_, info = env.step(rng.uniform(-1, 1, 2).astype(np.float32))
        assert reward == pytest.approx(sum(info["reward_terms"].values()), abs=1e-12)
        out.append(info["reward_terms"])
    env.close()
    return out


def test_each_reward_term_scales_with_the_weight_of_its_name():
    """The same drive with each term's weight multiplied by a factor of its own: each term
    is multiplied by its factor, and no other (the weights do not change the drive)."""
    names = [n for n in rewards.REWARD_TERMS if n != "terminal"]
    base = dict.fromkeys(names, 0.5)
    factor = {n: 2.0 + k for k, n in enumerate(names)}
    before, after = _terms(base), _terms({n: base[n] * factor[n] for n in names})
    assert any(abs(t["attitude"]) + abs(t["energy"]) > 0 for t in before)
    for old, new in zip(before, after, strict=True):
        assert list(new) == list(rewards.REWARD_TERMS)
        for n in names:
            assert new[n] == pytest.approx(old[n] * factor[n], rel=1e-12, abs=1e-15)


def _drive(prototype, torque_of, time_limit: float) -> tuple[CourseTask, list, float]:
    """The navigator's task on a 30 m straight, driven without the environment by
    ``torque_of(navigator, state)`` at about 20 Hz: the task, its step outcomes, the step
    time (s)."""
    path = Path(np.c_[np.linspace(0.0, 60.0, 61), np.zeros(61)])
    navigator = Navigator(path, prototype, speed=4.0)
    weights = RewardWeights()
    outs = []
    with Simulator(prototype) as sim:
        sim.reset()
        task = CourseTask(navigator, 4.0, 30.0, time_limit, weights)
        task.start(sim.state)
        substeps = round(0.05 / sim.dt)
        previous = np.zeros(2, dtype=np.float32)
        while not outs or not (outs[-1].terminated or outs[-1].truncated):
            sim.step(DriveCommand(wheel_torque=torque_of(navigator, sim.state)), substeps)
            outs.append(task.step(sim, previous, previous, substeps * sim.dt))
    return task, outs, substeps * sim.dt


def test_the_task_judges_a_drive_without_the_environment(prototype):
    """The navigator driving 30 m: completed, the terminal reward +w, progress to the end and
    the terms adding up to each reward; standing still instead is truncated at the time
    limit, with no terminal reward and no progress earned."""
    task, outs, _ = _drive(prototype, lambda nav, st: nav.command(st, 0.05).wheel_torque, 60.0)
    last = outs[-1]
    assert last.reason == "completed" and last.terminated and not last.truncated
    assert last.terms["terminal"] == RewardWeights().terminal
    assert task.errors.s >= 29.5 and task.bus_energy_j > 0.0
    assert all(o.reward == sum(o.terms.values()) for o in outs)
    assert sum(o.terms["progress"] for o in outs) > 0.5 * len(outs)
    task, outs, dt = _drive(prototype, lambda nav, st: np.zeros(6), 2.0)
    assert outs[-1].reason == "time limit" and outs[-1].truncated
    assert outs[-1].terms["terminal"] == 0.0 and len(outs) == math.ceil(2.0 / dt)
    assert abs(task.errors.s) < 0.05 and sum(o.terms["progress"] for o in outs) < 0.05
    assert math.isclose(task.speed_target, 4.0)


@pytest.mark.parametrize("size", [2, 6, 9])
def test_the_squared_action_change_is_numpys_float32_sum(size):
    """The action-rate measure sums in float32 as numpy does, to the last bit (compiled below
    8 entries, numpy's own pairwise sum above)."""
    from skidsteer_env.envs.task import squared_change

    rng = np.random.default_rng(size)
    for _ in range(2000):
        a, b = (rng.uniform(-1.0, 1.0, size).astype(np.float32) for _ in range(2))
        expected = float(np.add.reduce((a - b) ** 2))
        assert np.float64(squared_change(a, b)).tobytes() == np.float64(expected).tobytes()
    twice = np.repeat(a, 2)[::2]  # a strided view takes numpy's path
    assert squared_change(twice, a) == 0.0


def test_the_reward_gives_each_term_its_own_weight():
    """The reward's one compiled call gives every term what the term's Python function of its
    name gives with the weight of its name, to the last bit (signed zeros too), in the order
    of REWARD_TERMS."""
    rng = np.random.default_rng(3)
    names = list(rewards.TERMS)
    weights = RewardWeights(**{n: float(k + 1) for k, n in enumerate(names)})
    reward = rewards.Reward(weights)
    for _ in range(300):
        values = rng.uniform(-1.0, 1.0, 8) * rng.choice([0.0, -0.0, 1.0], 8, p=[0.1, 0.1, 0.8])
        m = rewards.StepMeasures(*values.tolist())
        m = m._replace(planned=abs(m.planned) + 0.1, roll=4.0 * m.roll)
        terms = reward(m, "completed")
        assert list(terms) == list(rewards.REWARD_TERMS)
        for k, n in enumerate(names):
            expected = rewards.TERMS[n].py_func(k + 1.0, m)
            assert np.float64(terms[n]).tobytes() == np.float64(expected).tobytes(), (n, m)
        assert terms["terminal"] == weights.terminal
