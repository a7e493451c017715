"""Coulomb friction in the struts (seal and bushing friction, a damper's breakaway force):
F = -F_c tanh(L' / v_0) along each strut, against its extension rate L', applied as the
roadarm joint torque F dL/dq (as the strut itself; :mod:`skidsteer_env.vehicle.suspension`).
v_0 = 0.01 m/s regularises the stick phase. It dissipates F_c times the strut's travel. Heavy
vehicle dampers show 100-500 N of friction, strut mounts and bushings more (Dixon, The Shock
Absorber Handbook, 2007).

v_0 grows where the step cannot resolve it (:mod:`skidsteer_env.elements.stick`): at 10 kN and
4 ms an explicit 0.01 m/s stick made the roadarms chatter at 0.1 rad/s rms at rest (the rate
changing sign every step); v_0' = max(v_0, 2 h F (dL/dq)^2 / J_arm) per strut and substep."""

from __future__ import annotations

import math

import numpy as np

from skidsteer_env.config.base import Section
from skidsteer_env.effects import Effect, Size, param, register
from skidsteer_env.elements.stick import arm_inertia, stick_speed
from skidsteer_env.kernel import kernel
from skidsteer_env.wheels import WHEELS

STICK_SPEED = 0.01  # m/s


@register
class StrutFriction(Effect):
    id = "suspension_friction"
    description = "Coulomb friction in the struts"
    stage = "suspension"
    sizes = (Size("force_n", 0.0, 0.0, 10000.0),)

    class Params(Section):
        force_n: float = param(500.0, 0.0, 10000.0, "N", "Coulomb friction force per strut")

    def bind(self, build):
        row = build.loads.joint_torques(build.account(self.id).row)
        self.torque = row[: WHEELS.count]
        lengths = [self.cfg.roadarms[w].length for w in WHEELS]
        self.inertia = np.array([arm_inertia(build, i, ln) for i, ln in enumerate(lengths)])

    def compute(self, st):
        strut_friction(st.strut, self.params.force_n, self.inertia, st.dt, self.torque)


@kernel
def strut_friction(strut, force, inertia, dt, torque):
    """-F_c tanh(L' / v_0') dL/dq per wheel into ``torque`` (N m on the roadarm joint), v_0'
    the stick speed the step ``dt`` resolves on an arm of ``inertia`` (kg m^2)."""
    for i in range(strut.shape[0]):
        s = strut[i]
        lever = s.strut_lever
        v0 = stick_speed(STICK_SPEED, force * lever * lever, inertia[i], dt)
        torque[i] = -force * math.tanh(s.strut_rate / v0) * lever
