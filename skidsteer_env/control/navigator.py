"""The waypoint path navigator (paper Sec. 2.4; Compere et al.): the baseline driver.

Each control step it locates the vehicle on the waypoint path, measures the body-fixed lateral
and heading errors, and picks a look-ahead point L ahead along the path. Steering is pure
pursuit on that point (desired yaw rate r* = 2 v sin(alpha) / L, alpha its bearing in the body
frame; Coulter 1992), tracked by a PI loop on yaw rate that outputs a yaw moment; speed is a PI
loop on forward speed with a resistance feed-forward that outputs a longitudinal force. The
force and moment become left and right wheel torques (skid steering: M_z = (F_R - F_L) b / 2),
smoothed by a first-order filter so the commands do not chatter.

Traction control (``slip_limit``, off by default): on soft soil a side's torque beyond what the
soil can carry spins its wheels up (slip ratio i = 1 - v / (omega R) towards 1), which costs
energy and, through combined slip, the side's lateral force (Wong 2008, "Theory of Ground
Vehicles", Sec. 2.4 and 6.1). The yaw-rate loop then works through a lag and can fall into a
limit cycle, one side spinning after the other. Each side's slip speed, its wheels' mean
surface speed less the ground speed of that side (v -+ r b / 2), is held under
i / (1 - i) |v_side| + floor, the slip speed at the ratio ``slip_limit`` (braking: i |v_side| +
floor): the excess cuts the side's torque by ``slip_gain`` x max torque per m/s, never past
zero. While it cuts, the PI integrators hold.

Turning adaptation (``turning_adaptation``, off by default): the turning feed-forward is the
tire model's resistance on hard ground, and soft soil resists a turn less, so on clay the loop
overshoots its yaw-rate target several times before the PI integral unwinds. From the yaw
balance I dr/dt = M_applied - M_resist over the last control step, the resistance the ground
showed, M_applied - I dr/dt, is compared with the model's at the measured yaw rate; their
ratio, low-passed with the time constant ``turning_adaptation`` and bounded to
ADAPTATION_BOUNDS, scales the feed-forward (a disturbance observer on the yaw axis, its
estimate used as a gain on the model: Ohnishi, Shibata and Murakami 1996, IEEE/ASME Trans.
Mechatronics 1(1)). It learns only while the turn is large enough to tell (the model's moment
above ADAPTATION_MIN_TURN of its fully sliding value); on a straight it holds.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from skidsteer_env.config.navigator import NavigatorConfig
from skidsteer_env.config.vehicle import VehicleConfig, wheel_centre_design
from skidsteer_env.control.path import Path, Projection, wrap_angle
from skidsteer_env.control.traction import side_ground_speeds, slip_limited
from skidsteer_env.vehicle.drive import DriveCommand
from skidsteer_env.wheels import WHEELS

WHEELS_PER_SIDE = int(WHEELS.left.sum())  # a side's force is shared equally by its wheels


@dataclass
class TrackingErrors:
    """Errors at the last control step."""

    s: float = 0.0  # progress along the path, m
    cross_track: float = 0.0  # m, + left of the path
    heading: float = 0.0  # rad, vehicle yaw minus path heading
    speed_target: float = 0.0  # m/s
    history: list[tuple[float, float, float]] = field(default_factory=list)


class Navigator:
    """Drives ``path`` at ``speed`` (m/s; or the path's speed profile) with left/right torques."""

    ADAPTATION_BOUNDS = (0.1, 1.5)  # the feed-forward's online scale, of the tire model's
    ADAPTATION_MIN_TURN = 0.15  # learn while the model's moment exceeds this of its sliding one

    def __init__(
        self,
        path: Path,
        vehicle: VehicleConfig,
        cfg: NavigatorConfig | None = None,
        speed: float = 5.0,
        gravity: float = 9.81,
    ) -> None:
        if not math.isfinite(speed) or speed <= 0:
            raise ValueError(f"speed must be > 0 m/s, got {speed!r}")
        self.path = path
        self.cfg = cfg or NavigatorConfig()
        self.speed = float(speed)
        self.gravity = gravity
        centres = np.array([wheel_centre_design(vehicle.roadarms[w]) for w in WHEELS.names])
        self.track = float(np.mean(centres[:3, 1]) - np.mean(centres[3:, 1]))
        self.radius = vehicle.tire.radius
        unsprung = vehicle.roadarm.mass + vehicle.wheel.mass
        self.mass = vehicle.total_mass + 6 * vehicle.wheel.spin_inertia / self.radius**2
        self.yaw_inertia = vehicle.chassis.inertia[2] + unsprung * float(
            np.sum(centres[:, 0] ** 2 + centres[:, 1] ** 2)
        )
        self.rolling = vehicle.tire.rolling_resistance * vehicle.total_mass * gravity
        self.aero_k = 0.5 * vehicle.aero.air_density * vehicle.aero.cd_a
        self.max_torque = vehicle.drive.max_wheel_torque
        self._sides = (WHEELS.left, WHEELS.right)
        self.max_curvature = np.abs(path.curvature())
        load = vehicle.total_mass * gravity / 6.0
        lat = vehicle.tire.force_slip.lateral.nominal
        self._ff_x = np.abs(centres[:, 0])
        self._ff_stiffness = lat.initial_slope * load
        self._ff_sliding = lat.sliding * load
        self._ff_full = float(np.sum(self._ff_x * self._ff_sliding))  # every wheel sliding, N m
        self.reset()

    def reset(self) -> None:
        self.errors = TrackingErrors()
        self._s_hint: float | None = 0.0  # starts at the path start (a closed loop ends there too)
        self._speed_int = 0.0
        self._yaw_int = 0.0
        self._torque = np.zeros(2)
        self._saturated = False
        self.turning_scale = 1.0  # the feed-forward's online scale (turning_adaptation)
        self._last_yaw_rate: float | None = None

    @property
    def done(self) -> bool:
        """True once the vehicle has reached the end of the path."""
        return self.errors.s >= self.path.length - 0.5

    def locate(self, x: float, y: float) -> Projection:
        """Where the point (``x``, ``y``) m lies on the path, searched near the last place found
        (a control step's, or the last ``locate``'s): the search moves on with it."""
        proj = self.path.project(x, y, self._s_hint)
        self._s_hint = proj.s
        return proj

    def target_speed(self, s: float, lookahead: float) -> float:
        """User speed (or profile), lowered for the sharpest curve within the look-ahead."""
        v = self.path.speed_at(s, self.speed)
        lo, hi = np.searchsorted(self.path.s, [s, s + 2.0 * lookahead + 5.0])
        k = float(self.max_curvature[lo : hi + 1].max()) if hi >= lo else 0.0
        if k > 1e-6:
            v = min(v, math.sqrt(self.cfg.lateral_accel_limit / k))
        return v

    def turning_resistance(self, yaw_rate: float, speed: float) -> float:
        """Feed-forward yaw moment (N m) the tires resist a turn at ``yaw_rate`` with:
        each wheel at distance x from the yaw axis slides sideways at x r; its lateral force
        rises with the cornering stiffness C (N per unit slip, slip = x r / v) and saturates at
        the sliding force F_s (Wong and Chiang 2001: steering resistance is contact-patch
        shear): M = sum |x| F_s tanh(C |x| r / (F_s max(v, v0)))."""
        v = max(abs(speed), self.cfg.feedforward_speed_floor)
        arg = self._ff_stiffness * self._ff_x * yaw_rate / (self._ff_sliding * v)
        return self.cfg.turning_feedforward * float(
            np.sum(self._ff_x * self._ff_sliding * np.tanh(arg))
        )

    def traction_limited(self, torque: np.ndarray, state) -> np.ndarray:
        """The (left, right) torques, N m, cut where a side slips past ``slip_limit`` (module
        docstring); ``state``: the :class:`VehicleState`."""
        cfg = self.cfg
        ground = side_ground_speeds(state, self.track)
        surface = np.array([np.mean(state.wheel_speed[side]) for side in self._sides])
        return slip_limited(torque, surface * self.radius - ground, ground,
                            float(cfg.slip_limit), cfg.slip_gain * self.max_torque,
                            cfg.slip_speed_floor)  # fmt: skip

    def __call__(self, sim) -> DriveCommand:
        """Controller for :meth:`Simulator.run` (called every 1/control_rate s)."""
        return self.command(sim.state, 1.0 / self.cfg.control_rate)

    def command(self, state, dt: float) -> DriveCommand:
        """Left/right wheel torques for the vehicle ``state`` (a :class:`VehicleState`)."""
        cfg = self.cfg
        x, y = float(state.position[0]), float(state.position[1])
        yaw = float(state.rpy[2])
        v = float(state.velocity_body[0])
        proj = self.locate(x, y)
        lookahead = max(cfg.lookahead_min, cfg.lookahead_time * abs(v))
        target = self.path.point_at(proj.s + lookahead)
        dx, dy = target[0] - x, target[1] - y
        bearing = wrap_angle(math.atan2(dy, dx) - yaw)
        dist = max(math.hypot(dx, dy), 1e-3)
        v_ref = self.target_speed(proj.s, lookahead)
        # Steering: pure pursuit yaw-rate target (tracked by rate_loops).
        v_steer = max(abs(v), 1.0)
        r_ref = float(
            np.clip(2.0 * v_steer * math.sin(bearing) / dist, -cfg.max_yaw_rate, cfg.max_yaw_rate)
        )
        torque = self.rate_loops(state, r_ref, v_ref, dt)
        self.record_errors(proj, yaw, v_ref)
        return DriveCommand.sides(float(torque[0]), float(torque[1]))

    def record_errors(self, proj: Projection, yaw: float, v_ref: float) -> None:
        """This control step's ``errors``: progress, cross-track and heading error at ``proj``
        for the vehicle's ``yaw`` (rad), and the speed target ``v_ref`` (m/s)."""
        self.errors.s = proj.s
        self.errors.cross_track = proj.lateral
        self.errors.heading = wrap_angle(yaw - proj.heading)
        self.errors.speed_target = v_ref

    def rate_loops(self, state, r_ref: float, v_ref: float, dt: float) -> np.ndarray:
        """The inner loops every path tracker here shares: yaw-rate PI with the turning
        feed-forward -> yaw moment, speed PI with resistance feed-forward -> force, both to
        (left, right) wheel torques (N m, the filter's state: do not modify), traction-limited
        when ``slip_limit`` is set and smoothed; ``r_ref`` rad/s, ``v_ref`` m/s, ``dt`` s."""
        cfg = self.cfg
        v, r = float(state.velocity_body[0]), float(state.omega_body[2])
        if cfg.turning_adaptation is not None:
            self.adapt_turning(r, v, dt)
        r_err = r_ref - r
        moment = self.turning_scale * self.turning_resistance(r_ref, v) + self.yaw_inertia * (
            cfg.yaw_rate_kp * r_err + cfg.yaw_rate_ki * self._yaw_int
        )
        limit = cfg.yaw_moment_limit
        saturated = abs(moment) >= limit or self._saturated
        if not saturated or moment * r_err < 0:
            self._yaw_int += r_err * dt
        moment = float(np.clip(moment, -limit, limit))
        # Speed: PI on forward speed plus rolling resistance, drag and grade feed-forward.
        v_err = v_ref - v
        accel = cfg.speed_kp * v_err + cfg.speed_ki * self._speed_int
        clipped = float(np.clip(accel, -cfg.max_decel, cfg.max_accel))
        if (clipped == accel and not self._saturated) or accel * v_err < 0:
            self._speed_int += v_err * dt
        # gravity along the body x axis (pitch is positive nose down, i.e. downhill)
        gravity_along = self.gravity * math.sin(float(state.rpy[1]))
        feed = self.rolling * math.tanh(v / 0.5) + self.aero_k * v * abs(v)
        force = self.mass * (clipped - gravity_along) + feed
        # Allocation to the sides and smoothing.
        f_right = 0.5 * force + moment / self.track
        f_left = 0.5 * force - moment / self.track
        wheel_torque = np.array([f_left, f_right]) * self.radius / WHEELS_PER_SIDE
        raw = np.clip(wheel_torque, -self.max_torque, self.max_torque)
        if cfg.slip_limit is not None:
            limited = self.traction_limited(raw, state)
            self._saturated = bool(np.any(limited != raw))
            raw = limited
        tau = cfg.torque_time_constant
        alpha = 1.0 if tau <= 0 else 1.0 - math.exp(-dt / tau)
        self._torque += alpha * (raw - self._torque)
        return self._torque

    def applied_yaw_moment(self) -> float:
        """The yaw moment (N m) the last torques ask of the wheels: (F_R - F_L) b / 2."""
        side_force = (self._torque[1] - self._torque[0]) * WHEELS_PER_SIDE / self.radius
        return float(side_force) * self.track / 2.0

    def adapt_turning(self, yaw_rate: float, speed: float, dt: float) -> None:
        """Update ``turning_scale`` from the last control step (module docstring): the yaw
        moment the ground took, M_applied - I dr/dt, over the tire model's at ``yaw_rate``
        (rad/s) and ``speed`` (m/s); ``dt`` s since the last call."""
        last, self._last_yaw_rate = self._last_yaw_rate, yaw_rate
        model = self.turning_resistance(yaw_rate, speed)
        if last is None or dt <= 0 or not abs(model) > self.ADAPTATION_MIN_TURN * self._ff_full:
            return
        shown = self.applied_yaw_moment() - self.yaw_inertia * (yaw_rate - last) / dt
        lo, hi = self.ADAPTATION_BOUNDS
        ratio = min(max(shown / model, lo), hi)
        gain = 1.0 - math.exp(-dt / float(self.cfg.turning_adaptation))
        self.turning_scale += gain * (ratio - self.turning_scale)
