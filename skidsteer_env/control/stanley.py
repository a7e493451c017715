"""Stanley path tracking (Hoffmann, Tomlin, Montemerlo and Thrun 2007, "Autonomous automobile
trajectory tracking for off-road driving", ACC; the controller of Stanford's DARPA Grand
Challenge car), adapted to skid steering.

The car's law steers the front wheels by

    delta = psi_e + atan(k e / (k_soft + v)) + k_d,yaw (r_traj - r)

(psi_e the heading error, e the front axle's cross-track error, both taken so that positive
delta turns towards the path; the last term Hoffmann et al.'s yaw damping). With the front
wheels' velocity along delta, e obeys de/dt = -v_f sin(atan(k e / (k_soft + v))): it decays
exponentially for small e and at a bounded rate for large e, never crossing the path
(Hoffmann et al., Sec. III).

A skid steer has no steered wheels, but a point P a distance d ahead of its centre moves, in
the body frame, with velocity (v, r d): at the angle delta = atan(r d / v) from the heading,
the role of the front wheel's steering angle. So the law is applied to P (the "virtual front
axle", ``control_point`` = d) and turned into the yaw-rate target

    r* = v tan(delta) / d,

the kinematic bicycle relation with wheelbase d, which for a no-slip skid steer is exact, not
an approximation: Stanley's convergence argument carries over to P unchanged. Once P runs on
the path the centre trails it as a trailer does (its heading error decays at v / d). Two
adaptations, each for the centre rather than P to follow the path: e is measured from the
path offset outward by kappa d^2 / 2 (kappa the path's curvature: in a steady turn with P on a
circle of radius R the centre runs on one of radius sqrt(R^2 - d^2), kappa d^2 / 2 inside),
and r_traj = v kappa. delta is bounded by ``max_steer`` (so tan stays finite) and r* by
``max_yaw_rate``; v in the law is max(|v|, 1 m/s), as the navigator's, so the vehicle steers
from rest. Lateral slip is not modelled (Hoffmann et al.'s steady-state yaw term psi_ss is
left out); the MPC (``control.mpc``) models it. The heading error is taken from the path's
segment heading, which steps at every waypoint, and delta with it; ``smooth_heading`` (on by
default) takes the tangent interpolated between segment middles instead (over 200 m of a
procedural training course the tuned law's step-to-step torque std is 0.012 of the maximum
on the segment heading, 0.003 on the smooth one, the navigator's 0.003, tracking the same).
The yaw-rate and speed loops are the navigator's (``control.tracker``).
"""

from __future__ import annotations

import math

from skidsteer_env.config.trackers import StanleyConfig
from skidsteer_env.control.path import Projection, wrap_angle
from skidsteer_env.control.tracker import SteeringTracker


class Stanley(SteeringTracker):
    """Stanley steering on a virtual front axle (module docstring); ``cfg``: StanleyConfig."""

    cfg: StanleyConfig

    def __init__(self, path, vehicle, cfg: StanleyConfig | None = None, **kwargs) -> None:
        super().__init__(path, vehicle, cfg or StanleyConfig(), **kwargs)

    def reset(self) -> None:
        super().reset()
        self._point_hint: float | None = 0.0  # where the control point was last found

    def yaw_rate_target(self, state, proj: Projection, v_ref: float, dt: float) -> float:
        cfg = self.cfg
        d = cfg.control_point
        yaw = float(state.rpy[2])
        px = float(state.position[0]) + d * math.cos(yaw)
        py = float(state.position[1]) + d * math.sin(yaw)
        point = self.path.project(px, py, self._point_hint)
        self._point_hint = point.s
        kappa = float(self.curvature_at(point.s))
        v = max(abs(float(state.velocity_body[0])), 1.0)
        e = point.lateral + 0.5 * kappa * d * d
        heading = wrap_angle(yaw - self.path_heading(point.s, point.heading))
        delta = (
            -heading
            - math.atan(cfg.stanley_gain * e / (cfg.stanley_softening + v))
            + cfg.yaw_damping * (v * kappa - float(state.omega_body[2]))
        )
        delta = min(max(delta, -cfg.max_steer), cfg.max_steer)
        return v * math.tan(delta) / d
