"""The vehicle as the views draw it: a visual-only PyBullet multibody built from the vehicle
config, posed from a recorded (or live) state.

Its links mirror the simulated body's (:mod:`skidsteer_env.vehicle.multibody`): the base is
the vehicle frame, each roadarm turns about y at its pivot and each wheel about y at its arm's
end, with the same link frames, so a link's world pose here is the simulated link's for the
same base pose and joint angles (``tests/test_views.py`` checks it against PyBullet's link
states). A chassis split by ``chassis_torsion`` is drawn in two parts joined about x. Each strut
is two more links: a housing turning about y at its chassis point and a rod sliding in it,
set so the rod's end meets the arm at ``strut_arm_point`` (pure geometry of the arm angle).

Shapes (:mod:`skidsteer_env.view.geometry`): the hull (chassis box with a sloped front), an
engine deck, a sensor cab at the front, head and tail lights; arms as bars; wheels with tread
lugs, rims and spokes, so spin and slip show. Nothing here has mass that matters or a
collision shape: the world it lives in is only drawn.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import pybullet as pb

from skidsteer_env import effects as effect_library
from skidsteer_env.config import VehicleConfig
from skidsteer_env.view import geometry as geo
from skidsteer_env.view.bullet import MeshFiles, Palette, load_texture, visual_shape
from skidsteer_env.wheels import WHEELS

Y_AXIS, X_AXIS = (0.0, 1.0, 0.0), (1.0, 0.0, 0.0)


@dataclass(frozen=True)
class VehicleLook:
    """The vehicle's colours (RGB in [0, 1])."""

    body: geo.Color = (0.36, 0.40, 0.22)  # olive drab
    deck: geo.Color = (0.28, 0.31, 0.17)
    cab: geo.Color = (0.42, 0.46, 0.27)
    glass: geo.Color = (0.10, 0.13, 0.16)
    head_light: geo.Color = (1.0, 0.95, 0.7)
    tail_light: geo.Color = (0.85, 0.1, 0.08)
    arm: geo.Color = (0.22, 0.22, 0.21)
    strut: geo.Color = (0.12, 0.12, 0.12)
    rod: geo.Color = (0.78, 0.78, 0.8)
    wheel: geo.WheelLook = field(default_factory=geo.WheelLook)


@dataclass(frozen=True)
class Station:
    """One wheel station's geometry in its parent part's frame (m): roadarm pivot, arm
    direction at angle 0 and length, strut chassis point and arm point (along the arm)."""

    pivot: np.ndarray
    direction: np.ndarray
    length: float
    strut_top: np.ndarray
    strut_along: float

    def strut(self, arm_angle: np.ndarray | float) -> tuple[np.ndarray, np.ndarray]:
        """The strut housing's angle about y (rad, from its design direction) and the rod's
        extension (m, from its design length) for roadarm angles ``arm_angle`` (rad)."""
        q = np.asarray(arm_angle, dtype=float)
        dx, dz = self.direction[0], self.direction[2]
        c, s = np.cos(q), np.sin(q)
        # R_y(q) applied to the arm direction (x, 0, z): (c x + s z, -s x + c z)
        ax = self.pivot[0] + self.strut_along * (c * dx + s * dz) - self.strut_top[0]
        az = self.pivot[2] + self.strut_along * (-s * dx + c * dz) - self.strut_top[2]
        v0 = self.pivot + self.strut_along * self.direction - self.strut_top
        angle = np.arctan2(-az, ax) - math.atan2(-v0[2], v0[0])
        return angle, np.hypot(ax, az) - math.hypot(v0[0], v0[2])

    @property
    def strut_design(self) -> np.ndarray:
        """From the strut's chassis point to its arm point at arm angle 0 (m)."""
        return self.pivot + self.strut_along * self.direction - self.strut_top


def built_geometry(vehicle: VehicleConfig) -> tuple[VehicleConfig, tuple[float, float] | None]:
    """The vehicle as the simulator builds it (configuring effects folded in) and its chassis
    split (x, axis height, m) if an effect splits it (as ``Simulator`` does)."""
    cfg = effect_library.configured(vehicle)
    split = None
    for cls, params in effect_library.active(vehicle):
        structure = cls.structure(params)
        if structure is not None:
            split = (float(structure["x"]), float(structure["axis_z"]))
    return cfg, split


