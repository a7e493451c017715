"""PyBullet multibody of the vehicle, built procedurally from a :class:`VehicleConfig`.

Chassis as the 6-DOF base; six roadarms on revolute joints (axis: vehicle y) at their chassis
attachment points; six wheels on revolute spin joints (axis y) at the roadarm ends. The base's
link frame is the vehicle frame (see ``config.vehicle``) and its inertial frame sits at the CG.
Joint angle 0 is the design position of each roadarm. Only the chassis has a collision shape
(high-centering); wheel contact is ours (``vehicle.tire``). PyBullet's default joint motors are
switched off and its default linear/angular damping (0.04, which silently drags a force-driven
body) is set to zero.

A :class:`ChassisSplit` (from an effect such as ``chassis_torsion``) cuts the chassis at
``x`` into a rear part (the base) and a front part joined to it by a revolute joint about the
vehicle x axis; the roadarms whose pivots lie ahead of the cut hang from the front part. The
chassis mass is shared as if spread uniformly along its box (each part's CG shifted so the
whole keeps the configured CG), the roll inertia with the mass, and the pitch and yaw inertia
so that the two parts about the common CG add up to the configured ones.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pybullet as pb

from skidsteer_env.config.vehicle import VehicleConfig, wheel_centre_design
from skidsteer_env.wheels import WHEELS

_Y_TO_Z = pb.getQuaternionFromEuler([math.pi / 2, 0.0, 0.0])  # cylinder axis z -> y
BELLY_CONTACT_STIFFNESS = 2.0e6  # N/m: the whole weight on the belly sinks ~4 cm
BELLY_CONTACT_DAMPING = 2.0e5  # N s/m


@dataclass(frozen=True)
class ChassisSplit:
    """A cut of the chassis at ``x`` (vehicle frame, m) with the joint axis (vehicle x) at
    height ``axis_z`` (m) on the centre line."""

    x: float
    axis_z: float


@dataclass(frozen=True)
class VehicleBody:
    """Ids and static geometry of a built vehicle.

    ``arm_joints`` and ``wheel_joints`` are joint (= link) indices in wheel order LF..RR.
    ``arm_dirs`` (6, 3): unit roadarm direction (pivot to wheel) at q = 0, vehicle frame.
    With a chassis split, ``twist_joint`` is the front part's link (its joint to the base) and
    ``on_front`` (6,) marks the wheels whose roadarms hang from it; ``axis_point`` is the joint
    axis point, vehicle frame.
    """

    client: int
    body: int
    arm_joints: tuple[int, ...]
    wheel_joints: tuple[int, ...]
    all_joints: tuple[int, ...]
    cg: np.ndarray
    pivots: np.ndarray
    arm_dirs: np.ndarray
    wheel_centres: np.ndarray
    twist_joint: int | None = None
    on_front: np.ndarray | None = None
    axis_point: np.ndarray | None = None


def _arm_direction(cfg: VehicleConfig, name: str) -> np.ndarray:
    arm = cfg.roadarms[name]
    a = math.radians(arm.design_angle)
    sign = 1.0 if arm.orientation == "leading" else -1.0
    return np.array([sign * math.cos(a), 0.0, -math.sin(a)])


class ShapeCache:
    """PyBullet shapes of one client, made once per distinct set of arguments: PyBullet never
    frees a shape (``removeBody`` leaves them), so a vehicle rebuilt in the same world (a mass
    randomised at every reset) reuses the shapes of the last build with the same geometry."""

    def __init__(self, client: int) -> None:
        self.client = client
        self._ids: dict[tuple, int] = {}

    def visual(self, **kwargs) -> int:
        return self._get(pb.createVisualShape, "visual", kwargs)

    def collision(self, **kwargs) -> int:
        return self._get(pb.createCollisionShape, "collision", kwargs)

    def _get(self, create, kind: str, kwargs: dict) -> int:
        key = (kind, tuple(sorted((k, repr(v)) for k, v in kwargs.items())))
        if key not in self._ids:
            self._ids[key] = create(physicsClientId=self.client, **kwargs)
        return self._ids[key]


def _box_visual(shapes: ShapeCache, half: list[float], centre: list[float], rgba) -> int:
    return shapes.visual(
        shapeType=pb.GEOM_BOX, halfExtents=half, visualFramePosition=centre, rgbaColor=rgba
    )


def _link_visuals(shapes: ShapeCache, cfg: VehicleConfig) -> list[int]:
    """Visual shapes of the six roadarms, then one (shared) of the wheels."""
    link_vis = []
    for name in WHEELS.names:
        arm = cfg.roadarms[name]
        d = _arm_direction(cfg, name)
        pitch = math.atan2(-d[2], d[0])
        link_vis.append(
            shapes.visual(
                shapeType=pb.GEOM_BOX,
                halfExtents=[arm.length / 2, 0.04, 0.04],
                visualFramePosition=(d * arm.length / 2).tolist(),
                visualFrameOrientation=pb.getQuaternionFromEuler([0.0, pitch, 0.0]),
                rgbaColor=[0.3, 0.3, 0.3, 1.0],
            )
        )
    wheel_vis = shapes.visual(
        shapeType=pb.GEOM_CYLINDER,
        radius=cfg.tire.radius,
        length=cfg.tire.width,
        visualFrameOrientation=_Y_TO_Z,
        rgbaColor=[0.08, 0.08, 0.08, 1.0],
    )
    return link_vis + [wheel_vis] * 6


@dataclass(frozen=True)
class _Part:
    """A rigid part of the chassis: mass, CG and principal inertia (vehicle frame), its box."""

    mass: float
    cg: np.ndarray
    inertia: list[float]
    box_half: list[float]
    box_centre: np.ndarray


def _chassis_parts(cfg: VehicleConfig, split: ChassisSplit | None) -> list[_Part]:
    """The whole chassis, or its rear and front parts (module docstring)."""
    c = cfg.chassis
    cg, box = np.array(c.cg, float), np.array(c.box_centre, float)
    half = [c.length / 2, c.width / 2, c.height / 2]
    if split is None:
        return [_Part(c.mass, cg, list(c.inertia), half, box)]
    lo, hi = box[0] - half[0], box[0] + half[0]
    if not lo < split.x < hi:
        raise ValueError(f"chassis split at x = {split.x} m is outside the body [{lo}, {hi}]")
    parts = []
    fractions = ((split.x - lo) / c.length, (hi - split.x) / c.length)
    for (a, b), f in zip(((lo, split.x), (split.x, hi)), fractions, strict=True):
        centre = box.copy()
        centre[0] = 0.5 * (a + b)
        part_cg = cg.copy()
        part_cg[0] = cg[0] + centre[0] - box[0]
        parts.append(_Part(f * c.mass, part_cg, [], [0.5 * (b - a), half[1], half[2]], centre))
    spread = sum(p.mass * (p.cg[0] - cg[0]) ** 2 for p in parts)
    own_y, own_z = c.inertia[1] - spread, c.inertia[2] - spread
    if min(own_y, own_z) <= 0.0:
        raise ValueError("chassis pitch/yaw inertia too small to split the chassis in two")
    for p in parts:
        f = p.mass / c.mass
        p.inertia.extend([f * c.inertia[0], f * own_y, f * own_z])
    return parts


@dataclass
class _LinkLists:
    """The links of ``createMultiBody``, one entry each: six roadarms, six wheels (and the
    chassis front part of a split chassis)."""

    masses: list[float]
    collisions: list[int]
    visuals: list[int]
    positions: list[list[float]]
    inertial: list[list[float]]
    parents: list[int]
    axes: list[list[float]]


def _arm_and_wheel_links(
    cfg: VehicleConfig, visuals: list[int], pivots: np.ndarray, dirs: np.ndarray,
    lengths: np.ndarray,
) -> _LinkLists:  # fmt: skip
    """Roadarms on the chassis at their pivots, wheels at the arms' ends (no collision shapes:
    the wheel contact is the tire model's)."""
    positions = [p.tolist() for p in pivots] + [
        (d * ln).tolist() for d, ln in zip(dirs, lengths, strict=True)
    ]
    inertial = [(d * ln / 2).tolist() for d, ln in zip(dirs, lengths, strict=True)] + [
        [0.0, 0.0, 0.0]
    ] * 6
    return _LinkLists(
        masses=[cfg.roadarm.mass] * 6 + [cfg.wheel.mass] * 6,
        collisions=[-1] * 12,
        visuals=visuals,
        positions=positions,
        inertial=inertial,
        parents=[0] * 6 + list(range(1, 7)),
        axes=[[0.0, 1.0, 0.0]] * 12,
    )


