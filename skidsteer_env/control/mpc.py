"""Linear time-varying model-predictive path tracking for the skid steer, solved by OSQP.

Model (path frame, the vehicle centre): lateral error e (m, + left of the path), heading error
psi = yaw - path heading (rad) and yaw rate r (rad/s), driven by the commanded yaw rate u:

    de/dt   = v sin(psi) + v_y,          v_y = -x_icr r
    dpsi/dt = r - kappa v / (1 - kappa e)
    dr/dt   = (u - r) / tau

* Slip: a skid steer turns about an instantaneous centre of rotation (ICR) shifted ahead of its
  centre by x_icr, so the centre slides outward at v_y = -x_icr r (Martinez, Mandow, Morales,
  Pedraza and Garcia-Cerezo 2005, "Approximating kinematics for tracked mobile robots", IJRR
  24(10), the ICR-based kinematics; Pentzer, Brennan and Reichard 2014, JFR 31(1), its online
  estimate). The lateral tire forces of the shifted ICR carry the centripetal force m v r: with
  the tires' lateral stiffness C_y (N per unit slip, all six wheels, the navigator's tire data)
  a wheel at x slides at r (x - x_icr) and sum_i C_y,i r x_icr / v = m v r gives
  x_icr = m v^2 / C_y, scaled by ``slip_scale`` (soft soil, sliding tires: larger).
* tau = ``yaw_time_constant`` (s, default 0.2), None: 1 / ``yaw_rate_kp`` = 0.5 s, the yaw-rate
  PI loop's gain alone. With its turning feed-forward (``Navigator.rate_loops``) the loop
  answers a target step within 63 % of where it settles in 0.13-0.18 s on asphalt and
  0.18-0.27 s on sandy loam and dry sand at 2-8 m/s (0.2 s matches); it settles near twice
  its target on those soils and several times it on clay (the feed-forward expects
  hard-ground tires; ``turning_adaptation`` corrects it), which no first-order lag matches. A
  model slower than the loop over-asks, and the command swings from step to step.
* psi uses the path's segment heading, which steps at every waypoint and the plan with it;
  ``smooth_heading`` (default on) takes the tangent interpolated linearly between segment
  middles instead (``Path.smooth_heading_at``).
* Linearised about the path (e = psi = 0, r = r_path = kappa v) at the speeds v_k and
  curvatures kappa_k predicted along the horizon (v_k: the present speed target, which looks
  ahead for curves, approached at the speed loop's acceleration limits), discretised per
  step h by the second-order series A_d = I + A h + A^2 h^2 / 2, B_d = (I h + A h^2 / 2) B.

Cost over N steps: sum w_k [q_e e_k^2 + q_psi (psi_k - psi_ss,k)^2] + q_u (u_k - r_path,k)^2
+ q_du (u_k - u_k-1)^2, w_N = ``terminal_factor``, psi_ss = x_icr r_path / v the heading that
holds e steady against the slip. Bounds: |u_k| <= min(max_yaw_rate, max_lateral_accel / v_k)
(the lateral acceleration v u), |u_k - u_k-1| <= max_yaw_accel h (the first step: the control
step since the last command). The QP (states and inputs as variables, sparse) is set up once;
each control step updates its matrix values, linear cost and bounds and OSQP (Stellato et al.
2020, "OSQP: an operator splitting solver for quadratic programs", Math. Prog. Comp.) solves
it warm-started. A solve that is not "solved" keeps the previous plan, shifted one step, and
counts in ``failures``. The first input u_0 goes to the navigator's yaw-rate and speed loops.
"""

from __future__ import annotations

import time

import numpy as np
import osqp
from scipy import sparse

from skidsteer_env.config.trackers import MpcConfig
from skidsteer_env.control.path import Projection, wrap_angle
from skidsteer_env.control.tracker import SteeringTracker

NX = 3  # e, psi, r
V_FLOOR = 1.0  # m/s: the model's speed at least this (it steers from rest, as the navigator)
SOLVED = ("solved", "solved inaccurate")