def geometry_key(vehicle: VehicleConfig) -> str:
    """What the drawn vehicle depends on (body box, roadarms, tire size, chassis split): equal
    keys draw the same (a new mass or CG draws nothing new)."""
    cfg, split = built_geometry(vehicle)
    c = cfg.chassis
    parts = (
        c.length,
        c.width,
        c.height,
        c.box_centre,
        cfg.roadarms,
        cfg.tire.radius,
        cfg.tire.width,
        split,
    )
    return repr(parts)


def _direction(cfg: VehicleConfig, name: str) -> np.ndarray:
    arm = cfg.roadarms[name]
    a = math.radians(arm.design_angle)
    sign = 1.0 if arm.orientation == "leading" else -1.0
    return np.array([sign * math.cos(a), 0.0, -math.sin(a)])


def stations(cfg: VehicleConfig) -> list[Station]:
    """The six stations (wheel order) in the vehicle frame."""
    out = []
    for name in WHEELS.names:
        arm = cfg.roadarms[name]
        out.append(
            Station(
                np.array(arm.pivot, float),
                _direction(cfg, name),
                arm.length,
                np.array(arm.strut_chassis_point, float),
                arm.strut_arm_point,
            )
        )
    return out


def chassis_meshes(cfg: VehicleConfig, look: VehicleLook) -> list[geo.Mesh]:
    """The body's parts in the vehicle frame: hull, deck, cab, glass, lights."""
    c = cfg.chassis
    L, W, H = c.length, c.width, c.height
    cx, cy, cz = c.box_centre
    hull = geo.box_corners((L, W, H), (cx, cy, cz))
    top = hull[:, 2] > cz
    front, rear = hull[:, 0] > cx, hull[:, 0] < cx
    hull[top & front, 0] -= 0.35 * H  # sloped glacis: the front reads at a glance
    hull[top & rear, 0] += 0.08 * H
    z_top = cz + 0.5 * H
    deck = geo.box((0.45 * L, 0.8 * W, 0.04), (cx - 0.2 * L, cy, z_top + 0.02), look.deck)
    cab_x = cx + 0.5 * L - 0.35 * H - 0.2 * L
    cab = geo.box((0.3 * L, 0.7 * W, 0.35 * H), (cab_x, cy, z_top + 0.175 * H), look.cab)
    glass = geo.box(
        (0.02, 0.6 * W, 0.14 * H), (cab_x + 0.15 * L + 0.01, cy, z_top + 0.2 * H), look.glass
    )
    parts = [geo.hexahedron(hull, look.body), deck, cab, glass]
    for side in (-1.0, 1.0):
        y = cy + side * 0.36 * W
        parts.append(
            geo.box((0.03, 0.16, 0.08), (cx + 0.5 * L + 0.015, y, cz + 0.2 * H), look.head_light)
        )
        parts.append(
            geo.box((0.03, 0.14, 0.06), (cx - 0.5 * L - 0.015, y, cz + 0.3 * H), look.tail_light)
        )
    return parts


def arm_mesh(st: Station, look: VehicleLook) -> geo.Mesh:
    """A roadarm in its link frame (origin at the pivot, angle 0)."""
    end = st.direction * st.length
    boss = geo.cylinder(0.07, 0.18, look.arm, 16)
    return geo.merge(
        [
            geo.bar((0.0, 0.0, 0.0), end, 0.09, look.arm),
            boss,
            geo.cylinder(0.11, 0.12, look.arm, 16).moved(end),
        ]
    )


def _along(v: np.ndarray, start: float, stop: float, radius: float, color: geo.Color) -> geo.Mesh:
    """A rod along the unit vector ``v`` (x-z plane) from ``start`` to ``stop`` m."""
    pitch = math.atan2(-v[2], v[0])
    piece = geo.rod(stop - start, radius, color).transformed(geo.rot_y(math.pi / 2), (0, 0, 0))
    return piece.moved((start, 0.0, 0.0)).transformed(geo.rot_y(pitch), (0.0, 0.0, 0.0))


def strut_meshes(st: Station, look: VehicleLook) -> tuple[geo.Mesh, geo.Mesh]:
    """(housing, rod) of a strut in their link frame (origin at the chassis point, design)."""
    v = st.strut_design
    n = float(np.linalg.norm(v))
    u = v / n
    return (_along(u, 0.0, 0.55 * n, 0.065, look.strut), _along(u, 0.45 * n, n, 0.032, look.rod))


