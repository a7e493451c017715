"""``skidsteer perf``: physics substeps per second, real-time factor, and our own overhead.

The full model runs on flat hard ground, driven in a gentle turn so that every code path is
exercised. In the same process, the same multibody is then stepped "bare": the same PyBullet
state queries and the same force and torque calls (with the last computed values), but none of
our computation. The ratio of the two costs is the overhead of this package over PyBullet.
"""

from __future__ import annotations

import importlib.util
import os
import time
from typing import Any

import numpy as np
import pybullet as pb

from skidsteer_env.config import SimConfig, load_vehicle
from skidsteer_env.sim import Simulator
from skidsteer_env.vehicle.drive import DriveCommand


def _bare_substeps(sim: Simulator, n: int) -> float:
    """Seconds for ``n`` bare substeps: queries, force calls and stepSimulation only."""
    body, cid, loads = sim.body.body, sim.client, sim.loads
    joints, wheels = sim._joints, sim._wheels
    n_forces = int(loads.data["n_forces"])
    links = loads._force_links
    forces = loads.record["force"][0, :n_forces].tolist()
    points = loads.record["point"][0, :n_forces].tolist()
    torques = loads.joint_total.tolist()
    start = time.perf_counter()
    for _ in range(n):  # the calls of Simulator._query and _substep, passed as it passes them
        pb.getBasePositionAndOrientation(body, cid)
        pb.getBaseVelocity(body, cid)
        pb.getJointStates(body, joints, cid)
        pb.getLinkState(body, wheels[0], 0, 1, cid)
        for link, force, point in zip(links, forces, points, strict=True):
            pb.applyExternalForce(body, link, force, point, pb.WORLD_FRAME, cid)
        pb.setJointMotorControlArray(
            body, joints, pb.TORQUE_CONTROL, forces=torques, physicsClientId=cid
        )
        pb.stepSimulation(cid)
    return time.perf_counter() - start


def measure(
    duration: float = 20.0,
    vehicle: str = "prototype",
    time_step: float | None = None,
    overrides: list[str] | None = None,
    terrain: str | None = None,
) -> dict[str, Any]:
    """Run the benchmark for ``duration`` simulated seconds on flat ``terrain`` (a soil name,
    default asphalt); return the figures."""
    sim_cfg = SimConfig() if time_step is None else SimConfig(time_step=time_step)
    sim = Simulator(load_vehicle(vehicle, overrides), sim_cfg, terrain=terrain)
    sim.reset()
    command = DriveCommand.speeds(12.0, 10.0)
    sim.run(0.5, command)  # warm-up: numba kernels loaded, vehicle moving
    n = int(round(duration / sim.dt))
    start = time.perf_counter()
    sim.run(duration, command)
    full = time.perf_counter() - start
    bare = _bare_substeps(sim, n)
    sim.close()
    return {
        "substeps_per_s": n / full,
        "real_time_factor": duration / full,
        "bare_substeps_per_s": n / bare,
        "overhead_ratio": full / bare,
        "time_step_s": sim_cfg.time_step,
        "substep_us": 1e6 * full / n,
        "bare_substep_us": 1e6 * bare / n,
        "simulated_s": duration,
        "power_system": sim.power is not None,
        "terrain": terrain or "asphalt",
    }


def measure_env(
    steps: int = 600,
    course: str = "perryman-a",
    vector: int | None = None,
    processes: int | None = None,
) -> dict[str, Any]:
    """Environment steps per second of SkidSteer/CourseFollowing-v0 at its default control
    rate (one process, constant gentle action) against its floor, and the speed-up of a
    SubprocVecEnv of two.

    The floor (``floor_env_steps_per_s``) is the same vehicle's bare PyBullet substeps
    (:func:`_bare_substeps`: the same reads, force calls and steps, none of our computation),
    as many per environment step as the environment takes, timed in the same run;
    ``floor_fraction`` is the environment's rate over it. With ``vector`` = N, also the native
    vector environment of N vehicles in this process (:func:`measure_vector`), and with
    ``processes`` = P, P worker processes of N vehicles each (:func:`measure_processes`).

    Also the SubprocVecEnv round trip of a trivial environment (CartPole): what every vector
    step costs on this machine beyond the environments' own work (pipes, pickling, waking the
    processes), and the speed-up bound it sets, 2 T / (T + round trip) for a step of T s.
    """
    import gymnasium as gym

    from skidsteer_env.envs import ENV_ID

    kwargs = {"course": course, "max_distance": 2000.0}
    action = np.array([0.05, 0.05], dtype=np.float32)
    env = gym.make(ENV_ID, **kwargs)
    env.reset(seed=0)
    for _ in range(10):  # warm-up: kernels loaded
        env.step(action)
    start = time.perf_counter()
    for _ in range(steps):
        _, _, terminated, truncated, _ = env.step(action)
        if terminated or truncated:
            env.reset()
    single = steps / (time.perf_counter() - start)
    substeps = env.unwrapped._substeps
    floor = steps / _bare_substeps(env.unwrapped.sim, steps * substeps)
    env.close()
    figures = {
        "env_steps_per_s": single,
        "floor_env_steps_per_s": floor,
        "floor_fraction": single / floor,
        "substeps_per_env_step": substeps,
        "control_rate_hz": 20.0,
        "load_average_1min": os.getloadavg()[0],
    }
    if vector:
        figures |= measure_vector(vector, kwargs, action, 2 * steps, single, floor)
        if processes:
            figures |= measure_processes(processes, vector, kwargs, action, 2 * steps)
    paired = 2.0 / _vec_step_s(lambda: gym.make(f"skidsteer_env:{ENV_ID}", **kwargs), action, steps)
    # the machine's floor: a vector step of a trivial environment is pure inter-process cost
    round_trip = _vec_step_s(lambda: gym.make("CartPole-v1"), np.int64(0), 10 * steps)
    step_s = 1.0 / single
    return figures | {
        "vec_steps_per_s_2": paired,
        "vec_speedup_2": paired / single,
        "vec_round_trip_us": 1e6 * round_trip,
        "vec_speedup_bound_2": 2.0 * step_s / (step_s + round_trip),
    }


