"""The substep's read as one compiled call: PyBullet's answers into the state records, the wheel
kinematics, the ground under the wheels and the soil weights' refresh test.

:func:`read_ground_kernel` does what :meth:`Simulator._query` does with a full ground query
(``FULL``) on a height map between PyBullet's reads and the force elements, in the same order
and with the very kernels it calls one by one otherwise: the records and the wheel kinematics
(:func:`~skidsteer_env.vehicle.kinematics.query_kernel`), the height and normal under each
wheel (:func:`~skidsteer_env.terrain.heightmap.height_normal_kernel`), and the test of
:meth:`GroundModel.update` of whether the soil weights must be evaluated again (its ``gate``).
The evaluation itself stays in Python, called only when the test says so. One call unboxes the
arguments once, instead of three calls and a Python method.
"""

from __future__ import annotations

from skidsteer_env.kernel import kernel
from skidsteer_env.terrain.ground import KEEP, SKIP_WITHIN, _max_move
from skidsteer_env.terrain.heightmap import height_normal_kernel
from skidsteer_env.vehicle.kinematics import query_kernel


@kernel
def read_ground_kernel(com, quat, lin, ang, joint_states, chassis, joints, chain, wheels,
                       grid, x, y, height, normal, gate, at):  # fmt: skip
    """The read, the wheel kinematics and the ground (module docstring); ``grid``: the height
    map's leading arguments, or None where the ground is known already; ``gate``, ``at``: the
    ground model's (:meth:`GroundModel.update`). True if the soil weights must be evaluated
    again at the wheel positions (``x``, ``y``)."""
    query_kernel(com, quat, lin, ang, joint_states, chassis, joints, chain, wheels)
    if grid is not None:
        height_normal_kernel(*grid, x, y, height, normal)
    mode = gate[0]
    if mode == KEEP:
        return False
    if mode == SKIP_WITHIN:
        return not _max_move(x, y, at) < gate[1]
    return True
