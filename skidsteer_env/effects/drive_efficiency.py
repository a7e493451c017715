"""A torque-proportional loss in the hub gear beyond the modelled one: of the drive torque T on a
wheel, the fraction f is lost in the gear mesh (sliding friction between teeth is proportional
to the transmitted load: Niemann and Winter, Maschinenelemente II), T_loss = -f |T|
tanh(w / w_0) on the spin joint, against the wheel's spin w relative to its arm
(w_0 = 0.5 rad/s). The power system still books the motor work at T; the wheel receives
(1 - f) T when driving.

w_0 grows where the step cannot resolve it (:mod:`skidsteer_env.elements.stick`):
w_0' = max(w_0, 2 h f |T| / J_spin) per wheel and substep (0.3 of 9700 N m at 12 ms: 2.7 rad/s;
every default at 4 ms: unchanged)."""

from __future__ import annotations

import math

import numpy as np

from skidsteer_env.config.base import Section
from skidsteer_env.effects import Effect, Size, param, register
from skidsteer_env.elements.stick import spin_inertia, stick_speed
from skidsteer_env.kernel import kernel
from skidsteer_env.wheels import WHEELS

SPIN_SPEED = 0.5  # rad/s


@register
class GearLoss(Effect):
    id = "drive_efficiency"
    description = "torque-proportional loss in the hub gear (a fraction of the drive torque)"
    stage = "actuator"
    sizes = (Size("loss_fraction", 0.0, 0.0, 0.3),)

    class Params(Section):
        loss_fraction: float = param(
            0.05, 0.0, 0.3, "-",
            "fraction of the wheel torque lost in the gear mesh (a planetary stage loses "
            "1-3%, a worn or cold one more)",
        )  # fmt: skip

    def bind(self, build):
        row = build.loads.joint_torques(build.account(self.id).row)
        self.torque = row[WHEELS.count : 2 * WHEELS.count]
        self.inertia = np.array([spin_inertia(build, i) for i in range(WHEELS.count)])

    def compute(self, st):
        fraction = self.params.loss_fraction
        gear_loss(st.wheel_torque, st.spin_rate, fraction, self.inertia, st.dt, self.torque)


@kernel
def gear_loss(drive, spin, fraction, inertia, dt, torque):
    """-f |T| tanh(w / w_0') per wheel into ``torque`` (N m on the spin joint), w_0' the spin
    speed the step ``dt`` resolves on a wheel of ``inertia`` (kg m^2)."""
    for i in range(drive.shape[0]):
        loss = fraction * abs(drive[i])
        speed = stick_speed(SPIN_SPEED, loss, inertia[i], dt)
        torque[i] = -loss * math.tanh(spin[i] / speed)