@dataclass(frozen=True)
class Link:
    """One part on a joint: its mesh (link frame), parent link (-1: the base), the joint's
    position in the parent's frame (m), kind (revolute or prismatic) and unit axis."""

    name: str
    mesh: geo.Mesh
    parent: int
    position: tuple[float, float, float]
    prismatic: bool
    axis: np.ndarray


class VehicleModel:
    """The drawn vehicle as a kinematic tree, no PyBullet in it: the base's mesh (vehicle
    frame) and the :class:`Link` list in depth-first order (what PyBullet keeps as given).

    ``arm_links``, ``wheel_links``, ``housing_links``, ``rod_links`` (wheel order) and
    ``twist_link`` (a split chassis) index :attr:`links`.
    """

    def __init__(self, vehicle: VehicleConfig, look: VehicleLook | None = None) -> None:
        self.look = look = look or VehicleLook()
        self.cfg, split = built_geometry(vehicle)
        cfg = self.cfg
        base = chassis_meshes(cfg, look)
        self.links: list[Link] = []
        self.twist_link: int | None = None
        axis = None
        if split is not None:
            axis = np.array([split[0], 0.0, split[1]])
            front = [m for m in base if m.vertices[:, 0].mean() > split[0]]
            base = [m for m in base if m.vertices[:, 0].mean() <= split[0]]
            mesh = geo.merge(front).moved(-axis) if front else _dot()
            self.twist_link = self._add("front", mesh, -1, axis, False, X_AXIS)
        self.base = geo.merge(base)
        self.stations = stations(cfg)
        wheel = geo.wheel(cfg.tire.radius, cfg.tire.width, look.wheel)
        on_front = [axis is not None and st.pivot[0] > axis[0] for st in self.stations]
        joints = {}
        for i in sorted(range(WHEELS.count), key=lambda i: not on_front[i]):  # front part first
            local = stations_shift(self.stations[i], axis if on_front[i] else None)
            parent = self.twist_link if on_front[i] else -1
            joints[i] = (local, *self._station(WHEELS.names[i], local, parent, wheel))
        self.local_stations = [joints[i][0] for i in range(WHEELS.count)]
        self.arm_links, self.wheel_links, self.housing_links, self.rod_links = (
            [joints[i][k] for i in range(WHEELS.count)] for k in range(1, 5)
        )

    def _add(self, name: str, mesh: geo.Mesh, parent: int, position, prismatic: bool, axis) -> int:
        pos = tuple(float(p) for p in position)
        self.links.append(Link(name, mesh, parent, pos, prismatic, np.asarray(axis, float)))
        return len(self.links) - 1

    def _station(
        self, wheel_name: str, st: Station, parent: int, wheel: geo.Mesh
    ) -> tuple[int, int, int, int]:
        """Add one station's links (arm, wheel, strut housing, strut rod); their indices."""
        look = self.look
        arm = self._add(f"arm_{wheel_name}", arm_mesh(st, look), parent, st.pivot, False, Y_AXIS)
        end = st.direction * st.length
        spin = self._add(f"wheel_{wheel_name}", wheel, arm, end, False, Y_AXIS)
        housing, rod = strut_meshes(st, look)
        h = self._add(f"strut_{wheel_name}", housing, parent, st.strut_top, False, Y_AXIS)
        u = st.strut_design / np.linalg.norm(st.strut_design)
        return arm, spin, h, self._add(f"rod_{wheel_name}", rod, h, (0.0, 0.0, 0.0), True, u)

    def joint_values(self, arm, spin, twist=0.0) -> np.ndarray:
        """Every link's joint value (rad, or m for a rod), by link index, for roadarm and
        spin angles (rad, (6,) or (N, 6)) and chassis twist (rad, scalar or (N,)): the struts
        follow their arms (:meth:`Station.strut`). Shape (links,) or (N, links)."""
        arm = np.asarray(arm, dtype=float)
        values = np.zeros(arm.shape[:-1] + (len(self.links),))
        values[..., self.arm_links] = arm
        values[..., self.wheel_links] = spin
        for i, st in enumerate(self.local_stations):
            angle, extension = st.strut(arm[..., i])
            values[..., self.housing_links[i]] = angle
            values[..., self.rod_links[i]] = extension
        if self.twist_link is not None:
            values[..., self.twist_link] = twist
        return values

    def entity_paths(self, root: str) -> list[str]:
        """A path per link under ``root`` following the tree (``root/arm_LF/wheel_LF``)."""
        paths: list[str] = []
        for link in self.links:
            parent = root if link.parent < 0 else paths[link.parent]
            paths.append(f"{parent}/{link.name}")
        return paths


