"""The named state of one physics substep: what every force element reads and publishes.

After each PyBullet step the simulator fills, in place, three structured arrays (numpy records,
read by name in Python and in the numba kernels alike):

* ``chassis`` (one record, world frame): CG position ``com`` (m), orientation ``quat``
  (x, y, z, w), velocity ``lin`` (m/s), angular velocity ``ang`` (rad/s) and the rotation matrix
  ``rot`` (body to world, rows world axes);
* ``joints`` (one record per joint, in :attr:`SubstepState.joint_names` order: the six roadarm
  joints, the six wheel spin joints, then any joint an effect adds to the body): ``position``
  (rad), ``velocity`` (rad/s) and ``applied_torque`` (N m, what PyBullet's motor applied in the
  last step: the friction brakes);
* ``wheels`` (one record per wheel, LF..RR): centre ``centre`` (m), its velocity ``velocity``,
  the wheel's angular velocity ``omega`` and its spin axis ``axle`` (unit), world frame;
* ``ground`` (one record per wheel): terrain ``height`` (m) and unit ``normal`` below the
  wheel centre, hard-ground ``friction`` scale and ``rolling`` resistance coefficient, the
  deformable-soil share ``soft`` (0-1) and its soil table ``soil_index``.

Elements publish their results as attributes for the elements after them (``tire``,
``strut``, ``torque_request``, ``brake_request``, ``wheel_torque``: see each element), so an
effect can read what the tires or the drive did in this substep without reaching into them.
"""

from __future__ import annotations

import numpy as np

from skidsteer_env.kernel import kernel, tuple_float, tuple_item
from skidsteer_env.wheels import WHEELS

F8 = np.float64
CHASSIS = np.dtype(
    [("com", F8, 3), ("quat", F8, 4), ("lin", F8, 3), ("ang", F8, 3), ("rot", F8, (3, 3))]
)
JOINT = np.dtype([("position", F8), ("velocity", F8), ("applied_torque", F8)])
WHEEL = np.dtype([("centre", F8, 3), ("velocity", F8, 3), ("omega", F8, 3), ("axle", F8, 3)])
GROUND = np.dtype(
    [
        ("height", F8),
        ("normal", F8, 3),
        ("friction", F8),
        ("rolling", F8),
        ("soft", F8),
        ("soil_index", np.int64),
    ]
)


class SubstepState:
    """Buffers of the substep state (module docstring) and named views into them.

    The arrays are filled in place every substep, so a view taken once stays current:
    ``st.arm_angle`` is ``st.joints["position"][:6]``, ``st.spin_rate`` the wheel joints'
    velocities, ``st.lin`` the chassis CG velocity, and so on.
    """

    def __init__(self, joint_names: tuple[str, ...], dt: float) -> None:
        n = WHEELS.count
        self.dt = float(dt)
        self.time = 0.0
        self.joint_names = joint_names
        self.chassis = np.zeros(1, dtype=CHASSIS)
        self.joints = np.zeros(len(joint_names), dtype=JOINT)
        self.wheels = np.zeros(n, dtype=WHEEL)
        self.ground = np.zeros(n, dtype=GROUND)
        self.ground["normal"][:, 2] = 1.0
        c, j, w = self.chassis[0], self.joints, self.wheels
        self.com, self.quat, self.lin, self.ang, self.rot = (
            c["com"], c["quat"], c["lin"], c["ang"], c["rot"],
        )  # fmt: skip
        arms, spins = slice(0, n), slice(n, 2 * n)
        self.arm_angle, self.arm_rate = j["position"][arms], j["velocity"][arms]
        self.spin_angle, self.spin_rate = j["position"][spins], j["velocity"][spins]
        self.joint_rate = j["velocity"]
        self.brake_torque_applied = j["applied_torque"][spins]
        self.centre, self.wheel_velocity = w["centre"], w["velocity"]
        self.wheel_omega, self.axle = w["omega"], w["axle"]
        self.centre_x, self.centre_y = self.centre[:, 0], self.centre[:, 1]
        g = self.ground
        self.ground_height, self.ground_normal = g["height"], g["normal"]
        # what elements publish for those after them (reset to empty arrays each build)
        self.tire: np.ndarray | None = None
        self.strut: np.ndarray | None = None
        self.torque_request = np.zeros(n)
        self.brake_request = np.zeros(n)
        self.braking = False
        self.wheel_torque = np.zeros(n)

    def joint(self, name: str) -> int:
        """Index of joint ``name`` (``arm_LF``, ``spin_RR``, or an effect's) in ``joints``."""
        return self.joint_names.index(name)


@kernel
def fill_records(pose, velocity, joint_states, chassis, joints):
    """The chassis record's ``com``, ``quat``, ``lin`` and ``ang`` and each joint's position,
    velocity and applied torque, from PyBullet's answers as they come, each given by its
    address (``id``): the tuples of ``getBasePositionAndOrientation`` ((com, quat)) and
    ``getBaseVelocity`` ((lin, ang)), and ``getJointStates``'s rows (position, velocity,
    reaction forces, applied torque). Only the numbers kept are read
    (:func:`~skidsteer_env.kernel.tuple_float`)."""
    c = chassis[0]
    com, quat = tuple_item(pose, 0), tuple_item(pose, 1)
    lin, ang = tuple_item(velocity, 0), tuple_item(velocity, 1)
    for k in range(3):
        c.com[k] = tuple_float(com, k)
        c.lin[k] = tuple_float(lin, k)
        c.ang[k] = tuple_float(ang, k)
    for k in range(4):
        c.quat[k] = tuple_float(quat, k)
    for j in range(joints.shape[0]):
        row, record = tuple_item(joint_states, j), joints[j]
        record.position = tuple_float(row, 0)
        record.velocity = tuple_float(row, 1)
        record.applied_torque = tuple_float(row, 3)
