"""Drag in each wheel hub: bearing, seal and gear churning losses as a torque on the spin joint
(between wheel and roadarm) T = -(T_c tanh(w / w_0) + b w), Coulomb plus viscous, with w the
wheel's spin relative to its arm. ``w_0`` = 0.5 rad/s regularises the Coulomb part (a wheel at
rest is held only by the viscous part and the tire). Orders of magnitude: a truck hub's bearing
and seal drag is 5-20 N m (SKF, rolling bearing friction model), a planetary hub reduction's
churning a few per cent of its rated torque.

w_0 grows where the step cannot resolve it (:mod:`skidsteer_env.elements.stick`): 1000 N m at
12 ms on a 25.6 kg m^2 wheel made a wheel at rest chatter at 0.4 rad/s rms;
w_0' = max(w_0, 2 h T_c / J_spin)."""

from __future__ import annotations

import math

from skidsteer_env.config.base import Section
from skidsteer_env.effects import Effect, Size, param, register
from skidsteer_env.elements.stick import spin_inertia, stick_speed
from skidsteer_env.kernel import kernel
from skidsteer_env.wheels import WHEELS

COULOMB_SPEED = 0.5  # rad/s


@register
class HubFriction(Effect):
    id = "drive_friction"
    description = "drag torque in each hub, Coulomb plus viscous, on the wheel spin joint"
    stage = "actuator"
    sizes = (Size("coulomb_nm", 0.0, 0.0, 1000.0), Size("viscous_nm_s", 0.0, 0.0, 500.0))

    class Params(Section):
        coulomb_nm: float = param(
            50.0, 0.0, 1000.0, "N m", "Coulomb drag torque at the wheel (bearings, seals)"
        )
        viscous_nm_s: float = param(
            0.0, 0.0, 500.0, "N m s/rad", "viscous drag per wheel spin rate (oil churning)"
        )

    def bind(self, build):
        row = build.loads.joint_torques(build.account(self.id).row)
        self.torque = row[WHEELS.count : 2 * WHEELS.count]
        inertia = min(spin_inertia(build, i) for i in range(WHEELS.count))
        self.speed = stick_speed(
            COULOMB_SPEED, self.params.coulomb_nm, inertia, build.sim_cfg.time_step
        )

    def compute(self, st):
        p = self.params
        hub_drag(st.spin_rate, p.coulomb_nm, p.viscous_nm_s, self.speed, self.torque)


@kernel
def hub_drag(spin, coulomb, viscous, speed, torque):
    """-(T_c tanh(w / w_0') + b w) per wheel into ``torque`` (N m on the spin joint), w_0' =
    ``speed`` (rad/s)."""
    for i in range(spin.shape[0]):
        w = spin[i]
        torque[i] = -(coulomb * math.tanh(w / speed) + viscous * w)
