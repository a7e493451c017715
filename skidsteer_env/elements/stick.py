"""How slow a regularised Coulomb friction may stick at a given step: the smallest
regularisation speed an explicit step resolves.

A friction F tanh(v / v_0) is, near v = 0, a damper of rate F / v_0. On a joint of effective
inertia J, applied explicitly over the step h (PyBullet's semi-implicit Euler), it changes the
velocity by -(h F / (v_0 J)) v per step: for h F / (v_0 J) > 1 the velocity changes sign every
step (chatter about the stick point, energy booked as friction that is numerical) and for > 2
it grows until tanh saturates. So the regularisation speed is taken as
v_0' = max(v_0, 2 h F / J), which keeps that factor at 1/2 or less (the standard stability
bound of an explicit damper, e.g. Hairer and Wanner, Solving ODEs II, ch. IV.2, on the
explicit Euler step's stability interval). With the effect's own v_0 finer than the step can
resolve, the stick phase becomes a creep at speeds below v_0'; where the step resolves v_0
(every default at 4 ms) nothing changes.

J is the joint's inertia alone (the wheel about its axle, the roadarm and wheel about the
pivot); the rest of the vehicle, free to move with it, lowers the true effective inertia by a
few per cent (the chassis is ~30 times heavier), inside the factor 2 kept.
"""

from __future__ import annotations

import pybullet as pb

from skidsteer_env.kernel import kernel


@kernel
def stick_speed(v0, coulomb, inertia, dt):
    """max(v0, 2 dt F / J): the regularisation speed (units of v0) of a Coulomb friction of
    amplitude ``coulomb`` (F in the joint's units, per unit of v0's speed squared lever) on a
    joint of effective ``inertia`` J, explicit over the step ``dt`` (module docstring)."""
    return max(v0, 2.0 * dt * abs(coulomb) / inertia)


def spin_inertia(build, wheel: int) -> float:
    """Wheel ``wheel``'s inertia about its axle as PyBullet holds it (kg m^2, the reflected
    motor rotor included)."""
    body = build.body
    link = body.wheel_joints[wheel]
    return float(pb.getDynamicsInfo(body.body, link, physicsClientId=body.client)[2][1])


def arm_inertia(build, wheel: int, length: float) -> float:
    """The roadarm and its wheel about the arm's pivot (kg m^2): the arm's own inertia about
    its CG at mid-length plus m_arm (l/2)^2, plus the wheel's mass at the arm's end (its spin
    is a joint of its own, so its rotational inertia does not turn with the arm)."""
    body = build.body
    arm = pb.getDynamicsInfo(body.body, body.arm_joints[wheel], physicsClientId=body.client)
    wheel_mass = pb.getDynamicsInfo(
        body.body, body.wheel_joints[wheel], physicsClientId=body.client
    )[0]
    return float(arm[2][1] + arm[0] * (0.5 * length) ** 2 + wheel_mass * length**2)
