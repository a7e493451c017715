"""The trackers' state estimator (``control.estimator``): consistent and better than the raw
sensors on an exactly known motion, restarted with each episode, used only under noise, and in
the benchmark store's key only there."""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest

import skidsteer_env  # noqa: F401  (registers the environment)
from agents.policies import NavigatorPolicy, tracker_config
from skidsteer_env.control.estimator import StateEstimator
from skidsteer_env.envs import ENV_ID
from skidsteer_env.envs.observations import sensed_state, sensor_std
from skidsteer_env.frames import rotation_from_rpy
from skidsteer_env.sim import VehicleState

STD = 0.05  # the benchmark's noisy set
DT = 0.05  # s, 20 Hz


def _circle(t: float, radius: float = 20.0, speed: float = 5.0) -> VehicleState:
    """A vehicle on a circle at constant speed, level: the filter's own model, exactly."""
    rate = speed / radius
    yaw = rate * t
    rpy = np.array([0.02, -0.01, math.remainder(yaw, 2 * math.pi)])
    rotation = rotation_from_rpy(rpy)
    velocity_body = np.array([speed, 0.0, 0.0])
    return VehicleState(
        time=t, position=np.array([radius * math.sin(yaw), radius * (1 - math.cos(yaw)), 0.6]),
        rotation=rotation, rpy=rpy, velocity_body=velocity_body,
        omega_body=np.array([0.0, 0.0, rate]), arm_angle=np.zeros(6), arm_rate=np.zeros(6),
        wheel_speed=np.full(6, speed / 0.45), velocity=rotation @ velocity_body,
    )  # fmt: skip


def _errors(state: VehicleState, truth: VehicleState) -> np.ndarray:
    """X, Y, yaw, forward speed, yaw rate and a wheel speed of ``state`` less the truth's."""
    return np.array([
        state.position[0] - truth.position[0], state.position[1] - truth.position[1],
        math.remainder(state.rpy[2] - truth.rpy[2], 2 * math.pi),
        state.velocity_body[0] - truth.velocity_body[0],
        state.omega_body[2] - truth.omega_body[2], state.wheel_speed[0] - truth.wheel_speed[0],
    ])  # fmt: skip


def test_the_estimate_beats_the_raw_sensors_in_every_filtered_quantity():
    """A steady turn crossing yaw +-pi: the estimate's errors are well under the sensors'."""
    rng = np.random.default_rng(0)
    estimator = StateEstimator(sensor_std(STD))
    raw, est = [], []
    for k in range(2400):  # 120 s: 4.8 laps
        truth = _circle(k * DT)
        sensed = sensed_state(truth, rng, STD)
        estimate = estimator.estimate(sensed)
        if k >= 100:  # past the start-up transient
            raw.append(_errors(sensed, truth))
            est.append(_errors(estimate, truth))
    raw_rms = np.sqrt(np.mean(np.square(raw), axis=0))
    est_rms = np.sqrt(np.mean(np.square(est), axis=0))
    assert np.all(est_rms[[0, 1, 2, 3, 5]] < 0.5 * raw_rms[[0, 1, 2, 3, 5]]), (est_rms, raw_rms)
    assert est_rms[4] < raw_rms[4]  # the yaw-rate sensor is good already


def _wandering(rng: np.random.Generator, steps: int, substeps: int = 10) -> list[VehicleState]:
    """A vehicle whose body accelerations are white at the filter's stated std, held over each
    control step and integrated finely (not the filter's one-step form)."""
    from skidsteer_env.control import estimator

    X = Y = psi = v = 0.0
    u, r, h = 5.0, 0.1, DT / substeps
    states = []
    for k in range(steps):
        rpy = np.array([0.0, 0.0, math.remainder(psi, 2 * math.pi)])
        rotation, velocity_body = rotation_from_rpy(rpy), np.array([u, v, 0.0])
        states.append(VehicleState(
            time=k * DT, position=np.array([X, Y, 0.6]), rotation=rotation, rpy=rpy,
            velocity_body=velocity_body, omega_body=np.array([0.0, 0.0, r]),
            arm_angle=np.zeros(6), arm_rate=np.zeros(6), wheel_speed=np.full(6, u / 0.45),
            velocity=rotation @ velocity_body,
        ))  # fmt: skip
        std = [estimator.ACCEL_STD, estimator.ACCEL_STD, estimator.YAW_ACCEL_STD]
        du, dv, dr = rng.normal(0.0, std)
        for _ in range(substeps):
            X += (u * math.cos(psi) - v * math.sin(psi)) * h
            Y += (u * math.sin(psi) + v * math.cos(psi)) * h
            psi, u, v, r = psi + r * h, u + du * h, v + dv * h, r + dr * h
    return states


