"""Gains of the waypoint path navigator and its speed controller (defaults: the prototype)."""

from __future__ import annotations

from pydantic import Field

from skidsteer_env.config.base import Section


class NavigatorConfig(Section):
    """Pure-pursuit look-ahead steering with a yaw-rate loop, and a PI speed loop.

    Look-ahead distance L = max(lookahead_min, lookahead_time * v). The desired yaw rate is
    r* = 2 v sin(alpha) / L (alpha: bearing of the look-ahead point in the body frame), which
    closes body-fixed lateral and heading error together. Outputs are left/right wheel torques.

    ``slip_limit`` (default None: off, the prototype's navigator) switches on traction control:
    a side whose wheels slip past it has its torque cut (see ``Navigator.traction_limited``).
    ``turning_adaptation`` (default None: off) scales the turning feed-forward by the ratio of
    the turning resistance the ground shows to the tire model's (see
    ``Navigator.adapt_turning``): the model is of tires on hard ground, and soft soil resists
    a turn less.
    """

    lookahead_min: float = Field(4.0, gt=0, description="m")
    lookahead_time: float = Field(0.7, ge=0, description="s")
    yaw_rate_kp: float = Field(2.0, ge=0, description="yaw acceleration per rad/s error, 1/s")
    yaw_rate_ki: float = Field(0.5, ge=0, description="1/s^2")
    turning_feedforward: float = Field(
        1.0, ge=0, le=2, description="scale of the tire turning-resistance feed-forward moment"
    )
    turning_adaptation: float | None = Field(
        None,
        gt=0.01,
        le=10,
        description="time constant of the feed-forward's online scale by "
        "the turning resistance the ground shows, s (None: the tire model's alone)",
    )
    feedforward_speed_floor: float = Field(1.0, gt=0, description="m/s")
    yaw_moment_limit: float = Field(120000.0, gt=0, description="N m")
    max_yaw_rate: float = Field(1.0, gt=0, description="rad/s")
    speed_kp: float = Field(0.8, ge=0, description="longitudinal acceleration per m/s error, 1/s")
    speed_ki: float = Field(0.2, ge=0, description="1/s^2")
    max_accel: float = Field(3.0, gt=0, description="m/s^2 commanded")
    max_decel: float = Field(4.0, gt=0, description="m/s^2 commanded")
    lateral_accel_limit: float = Field(
        2.5, gt=0, description="the speed target is lowered on curves to keep v^2 k below this"
    )
    torque_time_constant: float = Field(
        0.05, ge=0, description="first-order smoothing of the torque commands, s"
    )
    control_rate: float = Field(20.0, gt=0, le=500, description="Hz")
    slip_limit: float | None = Field(
        None, gt=0, lt=1, description="traction control: largest slip ratio of a side, or None"
    )
    slip_speed_floor: float = Field(
        2.0, ge=0, description="traction control: slip speed always allowed, m/s"
    )
    slip_gain: float = Field(
        0.2, gt=0, description="traction control: torque cut per m/s of excess slip, of max"
    )
    # read by agents.NavigatorPolicy (a tracker run as a policy); the residual action's navigator
    # reads the raw sensed state, as its policies were trained
    state_estimator: bool = Field(
        True, description="under sensor noise: track a Kalman estimate (control.estimator)"
    )
