"""Settings of the classical path trackers beside the navigator: Stanley and the MPC.

Each extends :class:`~skidsteer_env.config.navigator.NavigatorConfig`: the yaw-rate and speed
loops, torque smoothing, traction control and the speed target (the navigator's look-ahead sets
how far ahead a curve lowers it) are the navigator's, so the trackers differ in the steering
law alone. The pure-pursuit steering itself is not used by either.
"""

from __future__ import annotations

from pydantic import Field

from skidsteer_env.config.navigator import NavigatorConfig


class StanleyConfig(NavigatorConfig):
    """Stanley steering (Hoffmann et al. 2007) on a virtual front axle ``control_point`` m ahead
    of the vehicle centre (see ``control.stanley``)."""

    stanley_gain: float = Field(1.0, gt=0, le=20, description="k: cross-track gain, 1/s")
    stanley_softening: float = Field(
        1.0, gt=0, le=20, description="k_soft: speed added to v under the arctangent, m/s"
    )
    control_point: float = Field(
        3.0, gt=0.2, le=20, description="virtual front axle ahead of the centre, m"
    )
    yaw_damping: float = Field(
        0.1, ge=0, le=2, description="k_d,yaw: steering per rad/s of yaw rate off the path's, s"
    )
    max_steer: float = Field(
        1.0, gt=0, lt=1.5, description="bound on the virtual steering angle, rad"
    )
    smooth_heading: bool = Field(
        True, description="heading error from the path's tangent interpolated between segments"
    )


class MpcConfig(NavigatorConfig):
    """Linear time-varying MPC of the path-frame errors (see ``control.mpc``)."""

    horizon_steps: int = Field(25, ge=3, le=100, description="N: steps of the horizon")
    horizon_step: float = Field(0.1, gt=0.01, le=0.5, description="h: one step, s")
    weight_lateral: float = Field(1.0, gt=0, le=1e3, description="on e^2, 1/m^2")
    weight_heading: float = Field(1.0, ge=0, le=1e3, description="on (psi - psi_ss)^2, 1/rad^2")
    weight_rate: float = Field(
        0.2, ge=0, le=1e3, description="on (u - r_path)^2, the yaw rate off the path's, s^2"
    )
    weight_rate_change: float = Field(2.0, ge=0, le=1e3, description="on (u_k - u_k-1)^2, s^2")
    terminal_factor: float = Field(
        5.0, ge=1, le=100, description="the last step's error weights, times"
    )
    slip_scale: float = Field(
        1.0, ge=0, le=10, description="ICR shift m v^2 / C_y of the model, times (0: no slip)"
    )
    max_yaw_accel: float = Field(
        2.0, gt=0, le=50, description="bound on the planned yaw-rate change, rad/s^2"
    )
    max_lateral_accel: float = Field(
        4.0, gt=0, le=20, description="bound on v u of the plan, m/s^2"
    )
    solver_max_iter: int = Field(200, ge=10, le=10000, description="OSQP iterations a solve")
    yaw_time_constant: float | None = Field(
        0.2, gt=0.01, le=5, description="tau of the model's yaw-rate response, s (None: 1/kp)"
    )
    smooth_heading: bool = Field(
        True, description="heading error from the path's tangent interpolated between segments"
    )
