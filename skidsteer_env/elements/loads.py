"""The loads of one substep: what every force element applies, by ledger account.

Elements never call PyBullet themselves. At bind time each asks for the load slots it fills
every substep, each tagged with its energy-ledger account (:mod:`skidsteer_env.energy`):

* **joint torques**: a row of torques on the body's joints (roadarm joints, wheel spin joints,
  joints added by effects), equal and opposite on parent and child link, as a strut, a hub
  motor or a hub friction acts;
* **wheel couples**: a moment about each wheel's axle acting on the wheel alone (its reaction is
  in the ground), as the soil's resisting moment or a rolling-resistance moment. It is applied
  exactly as +M on the wheel's spin joint, +M on its roadarm joint and +M about the axle on the
  link the roadarm hangs from, which leaves the arm and that link unloaded;
* **point forces**: world-frame forces at world points on the chassis (slot -1) or on a wheel
  (slot i), as tire contact forces or air drag.

All of it lives in one structured record, :data:`LOADS` of :func:`loads_dtype`, so the
assembly kernel and the ledger kernels each take it as one argument. :meth:`Loads.apply`
sums the joint torques of every account, turns wheel couples into joint torques and link
couples, and makes the PyBullet calls (one per point force, one per loaded parent link, one for
all joint torques).
"""

from __future__ import annotations

from collections.abc import Sequence
from itertools import repeat

import numpy as np
import pybullet as pb

from skidsteer_env.kernel import kernel, list_item, list_set_float
from skidsteer_env.wheels import WHEELS

MAX_ACCOUNTS = 24
MAX_POINT_FORCES = 32
CHASSIS_SLOT = -1


def loads_dtype(n_joints: int, n_wheels: int = WHEELS.count) -> np.dtype:
    """The record of one substep's loads for a body of ``n_joints`` joints."""
    return np.dtype(
        [
            ("n_accounts", np.int64),
            ("n_forces", np.int64),
            ("joint", np.float64, (MAX_ACCOUNTS, n_joints)),  # N m, by account
            ("couple", np.float64, (MAX_ACCOUNTS, n_wheels)),  # N m about each axle
            ("force", np.float64, (MAX_POINT_FORCES, 3)),  # N, world
            ("point", np.float64, (MAX_POINT_FORCES, 3)),  # m, world
            ("slot", np.int64, MAX_POINT_FORCES),  # -1 chassis, i wheel i
            ("account", np.int64, MAX_POINT_FORCES),
        ]
    )


class Loads:
    """The load record of one body and the PyBullet calls that apply it.

    ``arm_joint`` and ``spin_joint`` are, per wheel, the columns of its roadarm and spin joints
    in the joint rows; ``couple_parent`` per wheel the index into ``parent_links`` of the link
    its roadarm hangs from (PyBullet link id, -1 the chassis base).
    """

    def __init__(
        self,
        client: int,
        body: int,
        joint_ids: Sequence[int],
        wheel_links: Sequence[int],
        arm_joint: Sequence[int],
        spin_joint: Sequence[int],
        parent_links: Sequence[int] = (-1,),
        couple_parent: Sequence[int] | None = None,
    ) -> None:
        self.client, self.body = client, body
        self.joint_ids = list(joint_ids)
        self.record = np.zeros(1, dtype=loads_dtype(len(self.joint_ids)))
        self.data = self.record[0]
        self.wheel_links = list(wheel_links)
        self.arm_joint = np.asarray(arm_joint, dtype=np.int64)
        self.spin_joint = np.asarray(spin_joint, dtype=np.int64)
        self.parent_links = list(parent_links)
        n = len(self.wheel_links)
        self.couple_parent = (
            np.zeros(n, np.int64)
            if couple_parent is None
            else np.asarray(couple_parent, dtype=np.int64)
        )
        self.joint_total = np.zeros(len(self.joint_ids))
        self.parent_total = np.zeros(len(self.parent_links))
        self.parent_couple = np.zeros((len(self.parent_links), 3))
        # per parent link, a wheel hanging from it: its axle is the couples' axis
        self.parent_wheel = np.array(
            [int(np.flatnonzero(self.couple_parent == p)[0]) for p in range(len(parent_links))],
            dtype=np.int64,
        )
        self._force_links: list[int] = []
        # the force calls' unchanging arguments, made once (endless: a call takes what it needs)
        self._bodies, self._worlds = repeat(body), repeat(pb.WORLD_FRAME)
        self._clients = repeat(client)
        # each point force's (force, point) in one buffer, filled by assemble
        self.pairs = np.zeros((MAX_POINT_FORCES, 2, 3))
        # what PyBullet's calls take, as Python lists that assemble refills in place: each
        # point force's force and point ([x, y, z] each), the joint torques (kept: assemble
        # holds their addresses)
        self._force_rows: list[list[float]] = []
        self._point_rows: list[list[float]] = []
        self._torque_row = [0.0] * len(self.joint_ids)
        self.lists = np.array([id(self._force_rows), id(self._point_rows), id(self._torque_row)])

    # ------------------------------------------------------------------ slots (bind time)
    def joint_torques(self, account: int) -> np.ndarray:
        """The joint-torque row (view, one entry per joint) of ``account``."""
        self._use(account)
        return self.record["joint"][0, account]

    def wheel_couples(self, account: int) -> np.ndarray:
        """The wheel-couple row (view, one moment per wheel, N m about its axle)."""
        self._use(account)
        return self.record["couple"][0, account]

    def point_forces(self, account: int, slots: Sequence[int]) -> tuple[np.ndarray, np.ndarray]:
        """Views (force, point), each (len(slots), 3), of new point forces of ``account`` on
        the links ``slots`` (:data:`CHASSIS_SLOT` or a wheel index)."""
        self._use(account)
        start = int(self.data["n_forces"])
        stop = start + len(slots)
        if stop > MAX_POINT_FORCES:
            raise RuntimeError(f"more than {MAX_POINT_FORCES} point forces requested")
        self.record["slot"][0, start:stop] = slots
        self.record["account"][0, start:stop] = account
        self.data["n_forces"] = stop
        self._force_links += [-1 if s == CHASSIS_SLOT else self.wheel_links[s] for s in slots]
        self._force_rows += [[0.0] * 3 for _ in slots]
        self._point_rows += [[0.0] * 3 for _ in slots]
        return self.record["force"][0, start:stop], self.record["point"][0, start:stop]

    def _use(self, account: int) -> None:
        if not 0 <= account < MAX_ACCOUNTS:
            raise RuntimeError(f"ledger account {account} outside the {MAX_ACCOUNTS} available")
        self.data["n_accounts"] = max(int(self.data["n_accounts"]), account + 1)

    # ------------------------------------------------------------------ every substep
    def apply(self, wheels: np.ndarray) -> None:
        """Apply this substep's loads (``wheels``: the substep's wheel records, whose axles
        give the couples' axes)."""
        assemble(self.record, self.arm_joint, self.spin_joint, self.couple_parent,
                 self.parent_wheel, wheels, self.joint_total, self.parent_total,
                 self.parent_couple, self.pairs, self.lists)  # fmt: skip
        self.push()

    def push(self) -> None:
        """The PyBullet calls of loads already summed (:func:`assemble`, which also wrote the
        lists these calls take): one ``applyExternalForce`` per point force (PyBullet has no
        batched form), one ``applyExternalTorque`` per loaded parent link, one call for all
        joint torques (as :func:`torque_joints`). The force calls run from ``map`` (no Python
        loop per call)."""
        body, cid, world = self.body, self.client, pb.WORLD_FRAME
        for _ in map(
            pb.applyExternalForce,
            self._bodies,
            self._force_links,
            self._force_rows,
            self._point_rows,
            self._worlds,
            self._clients,
        ):
            pass  # fmt: skip
        totals = self.parent_total.tolist()
        if any(totals):  # (none on hard ground: no wheel couples)
            couples = self.parent_couple.tolist()
            for link, total, couple in zip(self.parent_links, totals, couples, strict=True):
                if total != 0.0:
                    pb.applyExternalTorque(body, link, couple, world, cid)
        torques = self._torque_row
        pb.setJointMotorControlArray(body, self.joint_ids, pb.TORQUE_CONTROL, torques, torques,
                                     torques, torques, torques, cid)  # fmt: skip


