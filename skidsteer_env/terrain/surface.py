"""Terrain surface geometry: height and unit normal at any (x, y), vectorised.

A surface answers ``height_and_normal(x, y)`` for arrays of points (the six wheels at once) and
builds its own PyBullet body for chassis collision (wheels never touch PyBullet geometry; their
contact is computed by the tire model from this interface). World frame: z up.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from typing import TYPE_CHECKING

import numpy as np
import pybullet as pb

if TYPE_CHECKING:
    from skidsteer_env.terrain.pybullet_ground import GroundTile


def broadcast_points(
    x: np.ndarray, y: np.ndarray
) -> tuple[tuple[int, ...], np.ndarray, np.ndarray]:
    """Common shape of query coordinates ``x``, ``y`` and both flattened (float arrays)."""
    x = np.asarray(x, dtype=float)
    y = np.asarray(y, dtype=float)
    shape = x.shape
    if y.shape != shape:
        shape = np.broadcast_shapes(x.shape, y.shape)
        x, y = np.broadcast_to(x, shape), np.broadcast_to(y, shape)
    return shape, x.ravel(), y.ravel()


class Surface(ABC):
    """Height field z = h(x, y) with its upward unit normal."""

    name: str = "surface"
    uniform: bool = False  # one height and normal everywhere (the simulator asks once)

    @abstractmethod
    def height(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """Surface height (m) at points ``x``, ``y`` (any equal shapes)."""

    @abstractmethod
    def height_and_normal(self, x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Height (shape of ``x``) and upward unit normal (shape ``x.shape + (3,)``)."""

    @abstractmethod
    def build_pybullet(self, client: int) -> int:
        """Create the collision (and visual) body in ``client``; return its body id."""

    def fill_height_and_normal(
        self, x: np.ndarray, y: np.ndarray, height: np.ndarray, normal: np.ndarray
    ) -> None:
        """:meth:`height_and_normal` at the points of the 1-D float arrays ``x``, ``y``,
        written into ``height`` (N,) and ``normal`` (N, 3) (the simulator's query; views of any
        strides)."""
        h, n = self.height_and_normal(x, y)
        height[:] = h
        normal[:] = n

    def ground_kernel(self) -> tuple[object, tuple] | None:
        """A compiled kernel and its leading arguments that, called with ``(*args, x, y,
        height, normal)``, does what :meth:`fill_height_and_normal` does (the simulator then
        calls it past numba's dispatch), or None."""
        return None

    def follow(self, client: int, x: float, y: float, recentre: bool = False) -> None:
        """Keep the PyBullet body of ``client`` under a vehicle at (x, y) m (a surface built in
        tiles moves them; ``recentre``: as after a reset). Nothing for whole-surface bodies."""
        return None

    def ground_tile(self, client: int) -> GroundTile | None:
        """The tile :meth:`follow` moves in ``client`` (a surface built in tiles), or None."""
        return None

    def build_visual(self, client: int) -> int | None:
        """Create a visual-only body for rendering in ``client`` if the collision body has no
        visual PyBullet's TinyRenderer draws; its id, or None when none is needed."""
        return None

    def normal(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """Upward unit normal at the points, shape ``x.shape + (3,)``."""
        return self.height_and_normal(x, y)[1]


class PlaneSurface(Surface):
    """An infinite plane through the origin height ``z0`` with grade ``grade`` along ``heading``.

    ``grade`` is rise over run (0.1 is a 10% slope) climbing in the direction ``heading_rad``
    (0 = +x). ``grade=0`` is the flat plane.
    """

    def __init__(self, grade: float = 0.0, heading_rad: float = 0.0, z0: float = 0.0) -> None:
        if not math.isfinite(grade) or abs(grade) > 2.0:
            raise ValueError(f"grade {grade!r} outside [-2, 2] (rise over run)")
        self.grade = float(grade)
        self.heading_rad = float(heading_rad)
        self.z0 = float(z0)
        self._gx = self.grade * math.cos(self.heading_rad)
        self._gy = self.grade * math.sin(self.heading_rad)
        n = np.array([-self._gx, -self._gy, 1.0])
        self._normal = n / np.linalg.norm(n)
        self._cache: dict[tuple[int, ...], tuple[np.ndarray, np.ndarray]] = {}
        self.name = "flat" if self.grade == 0.0 else f"slope-{100 * self.grade:g}pct"
        self.uniform = self.grade == 0.0

    @property
    def slope_angle_rad(self) -> float:
        """Inclination of the plane from horizontal (rad)."""
        return math.atan(abs(self.grade))

    def height(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        if self.grade == 0.0:
            return np.full(np.shape(x), self.z0)
        return self.z0 + self._gx * np.asarray(x) + self._gy * np.asarray(y)

    def height_and_normal(self, x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        shape = np.shape(x)
        cached = self._cache.get(shape)
        if cached is None:  # read-only arrays per query shape, reused every substep
            flat = np.full(shape, self.z0)
            flat.flags.writeable = False
            cached = (flat, np.broadcast_to(self._normal, shape + (3,)))
            self._cache[shape] = cached
        if self.grade == 0.0:
            return cached
        return self.height(x, y), cached[1]

    def build_pybullet(self, client: int) -> int:
        # A large thin box rather than GEOM_PLANE so that TinyRenderer draws it too; its shapes
        # are the world's pooled ones (PyBullet never frees a shape, see pybullet_ground).
        from skidsteer_env.terrain.pybullet_ground import world_pool

        half = (500.0, 500.0, 2.0)  # thick, so a deeply sunk chassis cannot tunnel through
        col, vis = world_pool(client).box(half, (0.55, 0.55, 0.5, 1.0))
        axis = np.cross([0.0, 0.0, 1.0], self._normal)
        s = float(np.linalg.norm(axis))
        if s > 1e-12:
            angle = math.asin(min(1.0, s))
            quat = pb.getQuaternionFromAxisAngle((axis / s).tolist(), angle)
        else:
            quat = (0.0, 0.0, 0.0, 1.0)
        centre = np.array([0.0, 0.0, self.z0]) - half[2] * self._normal
        body = pb.createMultiBody(0.0, col, vis, centre.tolist(), quat, physicsClientId=client)
        pb.changeDynamics(body, -1, lateralFriction=0.6, physicsClientId=client)
        return body
