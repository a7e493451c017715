"""A payload: a rigid box of mass m at a point of the chassis, folded into the chassis body
(rigid-body composition: total mass, combined centre of gravity, and the parallel-axis theorem
for the moments of inertia about the new CG, I = I_c + m (d^2 - d_k^2) per axis; Meriam and
Kraige, Engineering Mechanics: Dynamics, appendix B). The products of inertia an off-axis
payload adds are left out: the chassis body keeps principal axes along the vehicle frame (for
500 kg at y = z = 0.5 m they are 125 kg m^2 against Ixx ~ 2000). Statics follow: the static
wheel loads rise by m g in total, with the moments m g x and m g y about the vehicle axes
(the lever rule).

The bounds are what the prototype runs at every allowed time step: 3 t (40% of its chassis)
anywhere within 1.5 m of its CG along x, 0.75 m across, up to 2 m high. Beyond them (5 t at
3 m forward, 1.5 m aside) the front wheel is driven through its jounce stop, whose progressive
spring is then too stiff for a 12 ms step."""

from __future__ import annotations

from skidsteer_env.config import with_overrides
from skidsteer_env.config.base import Section
from skidsteer_env.effects import Effect, Size, param, register


@register
class Payload(Effect):
    id = "payload"
    description = "a mass (box) at a position on the chassis, folded into the chassis body"
    stage = "body"
    sizes = (Size("mass_kg", 0.0, 0.0, 3000.0), Size("x_m", 0.0, -1.5, 1.5))

    class Params(Section):
        mass_kg: float = param(500.0, 0.0, 3000.0, "kg", "payload mass")
        x_m: float = param(0.0, -1.5, 1.5, "m", "payload CG, vehicle frame x (forward)")
        y_m: float = param(0.0, -0.75, 0.75, "m", "payload CG, vehicle frame y (left)")
        z_m: float = param(0.5, -0.5, 2.0, "m", "payload CG, vehicle frame z (up)")
        length_m: float = param(1.0, 0.0, 5.0, "m", "box length (x), for its own inertia")
        width_m: float = param(1.0, 0.0, 3.0, "m", "box width (y)")
        height_m: float = param(0.5, 0.0, 2.0, "m", "box height (z)")

    @classmethod
    def configure(cls, cfg, params):
        c, p = cfg.chassis, params
        m0, m1 = c.mass, p.mass_kg
        mass = m0 + m1
        cg0 = c.cg
        at = (p.x_m, p.y_m, p.z_m)
        cg = tuple((m0 * a + m1 * b) / mass for a, b in zip(cg0, at, strict=True))
        box = (
            m1 * (p.width_m**2 + p.height_m**2) / 12.0,
            m1 * (p.length_m**2 + p.height_m**2) / 12.0,
            m1 * (p.length_m**2 + p.width_m**2) / 12.0,
        )
        inertia = []
        for k in range(3):
            others = [j for j in range(3) if j != k]
            d0 = sum((cg0[j] - cg[j]) ** 2 for j in others)  # chassis CG off the new axis
            d1 = sum((at[j] - cg[j]) ** 2 for j in others)
            inertia.append(c.inertia[k] + m0 * d0 + box[k] + m1 * d1)
        changes = {"chassis.mass": mass, "chassis.cg": list(cg), "chassis.inertia": inertia}
        return with_overrides(cfg, changes, source=f"effects.{cls.id}")