class LinearModelMPC(SteeringTracker):
    """The MPC tracker (module docstring); ``cfg``: MpcConfig. ``plan``: the last plan's inputs
    u (N,) rad/s; ``failures``: solves that kept the previous plan; ``solve_times``: s each."""

    cfg: MpcConfig

    def __init__(self, path, vehicle, cfg: MpcConfig | None = None, **kwargs) -> None:
        super().__init__(path, vehicle, cfg or MpcConfig(), **kwargs)
        self._lateral_stiffness = 6.0 * self._ff_stiffness
        self._qp = _TrackingQP(self.cfg)

    def reset(self) -> None:
        super().reset()
        n = self.cfg.horizon_steps
        self.plan = np.zeros(n)
        self.failures = 0
        self.solve_times: list[float] = []
        self._u_prev = 0.0

    def yaw_rate_target(self, state, proj: Projection, v_ref: float, dt: float) -> float:
        cfg = self.cfg
        v, kappa = self._horizon(proj.s, float(state.velocity_body[0]), v_ref)
        x_icr = cfg.slip_scale * self.mass * v * v / self._lateral_stiffness
        heading = self.path_heading(proj.s, proj.heading)
        x0 = np.array([proj.lateral, wrap_angle(float(state.rpy[2]) - heading),
                       float(state.omega_body[2])])  # fmt: skip
        u_max = np.minimum(cfg.max_yaw_rate, cfg.max_lateral_accel / v)
        u_prev = min(max(self._u_prev, -u_max[0]), u_max[0])
        start = time.perf_counter()
        u, ok = self._qp.solve(x0, v, kappa, x_icr, u_max, u_prev, cfg.max_yaw_accel * dt)
        self.solve_times.append(time.perf_counter() - start)
        if ok:
            self.plan = u
        else:
            self.failures += 1
            self.plan = np.append(self.plan[1:], self.plan[-1])
        self._u_prev = float(self.plan[0])
        return self._u_prev

    def _horizon(self, s0: float, v0: float, v_ref: float) -> tuple[np.ndarray, np.ndarray]:
        """Speeds (m/s) and path curvatures (1/m) at the N steps ahead: the speed target
        ``v_ref`` (m/s; it already looks 2 L + 5 m ahead for curves) approached from ``v0`` at
        the speed loop's acceleration limits."""
        cfg = self.cfg
        h, n = cfg.horizon_step, cfg.horizon_steps
        v0 = max(v0, V_FLOOR)
        rate = cfg.max_accel if v_ref > v0 else -cfg.max_decel
        steps = v0 + rate * h * np.arange(n)
        v = np.maximum(np.minimum(steps, v_ref) if rate > 0 else np.maximum(steps, v_ref), V_FLOOR)
        s_k = s0 + np.concatenate(([0.0], np.cumsum(v[:-1]) * h))
        return v, self.curvature_at(s_k)


def model_time_constant(cfg: MpcConfig) -> float:
    """tau (s) of the model's yaw-rate response: ``yaw_time_constant``, else 1 / yaw_rate_kp."""
    if cfg.yaw_time_constant is not None:
        return float(cfg.yaw_time_constant)
    return 1.0 / max(cfg.yaw_rate_kp, 1e-3)