def measure_vector(n: int, kwargs: dict[str, Any], action: np.ndarray, vehicle_steps: int,
                   single: float, floor: float) -> dict[str, Any]:  # fmt: skip
    """The native vector environment of ``n`` vehicles in this process
    (``gym.make_vec(..., vectorization_mode="vector_entry_point")``), about ``vehicle_steps``
    vehicle steps: vehicle steps per second, its fraction of ``n`` times the bare floor
    (``floor``, per vehicle) and its speed-up over one environment (``single``) on one core;
    also the SB3 adapter over the same vehicles."""
    from skidsteer_env.envs.vector_env import CourseFollowingVectorEnv

    batch_steps = max(50, -(-vehicle_steps // n))
    actions = np.repeat(action[None], n, axis=0)
    vec = CourseFollowingVectorEnv(n, **kwargs)
    vec.reset(seed=0)
    rate = _vehicle_rate(vec.step, actions, batch_steps)
    vec.close()
    figures = {
        "vector_n": n,
        "vector_env_steps_per_s": rate,
        "vector_floor_fraction": rate / floor,
        "vector_speedup": rate / single,
    }
    if importlib.util.find_spec("stable_baselines3") is not None:
        from skidsteer_env.envs.sb3_vector import make_vec_env

        sb3 = make_vec_env(kwargs, n, 1, seeds=list(range(n)))
        sb3_rate = _vehicle_rate(sb3.step, actions, batch_steps)
        sb3.close()
        figures |= {"sb3_vector_env_steps_per_s": sb3_rate, "sb3_vector_speedup": sb3_rate / single}
    return figures


def measure_processes(p: int, n: int, kwargs: dict[str, Any], action: np.ndarray,
                      vehicle_steps: int) -> dict[str, Any]:  # fmt: skip
    """``p`` worker processes of ``n`` vehicles each (``sb3_vector.ProcessVecEnv``), about
    ``vehicle_steps`` vehicle steps per process: vehicle steps per second in all, and the
    speed-up over the SB3 adapter of ``n`` vehicles in one process measured just before it."""
    from skidsteer_env.envs.sb3_vector import make_vec_env

    batch_steps = max(50, -(-vehicle_steps // n))
    one = make_vec_env(kwargs, n, 1, seeds=list(range(n)))
    one_rate = _vehicle_rate(one.step, np.repeat(action[None], n, axis=0), batch_steps)
    one.close()
    venv = make_vec_env(kwargs, p * n, p, seeds=list(range(p * n)))
    rate = _vehicle_rate(venv.step, np.repeat(action[None], p * n, axis=0), batch_steps)
    venv.close()
    return {
        "processes": p,
        "processes_env_steps_per_s": rate,
        "processes_one_env_steps_per_s": one_rate,
        "processes_speedup": rate / one_rate,
    }


def _vehicle_rate(step: Any, actions: np.ndarray, steps: int) -> float:
    """Vehicle steps per second of ``steps`` calls of ``step(actions)`` (a row a vehicle)."""
    return len(actions) * steps / _stepped_s(step, actions, steps)


def _stepped_s(step: Any, actions: np.ndarray, steps: int) -> float:
    """Seconds for ``steps`` calls of ``step(actions)`` after 10 of warm-up."""
    for _ in range(10):
        step(actions)
    start = time.perf_counter()
    for _ in range(steps):
        step(actions)
    return time.perf_counter() - start


def _vec_step_s(make_env, action, steps: int) -> float:
    """Seconds per step of a SubprocVecEnv of two ``make_env()`` environments."""
    from stable_baselines3.common.vec_env import SubprocVecEnv

    vec = SubprocVecEnv([make_env] * 2)
    vec.reset()
    elapsed = _stepped_s(vec.step, np.stack([action, action]), steps)
    vec.close()
    return elapsed / steps