def test_the_planar_covariance_describes_the_planar_errors():
    """The normalised estimation error squared of the planar filter averages its 6 degrees of
    freedom on a motion with the stated process noise (Bar-Shalom, Li and Kirubarajan 2001,
    Sec. 5.4). An overconfident filter (its process noise a third of the truth's) averages
    about 25 here and fails."""
    nees = []
    for seed in range(10):
        rng = np.random.default_rng(seed)
        estimator = StateEstimator(sensor_std(STD))
        for k, truth in enumerate(_wandering(rng, 300)):
            estimator.estimate(sensed_state(truth, rng, STD))
            if k >= 40:
                planar = estimator._planar
                e = planar.x - [*truth.position[:2], truth.rpy[2], *truth.velocity_body[:2],
                                truth.omega_body[2]]  # fmt: skip
                e[2] = math.remainder(e[2], 2 * math.pi)
                nees.append(e @ np.linalg.solve(planar.P, e))
    # 2600 correlated chi-square(6) samples
    assert 4.5 < np.mean(nees) < 7.5, np.mean(nees)


def test_a_new_episode_restarts_the_filters_at_the_measurement():
    rng = np.random.default_rng(1)
    estimator = StateEstimator(sensor_std(STD))
    for k in range(50):
        estimator.estimate(sensed_state(_circle(k * DT), rng, STD))
    far = _circle(0.0)
    far.position[:2] += 100.0
    restarted = estimator.estimate(far)  # time 0 again: a new episode
    np.testing.assert_array_equal(restarted.position, far.position)
    np.testing.assert_array_equal(restarted.wheel_speed, far.wheel_speed)


def _cross_track_rms(policy: str, noise: float) -> tuple[float, list[np.ndarray]]:
    env = gym.make(ENV_ID, course="procedural:4294967305:0.5:120", observation_noise=noise)
    tracker = NavigatorPolicy(env, tracker_config(policy))
    obs, _ = env.reset(seed=1)
    errors, actions, done, start = [], [], False, True
    while not done:
        action, _ = tracker.predict(obs, None, np.array([start]), True)
        obs, _, terminated, truncated, info = env.step(action)
        errors.append(info["cross_track_m"])
        actions.append(action)
        start, done = False, terminated or truncated
    env.close()
    return float(np.sqrt(np.mean(np.square(errors)))), actions


def test_under_noise_a_tracker_with_the_estimator_tracks_closer_than_on_raw_sensors():
    raw, _ = _cross_track_rms("navigator:state_estimator=false", STD)
    filtered, _ = _cross_track_rms("navigator", STD)
    assert filtered < 0.75 * raw, (filtered, raw)


def test_without_noise_the_estimator_changes_nothing():
    _, on = _cross_track_rms("stanley", 0.0)
    _, off = _cross_track_rms("stanley:state_estimator=false", 0.0)
    assert len(on) == len(off) and all(np.array_equal(a, b) for a, b in zip(on, off, strict=True))


@pytest.mark.parametrize("noise", [0.0, 0.05])
def test_the_store_key_names_the_estimator_only_under_noise(noise, tmp_path):
    from skidsteer_env.bench.protocol import Settings, Task
    from skidsteer_env.bench.store import EpisodeStore

    settings = Settings(policies=("mpc",), courses=("flat",), observation_noise=noise)
    store = EpisodeStore(tmp_path, settings)
    on = store.key(Task("mpc", "flat", 0, 1))
    off = store.key(Task("mpc:state_estimator=false", "flat", 0, 1))
    assert (on == off) == (noise == 0.0)


