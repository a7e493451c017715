"""A state estimator for the classical trackers: Kalman filters over the noisy sensed state.

A tracker that reads its sensors raw takes every measurement's noise straight into its steering
and speed loops (at an observation noise of 0.05: 0.25 m of position, 9 deg of yaw and 1.25 m/s
of forward speed, step by step). The classical answer is a filter between sensors and controller;
this one is what a practitioner would put in front of a pure-pursuit, Stanley or MPC tracker.

Planar motion: an extended Kalman filter (Thrun, Burgard and Fox 2005, "Probabilistic Robotics",
Table 3.3) on ``x = [X, Y, psi, u, v, r]`` (world position of the reference point, m; yaw, rad;
body velocity forward and left, m/s; yaw rate, rad/s) with the constant-velocity kinematic model

    X' = X + (u cos m - v sin m) dt      u' = u + w_u
    Y' = Y + (u sin m + v cos m) dt      v' = v + w_v
    psi' = psi + r dt                    r' = r + w_r,     m = psi + r dt / 2

where the body velocities and yaw rate are random walks driven by white acceleration (the
discrete white-noise acceleration model: Bar-Shalom, Li and Kirubarajan 2001, "Estimation with
Applications to Tracking and Navigation", Sec. 6.3.2; w ~ N(0, (sigma dt)^2) for an acceleration
of std sigma). Every entry is measured directly, with the sensors' own noise std. The velocity
is the CG's and the position the reference point's; their difference in a turn (yaw rate x the
CG's offset, centimetres per second) is left to the position updates.

Roll and pitch each get a linear Kalman filter on ``[angle, rate]`` (angle' = angle + rate dt,
both measured), and each wheel speed (and, for an environment's filtered observation, the
battery's state of charge) a scalar random-walk filter.

The process noise is the only setting: the accelerations the vehicle can plausibly change by in
one control step, half its traction-limited capability (Bar-Shalom et al.'s guidance for the
discrete white-noise model is 0.5-1 times the largest acceleration increment):
``ACCEL_STD`` 3 m/s^2 (about 0.3 g against a friction limit near 0.8 g), ``YAW_ACCEL_STD``
2 rad/s^2, ``ATTITUDE_ACCEL_STD`` 4 rad/s^2 (roll and pitch rates change fast over bumps) and
``WHEEL_ACCEL_STD`` 20 rad/s^2 (a wheel spins up far faster than the chassis accelerates).
Without noise the filter is not used: a tracker reads the state as it is.
"""

from __future__ import annotations

import math
from dataclasses import replace
from typing import Any

import numpy as np

from skidsteer_env.frames import rotation_from_rpy

ACCEL_STD = 3.0  # m/s^2: forward and lateral body acceleration, the white-noise model's sigma
YAW_ACCEL_STD = 2.0  # rad/s^2
ATTITUDE_ACCEL_STD = 4.0  # rad/s^2: roll and pitch
WHEEL_ACCEL_STD = 20.0  # rad/s^2
# 1/s: the fastest the state of charge moves, ~180 kW of peak discharge from a pack of ~4.2 kWh
# (7 Ah at ~600 V; assets/power)
SOC_DRIFT = 0.04


def _wrap(angle: float) -> float:
    """``angle`` (rad) in [-pi, pi)."""
    return (angle + math.pi) % (2.0 * math.pi) - math.pi


class PlanarFilter:
    """The extended Kalman filter of planar motion (module docstring): ``x`` and covariance
    ``P`` (6, 6); ``measure_std`` (6,) is the std of X, Y, psi, u, v, r as sensed."""

    def __init__(self, measurement: np.ndarray, measure_std: np.ndarray) -> None:
        self.x = measurement.astype(float).copy()
        self.R = np.diag(np.square(measure_std))
        self.P = self.R.copy()

    def predict(self, dt: float) -> None:
        """Advance the estimate by ``dt`` s."""
        X, Y, psi, u, v, r = self.x
        mid = psi + 0.5 * r * dt  # the heading halfway through the step (second order in dt)
        c, s = math.cos(mid), math.sin(mid)
        world_u, world_v = u * c - v * s, u * s + v * c  # the velocity in world axes
        self.x = np.array([X + world_u * dt, Y + world_v * dt, psi + r * dt, u, v, r])
        F = np.eye(6)
        F[0, 2], F[0, 3], F[0, 4], F[0, 5] = -world_v * dt, c * dt, -s * dt, -world_v * dt**2 / 2
        F[1, 2], F[1, 3], F[1, 4], F[1, 5] = world_u * dt, s * dt, c * dt, world_u * dt**2 / 2
        F[2, 5] = dt
        q = np.array([ACCEL_STD, ACCEL_STD, YAW_ACCEL_STD]) * dt
        G = np.zeros((6, 3))  # an acceleration's effect over dt: on the rate dt, on the pose dt^2/2
        G[3:, :] = np.eye(3)
        G[0, 0], G[0, 1], G[1, 0], G[1, 1] = c * dt / 2, -s * dt / 2, s * dt / 2, c * dt / 2
        G[2, 2] = dt / 2
        self.P = F @ self.P @ F.T + G @ np.diag(q**2) @ G.T

    def update(self, z: np.ndarray) -> None:
        """Correct the estimate with the measurement ``z`` (6,), every entry measured."""
        innovation = z - self.x
        innovation[2] = _wrap(innovation[2])
        gain = self.P @ np.linalg.inv(self.P + self.R)
        self.x = self.x + gain @ innovation
        self.x[2] = _wrap(self.x[2])
        self.P = (np.eye(6) - gain) @ self.P