def torque_joints(body: int, joints: list[int], torques: list[float], client: int) -> None:
    """PyBullet's joint torques (N m) of ``body``, one per joint of ``joints``: its
    ``setJointMotorControlArray`` in torque mode, the arguments by position (keywords cost
    ~0.5 us a call; torque mode reads only the forces, so the same list fills the targets and
    gains before them)."""
    pb.setJointMotorControlArray(
        body, joints, pb.TORQUE_CONTROL, torques, torques, torques, torques, torques, client
    )


@kernel
def assemble(loads, arm_joint, spin_joint, couple_parent, parent_wheel, wheels, joint_total,
             parent_total, parent_couple, pairs, lists):  # fmt: skip
    """Sum every account's joint torques into ``joint_total`` and add the wheel couples: +M on
    the wheel's spin and roadarm joints, +M summed per parent link into ``parent_total`` and,
    about the axle of the parent's wheels (``parent_wheel``), into ``parent_couple`` (P, 3);
    copy each point force and its point into ``pairs`` (K, 2, 3); write the forces, points and
    joint torques into the Python lists whose addresses ``lists`` holds (:class:`Loads`)."""
    d = loads[0]
    for k in range(d.n_forces):
        for c in range(3):
            pairs[k, 0, c] = d.force[k, c]
            pairs[k, 1, c] = d.point[k, c]
    rows = d.n_accounts
    for j in range(joint_total.shape[0]):
        acc = 0.0
        for r in range(rows):
            acc += d.joint[r, j]
        joint_total[j] = acc
    for p in range(parent_total.shape[0]):
        parent_total[p] = 0.0
    for i in range(arm_joint.shape[0]):
        m = 0.0
        for r in range(rows):
            m += d.couple[r, i]
        joint_total[arm_joint[i]] += m
        joint_total[spin_joint[i]] += m
        parent_total[couple_parent[i]] += m
    for p in range(parent_total.shape[0]):
        axle = wheels[parent_wheel[p]].axle
        for k in range(3):
            parent_couple[p, k] = parent_total[p] * axle[k]
    _fill_lists(pairs, d.n_forces, joint_total, lists)


@kernel
def _fill_lists(pairs, n_forces, joint_total, lists):
    """The Python lists of :class:`Loads` (addresses in ``lists``: forces, points, joint
    torques) from ``pairs`` and ``joint_total``: what ``tolist`` would give, into the same
    lists every substep."""
    for k in range(n_forces):
        force, point = list_item(lists[0], k), list_item(lists[1], k)
        if force == 0 or point == 0:
            return  # (fewer lists than forces: CPython's IndexError is set, and stands)
        for c in range(3):
            list_set_float(force, c, pairs[k, 0, c])
            list_set_float(point, c, pairs[k, 1, c])
    for j in range(joint_total.shape[0]):
        list_set_float(lists[2], j, joint_total[j])
