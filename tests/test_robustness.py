"""Non-finite input never reaches the physics, and a diverged state ends the episode or run as a
``numerical failure`` instead of crashing the process or running on with garbage; the next
reset is as reproducible as a fresh environment; vector-env worker failures name the env."""

from __future__ import annotations

import multiprocessing as mp

import gymnasium as gym
import numpy as np
import pytest

import skidsteer_env  # noqa: F401  (registers the environment)
from skidsteer_env.config import SimConfig
from skidsteer_env.courses import COURSE_IDS
from skidsteer_env.envs import ENV_ID
from skidsteer_env.errors import NumericalFailure
from skidsteer_env.health import state_problem
from skidsteer_env.scenarios import ScenarioOptions, run_scenario
from skidsteer_env.vehicle.drive import DriveCommand

STRETCH_M = 40.0
STEPS = 25
SEED = 3


def _make(course: str):
    return gym.make(ENV_ID, course=course, max_distance=STRETCH_M, random_length=60.0)


def _rollout(env, steps: int = STEPS) -> np.ndarray:
    """Observations and rewards of ``steps`` steps of a fixed action sequence after
    ``reset(seed=SEED)``, concatenated (compared bit for bit)."""
    obs, _ = env.reset(seed=SEED)
    actions = np.random.default_rng(11).uniform(-0.5, 1.0, (steps, 2)).astype(np.float32)
    out = [obs]
    for a in actions:
        obs, reward, terminated, truncated, _ = env.step(a)
        out.append(np.append(obs, reward))
        if terminated or truncated:
            break
    return np.concatenate([np.ravel(o) for o in out])


def _fresh_rollout_and_env(course: str):
    """The rollout of a fresh environment, and a second environment reset with another seed."""
    fresh = _make(course)
    expected = _rollout(fresh)
    fresh.close()
    env = _make(course)
    env.reset(seed=0)
    return expected, env


@pytest.mark.parametrize("course", [*COURSE_IDS, "random"])
def test_a_non_finite_action_raises_and_the_next_reset_is_a_fresh_world(course):
    expected, env = _fresh_rollout_and_env(course)
    for _ in range(5):
        env.step(np.array([0.5, 0.4], dtype=np.float32))
    for bad in ([np.nan, 0.2], [0.1, np.inf], [-np.inf, np.nan]):
        with pytest.raises(ValueError, match="action must be finite"):
            env.step(np.array(bad, dtype=np.float32))
    with pytest.raises(ValueError, match="action must be 2 numbers"):
        env.step(np.zeros(3, dtype=np.float32))
    np.testing.assert_array_equal(_rollout(env), expected)
    env.close()


@pytest.mark.parametrize("course", ["churchville-b", "flat"])
def test_a_diverged_state_ends_the_episode_and_reset_restores_the_world(course):
    """A state made non-finite behind the environment's back (the physics diverged): the step
    is terminated with outcome ``numerical failure``, finite reward and observation, and the
    next reset(seed) reproduces a fresh environment bit for bit."""
    expected, env = _fresh_rollout_and_env(course)
    env.step(np.array([0.5, 0.5], dtype=np.float32))
    sim = env.unwrapped.sim
    sim.step(DriveCommand(wheel_torque=np.full(6, np.nan)), 3)  # no crash, whatever the course
    assert state_problem(sim) is not None
    obs, reward, terminated, truncated, info = env.step(np.zeros(2, dtype=np.float32))
    assert terminated and not truncated
    assert info["outcome"] == "numerical failure" and "non-finite" in info["failure"]
    assert np.isfinite(reward) and np.all(np.isfinite(obs))
    assert env.observation_space.contains(obs)
    np.testing.assert_array_equal(_rollout(env), expected)
    env.close()


def test_an_unstable_time_step_is_a_numerical_failure_not_a_rollover():
    """Beyond the stable range the settle explodes (1732 m/s at 0.02 s before the bound): the
    run raises NumericalFailure, it is not scored as a rollover or an exit 0."""
    from skidsteer_env.scenarios.course_run import run_course

    unstable = SimConfig.model_construct(**(SimConfig().model_dump() | {"time_step": 0.05}))
    with pytest.raises(NumericalFailure, match="numerical failure at t = "):
        run_course("churchville-b", ScenarioOptions(sim=unstable), max_distance=60.0)
    with pytest.raises(NumericalFailure):
        run_scenario("settle", ScenarioOptions(sim=unstable, params={"duration": 1.0}))


def _flat_env():  # made in a worker process: the module's imports register the environment
    return gym.make(ENV_ID, course="flat", max_distance=40.0)


def _broken_env():
    return gym.make(ENV_ID, course="flat", random_difficulty=1.5)


@pytest.mark.slow("subprocess vector envs started and one killed")
def test_a_vector_env_worker_failure_names_the_env_and_the_cause():
    from skidsteer_env.envs.vector import CheckedSubprocVecEnv, VecEnvWorkerError

    venv = CheckedSubprocVecEnv([_flat_env, _flat_env], labels=["flat A", "flat B"])
    venv.reset()
    with pytest.raises(VecEnvWorkerError, match=r"environment 1 \(flat B\).*ValueError: action"):
        venv.step(np.array([[0.1, 0.1], [np.nan, 0.0]], dtype=np.float32))
    assert venv.closed and not any(p.is_alive() for p in venv.processes)
    with pytest.raises(VecEnvWorkerError, match=r"environment 1 .*random_difficulty"):
        CheckedSubprocVecEnv([_flat_env, _broken_env])
    assert not [p for p in mp.active_children() if p.name.startswith("ForkServerProcess")]
