"""The scene every view draws: the vehicle visual, the terrain (backdrop and patch), the sky.

A :class:`Scene` owns a PyBullet world of its own (DIRECT for pictures and videos, GUI for
``skidsteer view``), never the simulator's: the physics world keeps no visual meshes (what a
training world costs is unchanged) and its collision ground is never drawn. When the camera
looks far from the terrain patch the scene builds its world again (~1-2 s) on a new DIRECT
connection (PyBullet frees a world's meshes at a reset, but the textures it loaded only when
the connection closes), so its memory stays bounded over a long run; the GUI keeps its window
and connection, so each rebuild there keeps one more patch texture (3 MB).

A picture is TinyRenderer's, then the sky and the haze: where no surface was drawn (depth
1) the sky's gradient by the ray's elevation, and every surface blended towards the horizon
colour with distance (``HAZE_M``), so the terrain's far edge fades instead of ending.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass

import numpy as np
import pybullet as pb

from skidsteer_env.config import VehicleConfig
from skidsteer_env.errors import SkidSteerError
from skidsteer_env.terrain.composite import Terrain
from skidsteer_env.view.bullet import MeshFiles
from skidsteer_env.view.cameras import FAR_M, NEAR_M, Camera, View
from skidsteer_env.view.terrain import TerrainView, sun_direction
from skidsteer_env.view.vehicle import VehicleLook, VehicleVisual
from skidsteer_env.worlds import HoldsWorld, connect, disconnect

HORIZON_RGB = np.array([0.80, 0.86, 0.92])
ZENITH_RGB = np.array([0.33, 0.52, 0.80])
HAZE_M = 1500.0
"""Distance over which the haze takes 63% of a surface's colour, m."""
NO_DISPLAY = (
    "the PyBullet GUI needs a display and DISPLAY is not set: run on a desktop, or headless "
    "under a virtual display (xvfb-run -s '-screen 0 1280x1024x24' skidsteer view RUN_DIR), or "
    "make a video instead (skidsteer video RUN_DIR --out run.mp4)"
)


@dataclass(frozen=True)
class Pose:
    """The vehicle's state as drawn: vehicle-frame origin ``position`` (m, world), body-to-
    world ``quaternion`` (x, y, z, w), roadarm and wheel spin angles (rad, wheel order LF..RR),
    chassis twist (rad), and time (s)."""

    position: np.ndarray
    quaternion: np.ndarray
    arm: np.ndarray
    spin: np.ndarray
    twist: float = 0.0
    time: float = 0.0

    @property
    def heading(self) -> float:
        """Yaw (rad): the direction of the vehicle's x axis in the ground plane."""
        x, y, z, w = self.quaternion
        return math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))


def pose_of(sim) -> Pose:
    """The present pose of a :class:`~skidsteer_env.sim.Simulator`'s vehicle."""
    st = sim.substep_state
    twist = 0.0
    if sim.body.twist_joint is not None:
        twist = float(st.joints["position"][st.joint("twist")])
    return Pose(
        st.com - st.rot @ sim.body.cg,
        st.quat.copy(),
        st.arm_angle.copy(),
        st.spin_angle.copy(),
        twist,
        float(sim.time),
    )