class VehicleVisual:
    """The visual multibody of ``vehicle`` (or of a :class:`VehicleModel`) in ``client``
    (module docstring); its joint indices are the model's link indices (``arm_joints``,
    ``wheel_joints``, ``twist_joint``)."""

    def __init__(
        self,
        client: int,
        vehicle: VehicleConfig | VehicleModel,
        files: MeshFiles,
        look: VehicleLook | None = None,
    ) -> None:
        self.client = client
        model = vehicle if isinstance(vehicle, VehicleModel) else VehicleModel(vehicle, look)
        self.model = model
        self.arm_joints, self.wheel_joints = list(model.arm_links), list(model.wheel_links)
        self.twist_joint = model.twist_link
        self.body = self._create(files)

    def _create(self, files: MeshFiles) -> int:
        model, cid = self.model, self.client
        palette = Palette([model.base, *(link.mesh for link in model.links)])
        tex = load_texture(cid, files.png(palette.image(), "vehicle-palette"))

        def shape(m: geo.Mesh) -> int:
            return visual_shape(cid, files.obj(m.vertices, m.faces, m.normals, palette.uvs(m)))

        links = model.links
        n = len(links)
        ident, zero = [0.0, 0.0, 0.0, 1.0], [0.0, 0.0, 0.0]
        joint = {False: pb.JOINT_REVOLUTE, True: pb.JOINT_PRISMATIC}
        body = pb.createMultiBody(
            baseMass=0.0,
            baseCollisionShapeIndex=-1,
            baseVisualShapeIndex=shape(model.base),
            basePosition=zero,
            baseOrientation=ident,
            linkMasses=[1.0] * n,
            linkCollisionShapeIndices=[-1] * n,
            linkVisualShapeIndices=[shape(link.mesh) for link in links],
            linkPositions=[list(link.position) for link in links],
            linkOrientations=[ident] * n,
            linkInertialFramePositions=[zero] * n,
            linkInertialFrameOrientations=[ident] * n,
            linkParentIndices=[link.parent + 1 for link in links],
            linkJointTypes=[joint[link.prismatic] for link in links],
            linkJointAxis=[link.axis.tolist() for link in links],
            physicsClientId=cid,
        )
        for k, link in enumerate(links):  # PyBullet keeps a depth-first link list as is
            if pb.getJointInfo(body, k, physicsClientId=cid)[16] != link.parent:
                raise RuntimeError("PyBullet reordered the links of the vehicle visual")
        for k in range(-1, n):
            pb.changeVisualShape(body, k, textureUniqueId=tex, physicsClientId=cid)
        self._joints = list(range(n))
        return body

    def set_pose(self, position, quaternion, arm_angle, spin_angle, twist: float = 0.0) -> None:
        """Place the vehicle: vehicle-frame origin ``position`` (m, world), body-to-world
        ``quaternion`` (x, y, z, w), roadarm and wheel spin angles (rad, wheel order), chassis
        twist (rad, a split chassis only)."""
        values = self.model.joint_values(arm_angle, spin_angle, twist)
        cid = self.client
        pb.resetBasePositionAndOrientation(
            self.body,
            [float(p) for p in position],
            [float(q) for q in quaternion],
            physicsClientId=cid,
        )
        pb.resetJointStatesMultiDof(
            self.body, self._joints, [[float(v)] for v in values], physicsClientId=cid
        )

    def link_frames(self, links: list[int]) -> tuple[np.ndarray, np.ndarray]:
        """World positions (N, 3) and quaternions (N, 4) of the link frames ``links``."""
        states = pb.getLinkStates(
            self.body, links, computeForwardKinematics=1, physicsClientId=self.client
        )
        return np.array([s[4] for s in states]), np.array([s[5] for s in states])


def stations_shift(st: Station, axis: np.ndarray | None) -> Station:
    """The station in the frame of the part it hangs from (the front part's frame is at the
    split axis point)."""
    if axis is None:
        return st
    return Station(st.pivot - axis, st.direction, st.length, st.strut_top - axis, st.strut_along)


def _dot() -> geo.Mesh:
    return geo.box((0.01, 0.01, 0.01), (0.0, 0.0, 0.0), (0.0, 0.0, 0.0))
