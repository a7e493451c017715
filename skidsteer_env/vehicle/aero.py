"""Aerodynamic drag F = -0.5 rho Cd A |v| v on the body (PHYSICS.md section 2), still air.

As a force element (:class:`AeroDrag`, account ``aero``) the drag is a point force on the
chassis at the centre of pressure, from the CG velocity.
"""

from __future__ import annotations

import math

import numpy as np

from skidsteer_env.config.vehicle import AeroConfig
from skidsteer_env.elements.base import Build, ForceElement
from skidsteer_env.elements.loads import CHASSIS_SLOT
from skidsteer_env.elements.state import SubstepState
from skidsteer_env.kernel import kernel


class AeroDrag(ForceElement):
    """Drag of a drag area ``cd_a`` (m^2) at ``centre_of_pressure`` (vehicle frame, m), booked
    under ``account`` (so an effect can add a drag area of its own)."""

    name = "aero"
    stage = "body"

    def __init__(self, cfg: AeroConfig, cg: np.ndarray, cd_a: float | None = None,
                 account: str = "aero") -> None:  # fmt: skip
        self.k = 0.5 * cfg.air_density * (cfg.cd_a if cd_a is None else cd_a)
        self.offset = np.asarray(cfg.centre_of_pressure, dtype=float) - np.asarray(cg, float)
        self.account_name = account
        self.force = self.point = np.zeros((1, 3))

    def bind(self, build: Build) -> None:
        row = build.account(self.account_name).row
        self.force, self.point = build.loads.point_forces(row, [CHASSIS_SLOT])

    def compute(self, st: SubstepState) -> None:
        drag_kernel(st.chassis, self.k, self.offset, self.force, self.point)


@kernel
def drag_kernel(chassis, k, offset, force, point):
    """Drag ``-k |v| v`` at the CG velocity into ``force[0]``, at the centre of pressure (the
    CG plus ``offset`` turned into the world frame) into ``point[0]``."""
    c = chassis[0]
    vx, vy, vz = c.lin[0], c.lin[1], c.lin[2]
    s = -k * math.sqrt(vx * vx + vy * vy + vz * vz)
    rot, ox, oy, oz = c.rot, offset[0], offset[1], offset[2]
    for i in range(3):
        point[0, i] = c.com[i] + rot[i, 0] * ox + rot[i, 1] * oy + rot[i, 2] * oz
    force[0, 0], force[0, 1], force[0, 2] = s * vx, s * vy, s * vz