class _TrackingQP:
    """The QP of one horizon: variables z = (x_1..x_N, u_0..u_N-1), OSQP set up once."""

    def __init__(self, cfg: MpcConfig) -> None:
        self.cfg = cfg
        n = cfg.horizon_steps
        self.n = n
        self.nu0 = NX * n  # index of u_0 in z
        rows, cols = self._pattern()
        ids = np.arange(1, len(rows) + 1, dtype=float)
        pattern = sparse.csc_matrix((ids, (rows, cols)), shape=(NX * n + 2 * n, 4 * n))
        self._order = pattern.data.astype(int) - 1  # CSC position -> our entry
        self._a = sparse.csc_matrix((np.ones(len(rows)), pattern.indices, pattern.indptr),
                                    shape=pattern.shape)  # fmt: skip
        self._weights = self._cost_weights()
        self.solver = osqp.OSQP()
        lo, hi = np.zeros(self._a.shape[0]), np.zeros(self._a.shape[0])
        self._entries = np.empty(len(rows))
        # the bound and rate rows' entries are constant: per k, u_k in its box row, u_k and
        # (k >= 1) -u_k-1 in its rate row
        fixed = np.concatenate(([1.0, 1.0], np.tile([1.0, 1.0, -1.0], n - 1)))
        self._entries[len(rows) - len(fixed) :] = fixed
        self.solver.setup(
            self._hessian(), np.zeros(4 * n), self._a, lo, hi, warm_starting=True, verbose=False,
            polishing=False, eps_abs=1e-4, eps_rel=1e-4, max_iter=cfg.solver_max_iter,
        )  # fmt: skip
        self._first = True

    def _pattern(self) -> tuple[np.ndarray, np.ndarray]:
        """Row and column of every matrix entry, in the order :meth:`_values` fills them: per
        step k the identity on x_k+1, -A_k (3 x 3) on x_k (k >= 1), -B_k (3) on u_k; then the
        rows u_k (bounds) and u_k - u_k-1 (rate)."""
        n, rows, cols = self.n, [], []
        for k in range(n):
            r0 = NX * k
            for i in range(NX):
                rows.append(r0 + i)
                cols.append(r0 + i)
            if k >= 1:
                for i in range(NX):
                    for j in range(NX):
                        rows.append(r0 + i)
                        cols.append(NX * (k - 1) + j)
            for i in range(NX):
                rows.append(r0 + i)
                cols.append(self.nu0 + k)
        box, rate = NX * n, NX * n + n
        for k in range(n):
            rows.append(box + k)
            cols.append(self.nu0 + k)
            rows.append(rate + k)
            cols.append(self.nu0 + k)
            if k >= 1:
                rows.append(rate + k)
                cols.append(self.nu0 + k - 1)
        return np.array(rows), np.array(cols)

    def _cost_weights(self) -> np.ndarray:
        """Per step k = 1..N the weights (q_e, q_psi) of x_k: (N, 2)."""
        cfg = self.cfg
        w = np.tile([cfg.weight_lateral, cfg.weight_heading], (self.n, 1))
        w[-1] *= cfg.terminal_factor
        return w

    def _hessian(self) -> sparse.csc_matrix:
        """P (upper triangle) of 1/2 z' P z: the constant weights."""
        cfg, n = self.cfg, self.n
        diag_x = np.zeros(NX * n)
        diag_x[0::NX], diag_x[1::NX] = self._weights[:, 0], self._weights[:, 1]
        # u block: q_u I + q_du D'D with D the first differences (u_-1 is known: its square
        # is a constant, its cross term is linear)
        main = np.full(n, cfg.weight_rate + 2.0 * cfg.weight_rate_change)
        main[-1] -= cfg.weight_rate_change
        off = np.full(n - 1, -cfg.weight_rate_change)
        hu = sparse.diags([main, off, off], [0, 1, -1])
        full = sparse.block_diag([sparse.diags(diag_x), hu]) * 2.0
        return sparse.triu(full, format="csc")

    def _values(self, v, kappa, x_icr) -> np.ndarray:
        """The matrix entries in :meth:`_pattern`'s order, with the per-step offsets c_k."""
        h, tau = self.cfg.horizon_step, model_time_constant(self.cfg)
        n = self.n
        a = np.zeros((n, NX, NX))
        a[:, 0, 1], a[:, 0, 2] = v, -x_icr
        a[:, 1, 0], a[:, 1, 2] = -kappa * kappa * v, 1.0
        a[:, 2, 2] = -1.0 / tau
        b = np.zeros((n, NX))
        b[:, 2] = 1.0 / tau
        c = np.zeros((n, NX))
        c[:, 1] = -kappa * v
        eye = np.eye(NX)
        a2 = a @ a
        ad = eye + a * h + a2 * (0.5 * h * h)
        m = eye * h + a * (0.5 * h * h)
        bd = np.einsum("kij,kj->ki", m, b)
        cd = np.einsum("kij,kj->ki", m, c)
        out = self._entries
        pos = 0
        for k in range(n):
            out[pos : pos + NX] = 1.0
            pos += NX
            if k >= 1:
                out[pos : pos + NX * NX] = -ad[k].ravel()
                pos += NX * NX
            out[pos : pos + NX] = -bd[k]
            pos += NX
        return ad, cd

    def solve(self, x0, v, kappa, x_icr, u_max, u_prev, first_rate):
        """The plan's inputs u (N,) rad/s and whether OSQP solved it."""
        cfg, n = self.cfg, self.n
        ad, cd = self._values(v, kappa, x_icr)
        eq = cd.copy()
        eq[0] += ad[0] @ x0
        r_path = kappa * v
        psi_ss = x_icr * r_path / v
        q = np.zeros(4 * n)
        q[1 : NX * n : NX] = -2.0 * self._weights[:, 1] * psi_ss
        q[self.nu0 :] = -2.0 * cfg.weight_rate * r_path
        q[self.nu0] -= 2.0 * cfg.weight_rate_change * u_prev
        rate = np.full(n, cfg.max_yaw_accel * cfg.horizon_step)
        rate[0] = first_rate
        lo = np.concatenate((eq.ravel(), -u_max, -rate))
        hi = np.concatenate((eq.ravel(), u_max, rate))
        lo[NX * n + n] += u_prev
        hi[NX * n + n] += u_prev
        self.solver.update(q=q, l=lo, u=hi, Ax=self._entries[self._order])
        res = self.solver.solve(raise_error=False)
        ok = res.info.status in SOLVED and res.x is not None and np.all(np.isfinite(res.x))
        return (np.asarray(res.x[self.nu0 :]).copy() if ok else None), ok
