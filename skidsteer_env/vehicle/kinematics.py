"""Wheel-centre kinematics of the roadarm chain, from the chassis state and joint coordinates.

Chassis (the multibody base) -> roadarm (revolute about the vehicle y axis at its pivot) ->
wheel (revolute about y at the arm end). With R the chassis rotation (from its quaternion), o
the vehicle-frame origin (CG position minus R times the CG offset), p_i the pivot and a_i the
arm vector (pivot to wheel centre, vehicle frame, at q = 0):

    c_i = o + R (p_i + R_y(q_i) a_i)
    v_i = v + w x (c_i - x_cg) + qd_i (R e_y) x (c_i - (o + R p_i))
    w_i = w + (qd_i + qd_spin_i) R e_y

This is what PyBullet's ``getLinkStates(computeLinkVelocity=1, computeForwardKinematics=1)``
returns for the wheel links (a test holds them to 1e-9), at a fraction of its cost. The kernel
reads the substep's chassis and joint records and the vehicle's :data:`CHAIN` record and fills
the wheel records (:mod:`skidsteer_env.elements.state`).

On a split chassis (``segment`` 1: the roadarm hangs from the front part, which turns by the
twist angle phi about the vehicle x axis through the point x_a) the same chain runs through
R_f = R R_x(phi): c_i = x_cg + R x_a + R_f (p_i - x_a + R_y(q_i) a_i), with the twist rate
adding phi' (R e_x) x (c_i - axis point) to v_i and phi' R e_x to w_i, and the axle R_f e_y.
"""

from __future__ import annotations

import math

import numpy as np

from skidsteer_env.elements.state import fill_records
from skidsteer_env.kernel import kernel

CHAIN = np.dtype(
    [
        ("pivot", np.float64, 3),  # roadarm pivot relative to the CG, vehicle frame, m
        ("arm", np.float64, 3),  # pivot to wheel centre at q = 0, vehicle frame, m
        ("arm_joint", np.int64),  # row of the roadarm joint in the joint record
        ("spin_joint", np.int64),  # row of the wheel spin joint
        ("segment", np.int64),  # 0: the arm hangs from the base, 1: from the front part
        ("twist_joint", np.int64),  # row of the chassis twist joint (segment 1)
        ("axis", np.float64, 3),  # a point of the twist axis relative to the CG (segment 1)
    ]
)


def chain_geometry(
    pivots: np.ndarray, cg: np.ndarray, arm_dirs: np.ndarray, lengths: np.ndarray,
    arm_joints: np.ndarray, spin_joints: np.ndarray, on_front: np.ndarray | None = None,
    twist_joint: int = -1, axis_point: np.ndarray | None = None,
) -> np.ndarray:  # fmt: skip
    """The :data:`CHAIN` record of a vehicle: pivots (N, 3) and the CG (3,) in the vehicle
    frame, unit arm directions (N, 3) at q = 0 with their lengths (N,), the rows of each
    wheel's roadarm and spin joints in the joint record and, on a split chassis, which wheels
    hang from the front part, the twist joint's row and a point of its axis (vehicle frame)."""
    chain = np.zeros(len(lengths), dtype=CHAIN)
    chain["pivot"] = np.asarray(pivots, dtype=float) - np.asarray(cg, dtype=float)
    chain["arm"] = np.asarray(arm_dirs, dtype=float) * np.asarray(lengths)[:, None]
    chain["arm_joint"] = arm_joints
    chain["spin_joint"] = spin_joints
    if on_front is not None:
        chain["segment"] = np.asarray(on_front, dtype=np.int64)
        chain["twist_joint"] = twist_joint
        chain["axis"] = np.asarray(axis_point, dtype=float) - np.asarray(cg, dtype=float)
    return chain