def _front_part(
    links: _LinkLists, split: ChassisSplit, front: _Part, shapes: ShapeCache, pivots: np.ndarray,
    rgba: list[float],
) -> tuple[np.ndarray, np.ndarray]:  # fmt: skip
    """Add the chassis front part as link 13 (index 12), on a roll joint about the split axis,
    and hang the arms ahead of the split from it; return the axis point and which arms moved."""
    axis = np.array([split.x, 0.0, split.axis_z])
    on_front = pivots[:, 0] > split.x
    if on_front.all() or not on_front.any():
        raise ValueError(f"chassis split at x = {split.x} m leaves one part without wheels")
    for i in np.flatnonzero(on_front):
        links.parents[i] = 13
        links.positions[i] = (pivots[i] - axis).tolist()
    front_col = shapes.collision(
        shapeType=pb.GEOM_BOX,
        halfExtents=front.box_half,
        collisionFramePosition=(front.box_centre - axis).tolist(),
    )
    links.masses.append(front.mass)
    links.collisions.append(front_col)
    links.visuals.append(
        _box_visual(shapes, front.box_half, (front.box_centre - axis).tolist(), rgba)
    )
    links.positions.append(axis.tolist())
    links.inertial.append((front.cg - axis).tolist())
    links.parents.append(0)
    links.axes.append([1.0, 0.0, 0.0])
    return axis, on_front


