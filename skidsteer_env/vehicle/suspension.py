"""Roadarm suspension: strut spring-dampers and progressive bump stops, as roadarm joint torques.

Each roadarm turns about the vehicle y axis at its pivot; q is its joint angle from the design
position (a positive q turns the arm about +y: it lowers a leading arm's wheel and raises a
trailing arm's). The strut acts along the line from its chassis point S to its arm point A(q).
A force pair along one line between two bodies does exactly the virtual work of the joint
torque ``tau = F dL/dq``, so the strut is applied as that torque (equal and opposite on chassis
and arm, as PyBullet applies joint torques): exact, and one call for six struts.

Bump stops limit the wheel's vertical travel z_w relative to the chassis (``jounce`` up,
``rebound`` down) with a progressive spring F = k d (1 + p (d/d0)^2) plus damping while engaged,
applied as ``tau = F dz_w/dq``. The kernel is compiled with numba and loops over the wheels.

Each wheel has its own strut and stop values (the config's common values, changed per axle and
per wheel), so the static load split between the axles can be set by the struts' preload. As a
force element (:class:`Suspension`, account ``suspension``) the torques are joint torques on the
roadarm joints; the kernel reads the per-wheel record :data:`SUSPENSION_PARAMS` and writes
:data:`SUSPENSION_OUT`, published as ``st.strut`` (e.g. for strut friction).
"""

from __future__ import annotations

import math

import numpy as np

from skidsteer_env.config.vehicle import VehicleConfig
from skidsteer_env.elements.base import Build, ForceElement
from skidsteer_env.elements.state import SubstepState
from skidsteer_env.kernel import kernel
from skidsteer_env.wheels import WHEELS

F8 = np.float64
SUSPENSION_PARAMS = np.dtype(
    [
        ("pivot_x", F8),  # roadarm pivot, vehicle frame, m
        ("pivot_z", F8),
        ("dir_x", F8),  # unit arm direction (pivot to wheel) at q = 0
        ("dir_z", F8),
        ("length", F8),  # pivot to wheel centre, m
        ("arm_point", F8),  # strut attachment along the arm from the pivot, m
        ("top_x", F8),  # strut's chassis point, m
        ("top_z", F8),
        ("top_dy", F8),  # its lateral offset from the arm plane, m
        ("wheel_z0", F8),  # wheel height below the pivot at q = 0, m
        ("rate", F8),  # strut spring rate, N/m
        ("damping", F8),  # N s/m
        ("free_length", F8),  # m
        ("rebound_factor", F8),  # rebound / bump damping
        ("jounce", F8),  # wheel travel to the jounce stop, m
        ("rebound", F8),  # ... to the rebound stop, m
        ("stop_rate", F8),  # bump stop rate at the wheel, N/m
        ("stop_damping", F8),  # N s/m
        ("progressive", F8),  # cubic hardening factor
        ("progressive_length", F8),  # m
    ]
)
SUSPENSION_OUT = np.dtype(
    [
        ("torque", F8),  # roadarm joint torque, N m
        ("strut_force", F8),  # + pushes apart, N
        ("strut_length", F8),  # m
        ("strut_rate", F8),  # extension rate, m/s
        ("strut_lever", F8),  # dL/dq, m/rad
        ("bump_force", F8),  # on the wheel, + up, N
        ("wheel_travel", F8),  # wheel centre rise from design, m
        ("spring_energy", F8),  # strut spring + bump stop elastic energy, J
    ]
)


def suspension_params(cfg: VehicleConfig, arm_dirs: np.ndarray) -> np.ndarray:
    """The per-wheel :data:`SUSPENSION_PARAMS` of a vehicle (``arm_dirs`` (6, 3): unit arm
    directions at q = 0, vehicle frame)."""
    p = np.zeros(WHEELS.count, dtype=SUSPENSION_PARAMS)
    for i, name in enumerate(WHEELS.names):
        a, d = cfg.roadarms[name], arm_dirs[i]
        st, bs = cfg.strut.for_wheel(name), cfg.bump_stop.for_wheel(name)
        p[i] = (
            a.pivot[0], a.pivot[2], d[0], d[2], a.length, a.strut_arm_point,
            a.strut_chassis_point[0], a.strut_chassis_point[2],
            a.strut_chassis_point[1] - a.pivot[1], a.length * d[2],
            st.rate, st.damping, st.free_length, st.rebound_damping_factor,
            bs.jounce, bs.rebound, bs.stiffness, bs.damping, bs.progressive,
            bs.progressive_length,
        )  # fmt: skip
    return p