EXTRAS = ["previous_action", "speed_ahead"]


def _observation_errors(action_type: str = "sides", **options) -> np.ndarray:
    """Each observation entry's RMS deviation from a noise-free twin driven alike, 150 steps."""
    course = {"course": "procedural:4294967305:0.5:200", "observation_extras": EXTRAS,
              "action_type": action_type}  # fmt: skip
    env, clean = gym.make(ENV_ID, **course, **options), gym.make(ENV_ID, **course)
    obs, _ = env.reset(seed=1)
    ref, _ = clean.reset(seed=1)
    deviations = []
    for k in range(150):
        action = np.array([0.4, 0.3 + 0.1 * math.sin(k / 10)], dtype=np.float32)
        obs, ref = env.step(action)[0], clean.step(action)[0]
        if k >= 30:
            deviations.append(obs - ref)
    env.close()
    clean.close()
    return np.sqrt(np.mean(np.square(deviations), axis=0))


def test_a_filtered_observation_is_closer_to_the_truth_than_the_raw_one_and_only_where_sensed():
    from skidsteer_env.envs.observations import SENSED_BLOCKS, SENSED_SIZE

    raw = _observation_errors(observation_noise=STD)
    filtered = _observation_errors(observation_noise=STD, state_estimator=True)
    assert np.all(filtered[SENSED_SIZE:] == 0.0)
    names = [b.name for b in SENSED_BLOCKS for _ in range(b.size)]
    for name in ("velocity", "cross_track", "heading_error", "wheel_speeds", "soc"):
        at = [i for i, n in enumerate(names) if n == name]
        assert np.all(filtered[at] < 0.6 * raw[at]), (name, filtered[at], raw[at])


def test_the_filtered_observation_without_noise_is_the_plain_one():
    a = gym.make(ENV_ID, course="flat", max_distance=30.0, state_estimator=True)
    b = gym.make(ENV_ID, course="flat", max_distance=30.0)
    np.testing.assert_array_equal(a.reset(seed=2)[0], b.reset(seed=2)[0])
    for _ in range(20):
        action = np.array([0.5, 0.4], dtype=np.float32)
        np.testing.assert_array_equal(a.step(action)[0], b.step(action)[0])
    with pytest.raises(ValueError, match="state_estimator"):
        gym.make(ENV_ID, course="flat", state_estimator="sometimes")


def _tracker_positions(**options) -> np.ndarray:
    """The navigator's positions over 120 noisy steps on an environment made with ``options``."""
    env = gym.make(ENV_ID, course="procedural:4294967305:0.5:200", observation_noise=STD,
                   **options)  # fmt: skip
    policy = NavigatorPolicy(env, tracker_config("navigator"))
    obs, _ = env.reset(seed=3)
    positions = []
    for _ in range(120):
        obs = env.step(policy.predict(obs)[0])[0]
        positions.append(env.unwrapped.sim.state.position.copy())
    env.close()
    return np.array(positions)


def test_one_filter_per_episode_serves_the_observation_and_the_tracker_alike():
    # the filtered observation asks for the estimate before the tracker does, every step: a
    # second update of the same filter on the same reading would move the tracker's estimate
    np.testing.assert_array_equal(_tracker_positions(state_estimator=True), _tracker_positions())


def test_behind_the_estimator_the_residuals_navigator_torques_are_closer_to_the_truth():
    from skidsteer_env.envs.observations import SENSED_SIZE

    residual = {"action_type": "residual", "observation_noise": STD}
    raw = _observation_errors(**residual)[SENSED_SIZE : SENSED_SIZE + 2]
    filtered = _observation_errors(**residual, state_estimator=True)[SENSED_SIZE : SENSED_SIZE + 2]
    assert np.all(filtered < 0.6 * raw), (filtered, raw)