def build_vehicle(
    client: int,
    cfg: VehicleConfig,
    extra_spin_inertia: float = 0.0,
    split: ChassisSplit | None = None,
    shapes: ShapeCache | None = None,
) -> VehicleBody:
    """Create the vehicle multibody in ``client`` at the origin (the Simulator places it).

    ``extra_spin_inertia`` (kg m^2) is added to each wheel about its axle: the motor rotor
    reflected through the hub gear, J_rotor G^2. ``split`` cuts the chassis in two. ``shapes``
    reuses the shapes of earlier builds in the same client.
    """
    shapes = shapes or ShapeCache(client)
    parts = _chassis_parts(cfg, split)
    base = parts[0]
    rgba = [0.25, 0.45, 0.25, 1.0]
    collision = shapes.collision(
        shapeType=pb.GEOM_BOX,
        halfExtents=base.box_half,
        collisionFramePosition=base.box_centre.tolist(),
    )
    chassis_vis = _box_visual(shapes, base.box_half, base.box_centre.tolist(), rgba)
    link_vis = _link_visuals(shapes, cfg)
    dirs = np.array([_arm_direction(cfg, n) for n in WHEELS.names])
    pivots = np.array([cfg.roadarms[n].pivot for n in WHEELS.names])
    lengths = np.array([cfg.roadarms[n].length for n in WHEELS.names])
    links = _arm_and_wheel_links(cfg, link_vis, pivots, dirs, lengths)
    on_front = axis = None
    if split is not None:
        axis, on_front = _front_part(links, split, parts[1], shapes, pivots, rgba)
    masses, positions = links.masses, links.positions
    n_links = len(masses)
    body = pb.createMultiBody(
        baseMass=base.mass,
        baseCollisionShapeIndex=collision,
        baseVisualShapeIndex=chassis_vis,
        basePosition=[0.0, 0.0, 0.0],
        baseOrientation=[0.0, 0.0, 0.0, 1.0],
        baseInertialFramePosition=base.cg.tolist(),
        baseInertialFrameOrientation=[0.0, 0.0, 0.0, 1.0],
        linkMasses=masses,
        linkCollisionShapeIndices=links.collisions,
        linkVisualShapeIndices=links.visuals,
        linkPositions=positions,
        linkOrientations=[[0.0, 0.0, 0.0, 1.0]] * n_links,
        linkInertialFramePositions=links.inertial,
        linkInertialFrameOrientations=[[0.0, 0.0, 0.0, 1.0]] * n_links,
        linkParentIndices=links.parents,
        linkJointTypes=[pb.JOINT_REVOLUTE] * n_links,
        linkJointAxis=links.axes,
        useMaximalCoordinates=False,
        physicsClientId=client,
    )
    joints = _link_map(client, body, pivots, split is not None)
    arm_joints, wheel_joints = joints.arms, joints.wheels
    _set_dynamics(client, body, cfg, joints, extra_spin_inertia, parts)
    centres = np.array([wheel_centre_design(cfg.roadarms[n]) for n in WHEELS.names])
    twist = () if joints.twist is None else (joints.twist,)
    return VehicleBody(
        client=client,
        body=body,
        arm_joints=arm_joints,
        wheel_joints=wheel_joints,
        all_joints=arm_joints + wheel_joints + twist,
        cg=base.cg.copy(),  # the base's CG: the chassis's, or its rear part's
        pivots=pivots,
        arm_dirs=dirs,
        wheel_centres=centres,
        twist_joint=joints.twist,
        on_front=on_front,
        axis_point=axis,
    )