class Scene(HoldsWorld):
    """The drawn world of a vehicle on a terrain (module docstring).

    ``path`` (N, 2) m is drawn on the ground; ``extent`` (x0, x1, y0, y1) m bounds what is
    drawn of a plane; ``gui`` opens the PyBullet GUI (a SkidSteerError naming ``xvfb-run``
    when there is no display).
    """

    def __init__(
        self,
        vehicle: VehicleConfig,
        terrain: Terrain,
        path: np.ndarray | None = None,
        extent: tuple[float, float, float, float] | None = None,
        gui: bool = False,
        look: VehicleLook | None = None,
        shadows: bool = False,
    ) -> None:
        self.vehicle_cfg, self.look, self.gui, self.shadows = vehicle, look, gui, shadows
        self.client = _connect(self, gui)
        self.files = MeshFiles()
        self.terrain = TerrainView(terrain, path, extent)
        self.vehicle: VehicleVisual | None = None
        self.rebuilds = 0

    def close(self) -> None:
        """Disconnect the scene's world and remove its files."""
        disconnect(self, self.client)
        self.client = None
        self.files.close()

    def __enter__(self) -> Scene:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def set_vehicle(self, vehicle: VehicleConfig) -> None:
        """Draw another vehicle (from the next picture on)."""
        self.vehicle_cfg = vehicle
        self.vehicle = None
        self.terrain.corner = None

    def place(self, pose: Pose, view: View) -> None:
        """Pose the vehicle, and rebuild the world first if the camera looks far from the
        terrain patch (or nothing is built yet)."""
        centre = _patch_centre(view, self.terrain.patch_cells * self.terrain.cell)
        if self.vehicle is None or self.terrain.needs_patch(*centre):
            self._build(*centre)
        self.vehicle.set_pose(pose.position, pose.quaternion, pose.arm, pose.spin, pose.twist)

    def _build(self, x: float, y: float) -> None:
        if self.gui or self.rebuilds == 0:
            pb.resetSimulation(physicsClientId=self.client)
        else:  # a new connection: only closing one frees the textures PyBullet has loaded
            disconnect(self, self.client)
            self.client = _connect(self, False)
        cid = self.client
        if self.gui:
            pb.configureDebugVisualizer(pb.COV_ENABLE_RENDERING, 0, physicsClientId=cid)
        self.vehicle = VehicleVisual(cid, self.vehicle_cfg, self.files, self.look)
        self.terrain.build(cid, self.files, x, y)
        if self.gui:
            pb.configureDebugVisualizer(pb.COV_ENABLE_RENDERING, 1, physicsClientId=cid)
        self.rebuilds += 1

    def render(self, pose: Pose, camera: Camera, segmentation: bool = False):
        """A picture (height, width, 3) uint8 of the vehicle at ``pose`` seen by ``camera``
        (TinyRenderer, then sky and haze); with ``segmentation`` also PyBullet's mask
        (height, width) int: body id per pixel, -1 for the sky."""
        view = camera.view(pose.position, pose.heading, pose.time)
        self.place(pose, view)
        vm, pm = camera.matrices(view)
        w, h = camera.width, camera.height
        flags = 0 if segmentation else pb.ER_NO_SEGMENTATION_MASK
        _, _, rgba, depth, seg = pb.getCameraImage(
            w,
            h,
            vm,
            pm,
            renderer=pb.ER_TINY_RENDERER,
            lightDirection=sun_direction().tolist(),
            lightAmbientCoeff=0.45,
            lightDiffuseCoeff=0.6,
            lightSpecularCoeff=0.05,
            shadow=int(self.shadows),
            flags=flags,
            physicsClientId=self.client,
        )
        rgb = np.asarray(rgba, dtype=np.uint8).reshape(h, w, 4)[:, :, :3]
        image = sky_and_haze(
            rgb, np.asarray(depth, dtype=np.float32).reshape(h, w), camera.rays(view), view.forward
        )
        if segmentation:
            return image, np.asarray(seg, dtype=np.int64).reshape(h, w)
        return image

    @property
    def vehicle_body(self) -> int:
        """The vehicle visual's body id in the scene's world."""
        return self.vehicle.body


def _connect(owner: Scene, gui: bool) -> int:
    """A new PyBullet world of ``owner``: DIRECT, or the GUI with a sky-coloured background."""
    if not gui:
        return connect(owner, pb.DIRECT)
    if not os.environ.get("DISPLAY"):
        raise SkidSteerError(NO_DISPLAY)
    r, g, b = HORIZON_RGB
    options = f"--background_color_red={r} --background_color_green={g} --background_color_blue={b}"
    client = connect(owner, pb.GUI, options=options)
    if client < 0:
        raise SkidSteerError(f"could not open the PyBullet GUI on DISPLAY={os.environ['DISPLAY']}")
    for flag in (
        pb.COV_ENABLE_GUI,
        pb.COV_ENABLE_SEGMENTATION_MARK_PREVIEW,
        pb.COV_ENABLE_DEPTH_BUFFER_PREVIEW,
        pb.COV_ENABLE_RGB_BUFFER_PREVIEW,
    ):
        pb.configureDebugVisualizer(flag, 0, physicsClientId=client)
    return client


def _patch_centre(view: View, side: float) -> tuple[float, float]:
    """Where the terrain patch of ``side`` m (smaller than ``PATCH_M`` on a narrow course)
    should be: a quarter of it ahead of the look-at point, along the camera's heading (the
    ground behind the camera is never seen)."""
    f = view.forward[:2]
    n = float(np.hypot(*f))
    ahead = 0.25 * side * f / n if n > 1e-6 else np.zeros(2)
    return float(view.target[0] + ahead[0]), float(view.target[1] + ahead[1])


def sky_and_haze(
    rgb: np.ndarray, depth: np.ndarray, rays: np.ndarray, forward: np.ndarray
) -> np.ndarray:
    """The picture with the sky where nothing was drawn and haze over what was (module
    docstring); ``depth`` is the renderer's [0, 1] buffer, ``rays`` the pixels' unit rays."""
    elevation = np.arcsin(np.clip(rays[..., 2], -1.0, 1.0))
    t = np.clip(elevation / math.radians(55.0), 0.0, 1.0)[..., None] ** 0.8
    sky = HORIZON_RGB + t * (ZENITH_RGB - HORIZON_RGB)
    z = FAR_M * NEAR_M / (FAR_M - (FAR_M - NEAR_M) * depth.astype(float))
    distance = z / np.maximum(rays @ forward, 1e-3)
    haze = (1.0 - np.exp(-distance / HAZE_M))[..., None]
    out = (rgb / 255.0) * (1.0 - haze) + HORIZON_RGB * haze
    background = (depth >= 1.0 - 1e-7)[..., None]
    out = np.where(background, sky, out)
    return np.round(255.0 * np.clip(out, 0.0, 1.0)).astype(np.uint8)