class AngleRateFilter:
    """A linear Kalman filter of one angle and its rate, both measured (``[angle, rate]``);
    the rate a random walk of ``ATTITUDE_ACCEL_STD``."""

    def __init__(self, measurement: np.ndarray, measure_std: np.ndarray) -> None:
        self.x = measurement.astype(float).copy()
        self.R = np.diag(np.square(measure_std))
        self.P = self.R.copy()

    def predict(self, dt: float) -> None:
        F = np.array([[1.0, dt], [0.0, 1.0]])
        G = np.array([[dt / 2], [1.0]]) * (ATTITUDE_ACCEL_STD * dt)
        self.x = F @ self.x
        self.P = F @ self.P @ F.T + G @ G.T

    def update(self, z: np.ndarray) -> None:
        gain = self.P @ np.linalg.inv(self.P + self.R)
        self.x = self.x + gain @ (z - self.x)
        self.P = (np.eye(2) - gain) @ self.P


class RandomWalkFilter:
    """Scalar Kalman filters of values that each drift as a random walk whose rate has std
    ``drift_std`` (unit per s; the wheel speeds, the state of charge)."""

    def __init__(self, measurement: np.ndarray, measure_std: np.ndarray, drift_std: float) -> None:
        self.x = measurement.astype(float).copy()
        self.R = np.square(measure_std)
        self.P = self.R.copy()
        self.drift_std = drift_std

    def predict(self, dt: float) -> None:
        self.P = self.P + (self.drift_std * dt) ** 2

    def update(self, z: np.ndarray) -> None:
        gain = self.P / (self.P + self.R)
        self.x = self.x + gain * (z - self.x)
        self.P = (1.0 - gain) * self.P


class StateEstimator:
    """The estimate of a VehicleState from its noisy sensed copies, one per control step.

    ``sensor_std``: each sensed block's noise std in its physical unit
    (:func:`skidsteer_env.envs.observations.sensor_std`). :meth:`estimate` takes this step's
    sensed state and returns a copy with the filtered position, attitude, velocities, rates and
    wheel speeds (the unsensed entries as they came); the first call, and the first after the
    time went back (a new episode), starts the filters at the measurement."""

    def __init__(self, sensor_std: dict[str, np.ndarray]) -> None:
        k = sensor_std
        position, yaw = k["cross_track"][0], k["heading_error"][0]
        self._planar_std = np.array([position, position, yaw, *k["velocity"], k["yaw_rate"][0]])
        self._attitude_std = [np.array([k["attitude"][i], k["attitude_rate"][i]]) for i in (0, 1)]
        self._wheel_std = np.asarray(k["wheel_speeds"], dtype=float)
        self._time: float | None = None
        self._planar: PlanarFilter | None = None
        self._attitude: list[AngleRateFilter] = []
        self._wheels: RandomWalkFilter | None = None

    def estimate(self, sensed: Any) -> Any:
        """The filtered copy of ``sensed`` (a VehicleState as the sensors give it)."""
        planar_z = np.array([sensed.position[0], sensed.position[1], sensed.rpy[2],
                             sensed.velocity_body[0], sensed.velocity_body[1],
                             sensed.omega_body[2]])  # fmt: skip
        attitude_z = [np.array([sensed.rpy[i], sensed.omega_body[i]]) for i in (0, 1)]
        if self._planar is None or float(sensed.time) < self._time:  # first, or a new episode
            self._planar = PlanarFilter(planar_z, self._planar_std)
            pairs = zip(attitude_z, self._attitude_std, strict=True)
            self._attitude = [AngleRateFilter(z, std) for z, std in pairs]
            self._wheels = RandomWalkFilter(sensed.wheel_speed, self._wheel_std, WHEEL_ACCEL_STD)
        else:
            dt = max(float(sensed.time) - self._time, 0.0)
            filters = (self._planar, *self._attitude, self._wheels)
            for f, z in zip(filters, (planar_z, *attitude_z, sensed.wheel_speed), strict=True):
                f.predict(dt)
                f.update(z)
        self._time = float(sensed.time)
        return self._state(sensed)

    def _state(self, sensed: Any) -> Any:
        X, Y, psi, u, v, r = self._planar.x
        (roll, p), (pitch, q) = self._attitude[0].x, self._attitude[1].x
        rpy = np.array([roll, pitch, psi])
        rotation = rotation_from_rpy(rpy)
        velocity_body = np.array([u, v, sensed.velocity_body[2]])
        return replace(
            sensed, position=np.array([X, Y, sensed.position[2]]), rpy=rpy, rotation=rotation,
            velocity_body=velocity_body, velocity=rotation @ velocity_body,
            omega_body=np.array([p, q, r]), wheel_speed=self._wheels.x.copy(),
        )  # fmt: skip