def _set_dynamics(
    client: int,
    body: int,
    cfg: VehicleConfig,
    links: LinkMap,
    extra_spin: float,
    parts: list[_Part],
) -> None:
    """Zero PyBullet's damping, disable sleeping and motors, set every inertia.

    PyBullet 3.2 quirk: ``localInertiaDiagonal`` passed to ``changeDynamics`` of a link in the
    same call as ``linearDamping``, ``activationState`` or ``maxJointVelocity`` is written to the
    base instead. Inertias are therefore set alone, after everything else (tests check them).
    """
    n = pb.getNumJoints(body, physicsClientId=client)
    for link in (-1, *range(n)):
        pb.changeDynamics(
            body,
            link,
            linearDamping=0.0,
            angularDamping=0.0,
            jointDamping=0.0,
            maxJointVelocity=1000.0,
            activationState=pb.ACTIVATION_STATE_DISABLE_SLEEPING,
            physicsClientId=client,
        )
    # The body meets the ground through a compliant contact (a belly that sinks into soft soil
    # or lands hard would otherwise be kicked out by PyBullet's penetration recovery).
    chassis_links = (-1,) if links.twist is None else (-1, links.twist)
    for link in chassis_links:
        pb.changeDynamics(
            body,
            link,
            lateralFriction=cfg.chassis.ground_friction,
            contactStiffness=BELLY_CONTACT_STIFFNESS,
            contactDamping=BELLY_CONTACT_DAMPING,
            physicsClientId=client,
        )
    arm_i = cfg.roadarm.inertia
    w = cfg.wheel
    for arm, wheel in zip(links.arms, links.wheels, strict=True):
        pb.changeDynamics(
            body, arm, localInertiaDiagonal=[0.2 * arm_i, arm_i, arm_i], physicsClientId=client
        )
        pb.changeDynamics(
            body,
            wheel,
            localInertiaDiagonal=[w.tilt_inertia, w.spin_inertia + extra_spin, w.tilt_inertia],
            physicsClientId=client,
        )
    for link, part in zip(chassis_links, parts, strict=True):
        pb.changeDynamics(body, link, localInertiaDiagonal=part.inertia, physicsClientId=client)
    # Default velocity motors hold every joint; switch them off (forces 0).
    pb.setJointMotorControlArray(
        body, list(range(n)), pb.VELOCITY_CONTROL, forces=[0.0] * n, physicsClientId=client
    )


@dataclass(frozen=True)
class LinkMap:
    """PyBullet link indices of the roadarms and wheels, in wheel order LF..RR.

    PyBullet reorders the links of ``createMultiBody`` depth first, so the indices are found
    from the joint tree rather than assumed from the creation order.
    """

    arms: tuple[int, ...]
    wheels: tuple[int, ...]
    twist: int | None = None


def _link_map(client: int, body: int, pivots: np.ndarray, split: bool = False) -> LinkMap:
    n = pb.getNumJoints(body, physicsClientId=client)
    info = [pb.getJointInfo(body, j, physicsClientId=client) for j in range(n)]
    parent = {j: info[j][16] for j in range(n)}
    twist = None
    if split:  # the one child of the base turning about x
        twist = next(j for j in range(n) if parent[j] == -1 and abs(info[j][13][0]) > 0.5)
    arms = [j for j in range(n) if parent[j] in (-1, twist) and j != twist]
    states = pb.getLinkStates(body, arms, computeForwardKinematics=1, physicsClientId=client)
    frames = np.array([s[4] for s in states])
    order = [int(np.argmin(np.linalg.norm(frames - p, axis=1))) for p in pivots]
    if sorted(order) != list(range(6)):
        raise RuntimeError("could not match PyBullet links to roadarm pivots")
    arm_ids = tuple(arms[k] for k in order)
    wheel_ids = tuple(next(j for j in range(n) if parent[j] == a) for a in arm_ids)
    return LinkMap(arms=arm_ids, wheels=wheel_ids, twist=twist)
