"""The substep's read as one compiled call: PyBullet's answers into the state records, the wheel
kinematics, the ground under the wheels and the soil weights' refresh test.

:func:`read_kernel` does what :meth:`Simulator._query` does with a full ground query (``FULL``)
where the ground needs no Python (a height map with no envelope between its ground and the
soil weights, or a plane already answered), between PyBullet's reads and the force elements,
in the same order and with the very kernels it calls one by one otherwise: the records and the
wheel kinematics (:func:`~skidsteer_env.vehicle.kinematics.query_kernel`), the height and
normal under each wheel (:func:`~skidsteer_env.terrain.heightmap.height_normal_kernel`), and
the test of :meth:`GroundModel.update` of whether the soil weights must be evaluated again (its
``gate``). The evaluation itself stays in Python, called only when the test says so. The
simulator's core step (:mod:`skidsteer_env.core_step`) runs it and the force elements' chain as
one call; its arguments after PyBullet's answers stay the same from substep to substep and go
to it packed (:func:`read_arguments`).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from skidsteer_env.kernel import Packed, kernel, pack
from skidsteer_env.terrain.ground import KEEP, SKIP_WITHIN, _max_move
from skidsteer_env.terrain.heightmap import height_normal_kernel
from skidsteer_env.vehicle.kinematics import query_kernel


def read_arguments(st: Any, chain: np.ndarray, grid: tuple | None, ground_model: Any) -> Packed:
    """:func:`read_kernel`'s arguments after PyBullet's answers, packed: the substep state
    ``st``'s records, the vehicle's chain, the height map's leading arguments (None: the
    ground under the wheels is known already) and the ground model's gate and positions."""
    ground = (st.ground_height, st.ground_normal, ground_model.gate, ground_model.at)
    return pack((st.chassis, st.joints, chain, st.wheels, grid, st.centre_x, st.centre_y, *ground))


@kernel
def read_kernel(pose, velocity, joint_states, chassis, joints, chain, wheels, grid, x, y,
                height, normal, gate, at):  # fmt: skip
    """The read, the wheel kinematics and the ground (module docstring) from PyBullet's answers
    given by their addresses; ``grid``: the height map's leading arguments, or None where the
    ground is known already; ``gate``, ``at``: the ground model's (:meth:`GroundModel.update`).
    True if the soil weights must be evaluated again at the wheel positions (``x``, ``y``)."""
    query_kernel(pose, velocity, joint_states, chassis, joints, chain, wheels)
    if grid is not None:
        height_normal_kernel(*grid, x, y, height, normal)
    mode = gate[0]
    if mode == KEEP:
        return False
    if mode == SKIP_WITHIN:
        return not _max_move(x, y, at) < gate[1]
    return True