class Suspension(ForceElement):
    """The six struts and bump stops of a vehicle (account ``suspension``)."""

    name = "suspension"
    stage = "suspension"
    signals = ("roadarm_{w}_deg", "strut_{w}_force_n")

    def __init__(self, cfg: VehicleConfig, arm_dirs: np.ndarray) -> None:
        self.params = suspension_params(cfg, arm_dirs)
        self.out = np.zeros(WHEELS.count, dtype=SUSPENSION_OUT)
        self.view = self.out.view(np.recarray)
        self.arm_torque = np.zeros(WHEELS.count)

    def bind(self, build: Build) -> None:
        row = build.loads.joint_torques(build.account(self.name).row)
        self.arm_torque = row[: WHEELS.count]  # the roadarm joints lead the joint order

    def forces(self, q: np.ndarray, qdot: np.ndarray) -> np.recarray:
        """Strut and bump-stop results (:data:`SUSPENSION_OUT`, as a record view) for roadarm
        angles ``q`` and rates ``qdot`` (rad, rad/s); the torques also go to the loads."""
        suspension_kernel(q, qdot, self.params, self.out, self.arm_torque)
        return self.view

    def compute(self, st: SubstepState) -> None:
        suspension_kernel(st.arm_angle, st.arm_rate, self.params, self.out, self.arm_torque)
        st.strut = self.out

    def stored_energy(self, st: SubstepState) -> dict[str, float]:
        """Strut and stop elastic energy (J) in the present state (evaluated in place: the next
        substep computes its own loads)."""
        self.compute(st)
        return {self.name: float(self.out["spring_energy"].sum())}

    def record(self, row: dict[str, float], st: SubstepState) -> None:
        for i, w in enumerate(WHEELS.names):
            row[f"roadarm_{w}_deg"] = math.degrees(st.arm_angle[i])
            row[f"strut_{w}_force_n"] = self.out["strut_force"][i]

    def wheel_lift(self, q: np.ndarray) -> np.ndarray:
        """Wheel-centre rise relative to the chassis from the design position (m), (6,)."""
        out = np.zeros_like(self.out)
        q = np.asarray(q, dtype=float)
        suspension_kernel(q, np.zeros(len(q)), self.params, out, np.zeros(len(q)))
        return out["wheel_travel"].copy()


@kernel
def suspension_kernel(q, qdot, params, out, arm_torque):
    """Per wheel: strut and bump-stop torque on the roadarm joint (also into ``arm_torque``),
    strut force (+ pushes apart), length, rate and lever, bump force on the wheel (+ up),
    wheel travel (+ up), and the elastic energy of strut spring and bump stop, into ``out``."""
    for i in range(q.shape[0]):
        p, o = params[i], out[i]
        c, s = math.cos(q[i]), math.sin(q[i])
        ux = p.dir_x * c + p.dir_z * s  # arm direction rotated about +y by q
        uz = -p.dir_x * s + p.dir_z * c
        dux, duz = uz, -ux
        dx = p.pivot_x + p.arm_point * ux - p.top_x
        dz = p.pivot_z + p.arm_point * uz - p.top_z
        strut_len = math.sqrt(dx * dx + dz * dz + p.top_dy * p.top_dy)
        dl_dq = p.arm_point * (dx * dux + dz * duz) / strut_len
        ldot = dl_dq * qdot[i]
        c_eff = p.damping * p.rebound_factor if ldot > 0.0 else p.damping
        strut = p.rate * (p.free_length - strut_len) - c_eff * ldot
        travel = p.length * uz - p.wheel_z0
        dz_dq = p.length * duz
        pen = 0.0
        if travel > p.jounce:
            pen = travel - p.jounce
        elif travel < -p.rebound:
            pen = travel + p.rebound
        bump = 0.0
        bk, bp, bd0 = p.stop_rate, p.progressive, p.progressive_length
        if pen != 0.0:
            bump = -bk * pen * (1.0 + bp * (pen / bd0) ** 2) - p.stop_damping * dz_dq * qdot[i]
        o.torque = strut * dl_dq + bump * dz_dq
        arm_torque[i] = o.torque
        o.strut_force = strut
        o.strut_length = strut_len
        o.strut_rate = ldot
        o.strut_lever = dl_dq
        o.bump_force = bump
        o.wheel_travel = travel
        stretch = strut_len - p.free_length
        o.spring_energy = 0.5 * p.rate * stretch * stretch + bk * pen * pen * (
            0.5 + 0.25 * bp * (pen / bd0) ** 2
        )
