"""A path tracker that is the navigator but for its steering law (Stanley, the MPC).

:class:`SteeringTracker` keeps everything of :class:`~skidsteer_env.control.navigator.Navigator`
(projection, speed target, yaw-rate and speed loops, traction control, torque smoothing, its
``errors`` and ``done``) and asks its subclass only for the yaw-rate target r* each control
step (:meth:`SteeringTracker.yaw_rate_target`), so a comparison of the trackers compares their
steering and nothing else.
"""

from __future__ import annotations

import numpy as np

from skidsteer_env.control.navigator import Navigator
from skidsteer_env.control.path import Projection
from skidsteer_env.vehicle.drive import DriveCommand


class SteeringTracker(Navigator):
    """Base of the trackers: a subclass gives :meth:`yaw_rate_target`."""

    CURVATURE_WINDOW_M = 2.0  # half-width of the arc a curvature is averaged over

    def curvature_at(self, s: np.ndarray) -> np.ndarray:
        """Signed path curvature (1/m, + turning left) at arc lengths ``s`` (m): the slope of
        the tangent between segment middles, averaged over +-CURVATURE_WINDOW_M so a
        polyline's corners do not spike it."""
        w, path = self.CURVATURE_WINDOW_M, self.path
        ahead = np.interp(s + w, path.seg_mid, path.seg_heading_unwrapped)
        behind = np.interp(s - w, path.seg_mid, path.seg_heading_unwrapped)
        return (ahead - behind) / (2.0 * w)

    def path_heading(self, s: float, segment_heading: float) -> float:
        """The path's heading (rad) the heading error is taken from at arc length ``s`` (m):
        the tangent interpolated between segments (``smooth_heading``), else the segment's
        ``segment_heading``, which steps at every waypoint and so would the command."""
        return self.path.smooth_heading_at(s) if self.cfg.smooth_heading else segment_heading

    def yaw_rate_target(self, state, proj: Projection, v_ref: float, dt: float) -> float:
        """The yaw rate (rad/s) to track, for ``state`` at ``proj`` on the path, speed target
        ``v_ref`` m/s, control step ``dt`` s."""
        raise NotImplementedError

    def command(self, state, dt: float) -> DriveCommand:
        """Left/right wheel torques for the vehicle ``state`` (a :class:`VehicleState`)."""
        cfg = self.cfg
        v = float(state.velocity_body[0])
        proj = self.locate(float(state.position[0]), float(state.position[1]))
        v_ref = self.target_speed(proj.s, max(cfg.lookahead_min, cfg.lookahead_time * abs(v)))
        r_ref = self.yaw_rate_target(state, proj, v_ref, dt)
        r_ref = min(max(r_ref, -cfg.max_yaw_rate), cfg.max_yaw_rate)
        torque = self.rate_loops(state, r_ref, v_ref, dt)
        self.record_errors(proj, float(state.rpy[2]), v_ref)
        return DriveCommand.sides(float(torque[0]), float(torque[1]))