@kernel
def wheel_kinematics(chassis, joints, chain, wheels):
    """Fill the chassis rotation ``chassis.rot`` from its quaternion and, per wheel, the world
    centre, velocity, angular velocity and axle of ``wheels`` from the chassis CG position,
    quaternion (x, y, z, w), velocity and angular velocity and the roadarm and spin joints."""
    c = chassis[0]
    com, lin, ang, rot = c.com, c.lin, c.ang, c.rot
    x, y, z, w = c.quat[0], c.quat[1], c.quat[2], c.quat[3]
    rot[0, 0] = 1.0 - 2.0 * (y * y + z * z)
    rot[0, 1] = 2.0 * (x * y - z * w)
    rot[0, 2] = 2.0 * (x * z + y * w)
    rot[1, 0] = 2.0 * (x * y + z * w)
    rot[1, 1] = 1.0 - 2.0 * (x * x + z * z)
    rot[1, 2] = 2.0 * (y * z - x * w)
    rot[2, 0] = 2.0 * (x * z - y * w)
    rot[2, 1] = 2.0 * (y * z + x * w)
    rot[2, 2] = 1.0 - 2.0 * (x * x + y * y)
    ey0, ey1, ey2 = rot[0, 1], rot[1, 1], rot[2, 1]
    for i in range(chain.shape[0]):
        ch, wh = chain[i], wheels[i]
        if ch.segment != 0:
            _front_wheel(c, joints, ch, wh)
            continue
        q = joints[ch.arm_joint].position
        c_, s_ = math.cos(q), math.sin(q)
        ax, ay, az = ch.arm[0], ch.arm[1], ch.arm[2]
        bx, by, bz = c_ * ax + s_ * az, ay, -s_ * ax + c_ * az  # R_y(q) a
        px, py, pz = ch.pivot[0], ch.pivot[1], ch.pivot[2]
        vel, omega = wh.velocity, wh.omega
        for k in range(3):  # arm pivot and wheel centre relative to the CG, world frame
            rp = rot[k, 0] * px + rot[k, 1] * py + rot[k, 2] * pz
            ra = rot[k, 0] * bx + rot[k, 1] * by + rot[k, 2] * bz
            wh.centre[k] = com[k] + rp + ra
            vel[k] = ra  # temporarily: centre relative to the pivot
            omega[k] = rp + ra  # temporarily: centre relative to the CG
        dx, dy, dz = omega[0], omega[1], omega[2]
        ex, ey, ez = vel[0], vel[1], vel[2]
        r = joints[ch.arm_joint].velocity
        vel[0] = lin[0] + ang[1] * dz - ang[2] * dy + r * (ey1 * ez - ey2 * ey)
        vel[1] = lin[1] + ang[2] * dx - ang[0] * dz + r * (ey2 * ex - ey0 * ez)
        vel[2] = lin[2] + ang[0] * dy - ang[1] * dx + r * (ey0 * ey - ey1 * ex)
        spin = r + joints[ch.spin_joint].velocity
        omega[0] = ang[0] + spin * ey0
        omega[1] = ang[1] + spin * ey1
        omega[2] = ang[2] + spin * ey2
        wh.axle[0], wh.axle[1], wh.axle[2] = ey0, ey1, ey2


@kernel
def query_kernel(pose, velocity, joint_states, chassis, joints, chain, wheels):
    """:func:`~skidsteer_env.elements.state.fill_records` from PyBullet's answers (by their
    addresses), then :func:`wheel_kinematics`: the simulator's read of a substep in one call."""
    fill_records(pose, velocity, joint_states, chassis, joints)
    wheel_kinematics(chassis, joints, chain, wheels)


@kernel
def _front_wheel(c, joints, ch, wh):
    """:func:`wheel_kinematics` of a wheel whose roadarm hangs from the front chassis part."""
    rot, com, lin, ang = c.rot, c.com, c.lin, c.ang
    phi, phid = joints[ch.twist_joint].position, joints[ch.twist_joint].velocity
    cp, sp = math.cos(phi), math.sin(phi)
    rf = np.empty((3, 3))  # R R_x(phi)
    for k in range(3):
        rf[k, 0] = rot[k, 0]
        rf[k, 1] = rot[k, 1] * cp + rot[k, 2] * sp
        rf[k, 2] = -rot[k, 1] * sp + rot[k, 2] * cp
    q = joints[ch.arm_joint].position
    cq, sq = math.cos(q), math.sin(q)
    ax, ay, az = ch.arm[0], ch.arm[1], ch.arm[2]
    b = (cq * ax + sq * az, ay, -sq * ax + cq * az)  # R_y(q) a
    p = (ch.pivot[0] - ch.axis[0], ch.pivot[1] - ch.axis[1], ch.pivot[2] - ch.axis[2])
    to_pivot, to_axis, to_cg = np.empty(3), np.empty(3), np.empty(3)
    for k in range(3):
        a_w = rot[k, 0] * ch.axis[0] + rot[k, 1] * ch.axis[1] + rot[k, 2] * ch.axis[2]
        rp = rf[k, 0] * p[0] + rf[k, 1] * p[1] + rf[k, 2] * p[2]
        ra = rf[k, 0] * b[0] + rf[k, 1] * b[1] + rf[k, 2] * b[2]
        wh.centre[k] = com[k] + a_w + rp + ra
        to_pivot[k], to_axis[k], to_cg[k] = ra, rp + ra, a_w + rp + ra
    ex, ey = rot[:, 0], rf[:, 1]
    r = joints[ch.arm_joint].velocity
    spin = r + joints[ch.spin_joint].velocity
    for k in range(3):
        i, j = (k + 1) % 3, (k + 2) % 3
        wh.velocity[k] = (
            lin[k]
            + ang[i] * to_cg[j] - ang[j] * to_cg[i]
            + phid * (ex[i] * to_axis[j] - ex[j] * to_axis[i])
            + r * (ey[i] * to_pivot[j] - ey[j] * to_pivot[i])
        )  # fmt: skip
        wh.omega[k] = ang[k] + phid * ex[k] + spin * ey[k]
        wh.axle[k] = ey[k]
