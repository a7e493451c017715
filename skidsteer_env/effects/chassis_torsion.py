"""A torsionally compliant chassis: front and rear halves joined about the vehicle x axis by a
torsional spring-damper, T = -k phi - c phi' on the twist joint (phi the front part's twist
relative to the rear, about +x). The paper (Sec. 4) names chassis flexibility as the cause of
the per-motor torque differences of its skid-turn test; under a diagonal load (one end's
wheels pushed up on one side, the other end's on the other) a static twist phi = M / k sets
in. Ladder-frame trucks have 1-10 kN m/deg (0.06-0.6 MN m/rad); welded box hulls of military
vehicles are stiffer, 1-10 MN m/rad (Happian-Smith, An Introduction to Modern Vehicle Design,
ch. 5; Chrono's ChChassisConnectorTorsion is the same element). The chassis mass and inertia
are shared between the parts (:mod:`skidsteer_env.vehicle.multibody`); the roadarms ahead of
the cut hang from the front part.

Integration. The twist joint is light (its effective inertia J, the inverse of the joint's
entry of the inverse mass matrix, is ~600 kg m^2 on the prototype), so the spring-damper is
stiff: an explicit torque on PyBullet's semi-implicit Euler step h is stable only for
c h / J < 2 and sqrt(k / J) h < 2, i.e. c < 6e5 and k < 1e7 at 4 ms, c < 1e5 and k < 2e6 at
12 ms, where the bounds go to 1e6 and 1e8. Bullet's own answer for its spring constraint
(btGeneric6DofSpring2Constraint) is to clip the stiffness to J / (16 h^2) and the damping to
J / h, which changes the model the user asked for; its joint motor (POSITION_CONTROL) is a
velocity constraint with dimensionless gains, whose torque would need the same J to mean
k and c, and which the energy ledger would see only after the step. So the torque is made
backward-Euler consistent instead (linearly implicit, as in Baraff and Witkin, Large steps in
cloth simulation, SIGGRAPH 1998): the torque of the step is the spring-damper at the end of
the step, T = -k phi_1 - c phi'_1, with phi'_1 = phi' + h (phi'' + (T - T_0) / J) and
phi_1 = phi + h phi'_1, where phi'' is the joint's acceleration over the last step and T_0
the torque applied in it (so the other loads on the joint, from the tires and the suspension,
are taken as in the last step). Solved for T:

    T (1 + h s / J) = -k phi - s (phi' + h phi'') + (h s / J) T_0,    s = c + h k.

It is exact in statics (T = -k phi), tends to the explicit torque as h -> 0, and is stable
for every k and c when the J it uses is somewhat below the true one: a linear analysis of the
step with the lagged loads (k 1e4-1e8, c 0-1e6, an explicit elastic load up to 3e6 N m/rad
beside it, h 0.5-12 ms) is stable for 0.5-0.9 times the true J, not for 1.0 at 12 ms. J is
the two chassis parts' alone (:func:`twist_inertia`), 0.72-0.86 of the whole vehicle's. The
energy ledger books the torque actually applied, so the balance closes; the damping the
implicit step adds is booked as this account's loss.
"""

from __future__ import annotations

import math

import numpy as np
import pybullet as pb

from skidsteer_env.config.base import KeyedValueError, Section
from skidsteer_env.effects import Effect, Size, param, register


@register
class ChassisTorsion(Effect):
    id = "chassis_torsion"
    description = "front and rear chassis halves joined about x by a torsional spring-damper"
    stage = "body"
    sizes = (Size("stiffness_nm_per_rad", 1.0e8, 1.0e4, 1.0e8, log=True),)
    signals = ("chassis_twist_deg",)

    class Params(Section):
        stiffness_nm_per_rad: float = param(
            2.0e6, 1.0e4, 1.0e8, "N m/rad", "torsional stiffness of the chassis"
        )
        damping_nm_s_per_rad: float = param(
            2.0e4, 0.0, 1.0e6, "N m s/rad", "torsional damping of the chassis"
        )
        split_x_m: float = param(
            0.0, -0.75, 0.75, "m",
            "x of the cut (vehicle frame); roadarms ahead hang in front (the cut must leave "
            "roadarm pivots on both sides: the prototype's are at x = -0.8, 0.7 and 0.8 m)",
        )  # fmt: skip
        axis_z_m: float = param(0.35, -0.5, 1.5, "m", "height of the twist axis (vehicle frame)")

    @classmethod
    def check(cls, cfg, params):
        xs = [arm.pivot[0] for arm in cfg.roadarms.values()]
        if not min(xs) <= params.split_x_m < max(xs):
            raise KeyedValueError(
                "split_x_m",
                f"a cut at x = {params.split_x_m} m leaves one chassis part without wheels",
                f"{min(xs)} <= x < {max(xs)} m (the roadarm pivots)",
            )

    @classmethod
    def structure(cls, params):
        return {"x": params.split_x_m, "axis_z": params.axis_z_m}

    def bind(self, build):
        self.account = build.account(self.id)
        row = build.loads.joint_torques(self.account.row)
        self.joint = build.state.joint("twist")
        self.torque = row[self.joint : self.joint + 1]
        body = build.body
        self.inertia = twist_inertia(body.client, body.body, body.twist_joint)
        self._body = body
        self.reset()

    def reset(self):
        # The simulator places only the roadarm and wheel joints; the twist joint is this
        # effect's, so it starts untwisted here (no twist carried over from the last run).
        body = self._body
        pb.resetJointState(body.body, body.twist_joint, 0.0, 0.0, physicsClientId=body.client)
        self._last_rate = None
        self._last_torque = 0.0

    def compute(self, st):
        j = st.joints[self.joint]
        phi, rate = float(j["position"]), float(j["velocity"])
        last = rate if self._last_rate is None else self._last_rate
        torque = implicit_spring_damper(
            phi, rate, last, self._last_torque, self.params.stiffness_nm_per_rad,
            self.params.damping_nm_s_per_rad, self.inertia, st.dt,
        )  # fmt: skip
        self.torque[0] = torque
        self._last_rate, self._last_torque = rate, torque

    def stored_energy(self, st):
        phi = float(st.joints["position"][self.joint])
        return {self.id: 0.5 * self.params.stiffness_nm_per_rad * phi * phi}

    def record(self, row, st):
        row["chassis_twist_deg"] = math.degrees(float(st.joints["position"][self.joint]))


def implicit_spring_damper(
    phi: float, rate: float, last_rate: float, last_torque: float, k: float, c: float,
    inertia: float, h: float,
) -> float:  # fmt: skip
    """The backward-Euler consistent torque (N m) of a spring-damper k (N m/rad), c
    (N m s/rad) on a joint at angle ``phi`` (rad) and rate ``rate`` (rad/s), whose rate was
    ``last_rate`` a step ``h`` (s) ago under ``last_torque`` (module docstring); ``inertia``
    is the joint's effective inertia (kg m^2)."""
    s = c + h * k
    d = h * s / inertia
    return (-k * phi - s * (2.0 * rate - last_rate) + d * last_torque) / (1.0 + d)


def twist_inertia(client: int, body: int, joint: int) -> float:
    """Effective inertia (kg m^2) of the twist ``joint`` of a split chassis at its present pose:
    1 / (M^-1)_qq of the two chassis parts alone (the base free; the parts' masses, CGs and
    principal inertias as PyBullet holds them), what a torque on the joint alone accelerates.
    The roadarms and wheels left out only add kinetic energy at a given twist rate (the
    effective inertia is the least 2 KE over the other velocities at unit twist rate), so this
    is a lower bound of the whole vehicle's: 0.72-0.86 of it on the prototype over the cut's
    bounds (PyBullet's ``calculateMassMatrix`` gives the whole one but rejects some split
    bodies' inertia tensors for round-off asymmetry)."""
    base_at, base_quat = pb.getBasePositionAndOrientation(body, physicsClientId=client)
    link = pb.getLinkState(body, joint, computeForwardKinematics=1, physicsClientId=client)
    base, cg, pivot = np.array(base_at), np.array(link[0]), np.array(link[4])
    axis = _rotation(link[5])[:, 0]
    mass = np.zeros((7, 7))  # generalized velocities: base CG v, base w, twist rate
    for part, at, quat in ((-1, base, base_quat), (joint, cg, link[1])):
        info = pb.getDynamicsInfo(body, part, physicsClientId=client)
        jac = np.zeros((6, 7))  # (v, w) of the part's CG
        jac[:3, :3] = jac[3:, 3:6] = np.eye(3)
        if part == joint:
            jac[:3, 3:6] = -_cross_matrix(at - base)
            jac[:3, 6] = np.cross(axis, at - pivot)
            jac[3:, 6] = axis
        rot = _rotation(quat)
        spatial = np.zeros((6, 6))
        spatial[:3, :3] = info[0] * np.eye(3)
        spatial[3:, 3:] = rot @ np.diag(info[2]) @ rot.T
        mass += jac.T @ spatial @ jac
    return 1.0 / float(np.linalg.inv(mass)[6, 6])


def _rotation(quat) -> np.ndarray:
    return np.array(pb.getMatrixFromQuaternion(quat)).reshape(3, 3)


def _cross_matrix(r: np.ndarray) -> np.ndarray:
    """The matrix of r x (.)."""
    return np.array([[0.0, -r[2], r[1]], [r[2], 0.0, -r[0]], [-r[1], r[0], 0.0]])
