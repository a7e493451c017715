"""The ground's PyBullet side: a heightfield tile that follows the vehicle, from a per-world pool.

Why a tile, measured with pybullet 3.2.7 (``skidsteer perf --memory`` and the notes in
``docs/PERFORMANCE.md``):

* a ``GEOM_HEIGHTFIELD`` costs PyBullet about 580 bytes and 2.6 us per sample to create: a whole
  course (1.5 to 4 million samples) took 1.7 to 3.3 GB and 7 to 45 s;
* ``removeBody`` frees neither collision nor visual shapes (bullet3 issue #2086, E. Coumans:
  "the memory of createVisualShape and createCollisionShape is not released by a removeBody ...
  only resetSimulation will release that memory"); ``removeCollisionShape`` refuses a shape a
  body has used; so every new ground leaked its shape (~125 MB a procedural course);
* ``createCollisionShape(..., replaceHeightfieldIndex=shape)`` rewrites the samples of a shape in
  place with no growth (0.2 to 0.5 us a sample) but keeps the dimensions, the mesh scale and the
  vertical origin and height range the shape was created with;
* ``createMultiBody`` without a visual shape derives one from the collision shape (another
  ~340 bytes a sample for a heightfield).

Only the chassis box collides with PyBullet's ground (the wheels' contact is computed on the
height map itself), so PyBullet needs the ground only under and around the chassis. The tile is
the block of grid nodes within :data:`TILE_HALF_M` of a centre, on the grid's own nodes (so the
collision triangles are the same wherever the tile is), re-centred by :meth:`GroundTile.follow`
when the vehicle comes within :data:`VEHICLE_REACH_M` + :data:`FOLLOW_SLACK_M` of its edge.
Its shape comes from :class:`WorldPool`: one heightfield per (world, tile dimensions, spacing),
created once with a height range of +-:data:`HEIGHT_RANGE_M` about its origin and rewritten in
place ever after, with one invisible visual shared by every ground body (no derived visual). A
world's pool is recognised by a marker body carrying a token as user data, so a new world on a
recycled client id, or a world after ``resetSimulation``, gets a fresh pool.
"""

from __future__ import annotations

import math
import uuid
from dataclasses import dataclass, field
from typing import Protocol

import numpy as np
import pybullet as pb

TILE_HALF_M = 8.0
"""Half the side of the PyBullet heightfield tile, m (81 x 81 samples at 0.2 m spacing)."""
VEHICLE_REACH_M = 3.0
"""How far from the vehicle origin the chassis box can touch the ground, m (its half diagonal is
2.42 m for the 4.6 x 1.5 m prototype body, plus roll and pitch)."""
FOLLOW_SLACK_M = 1.5
"""Travel between two ``follow`` calls the tile allows for, m (25 m/s at a 20 Hz control step)."""
LEAD_M = 3.0
"""A re-centred tile is centred this far ahead of the vehicle, along its motion, m."""
HEIGHT_RANGE_M = 200.0
"""Height range of a pooled heightfield about its origin, m: a tile's relief must fit in it."""
MAX_TILE_SAMPLES = 1 << 18
"""Samples of a tile at most (PyBullet keeps no usable data beyond ~2 million, see heightmap)."""
_MARKER_KEY = "skidsteer_env.ground_pool"


class HeightGrid(Protocol):
    """A regular grid of heights, m (a :class:`~skidsteer_env.terrain.heightmap.HeightMapSurface`):
    ``heights`` of shape (ny, nx), row j and column i at ``(x0 + i dx, y0 + j dy)``."""

    heights: np.ndarray
    x0: float
    y0: float
    dx: float
    dy: float
    nx: int
    ny: int


@dataclass
class WorldPool:
    """The shapes the ground reuses in one PyBullet world (see the module docstring)."""

    client: int
    token: str = field(default_factory=lambda: uuid.uuid4().hex)
    marker: int = -1
    invisible: int = -1
    heightfields: dict[tuple[int, int, float, float], int] = field(default_factory=dict)
    boxes: dict[tuple[float, float, float], tuple[int, int]] = field(default_factory=dict)

    def valid(self) -> bool:
        """True while this pool's world is the one behind its client id."""
        if not pb.isConnected(self.client) or self.marker < 0:
            return False
        uid = pb.getUserDataId(self.marker, _MARKER_KEY, physicsClientId=self.client)
        return uid >= 0 and pb.getUserData(uid, physicsClientId=self.client) == self.token.encode()

    def open(self) -> None:
        """Create the marker body and the invisible visual in a new world."""
        cid = self.client
        self.invisible = pb.createVisualShape(
            pb.GEOM_BOX, halfExtents=[0.005] * 3, rgbaColor=[0, 0, 0, 0], physicsClientId=cid
        )
        self.marker = pb.createMultiBody(0.0, -1, -1, [0.0, 0.0, -1e4], physicsClientId=cid)
        pb.addUserData(self.marker, _MARKER_KEY, self.token, physicsClientId=cid)

    def heightfield(self, rows: int, cols: int, dx: float, dy: float) -> int:
        """The world's heightfield shape of ``rows`` x ``cols`` samples (x by y) at (dx, dy)."""
        key = (rows, cols, dx, dy)
        if key not in self.heightfields:
            init = np.zeros(rows * cols)  # extremes fix the origin (0) and the height range
            init[0], init[-1] = -HEIGHT_RANGE_M, HEIGHT_RANGE_M
            self.heightfields[key] = pb.createCollisionShape(
                pb.GEOM_HEIGHTFIELD, meshScale=[dx, dy, 1.0], heightfieldData=init.tolist(),
                numHeightfieldRows=rows, numHeightfieldColumns=cols, physicsClientId=self.client,
            )  # fmt: skip
        return self.heightfields[key]

    def box(self, half: tuple[float, float, float], rgba: tuple[float, ...]) -> tuple[int, int]:
        """The world's (collision, visual) box of half extents ``half`` (m)."""
        if half not in self.boxes:
            cid = self.client
            col = pb.createCollisionShape(pb.GEOM_BOX, halfExtents=half, physicsClientId=cid)
            vis = pb.createVisualShape(
                pb.GEOM_BOX, halfExtents=half, rgbaColor=list(rgba), physicsClientId=cid
            )
            self.boxes[half] = (col, vis)
        return self.boxes[half]


_POOLS: dict[int, WorldPool] = {}


def world_pool(client: int) -> WorldPool:
    """The pool of the world behind ``client`` (a new one for a new or reset world)."""
    pool = _POOLS.get(client)
    if pool is None or not pool.valid():
        pool = WorldPool(client)
        pool.open()
        _POOLS[client] = pool
    return pool


class GroundTile:
    """The PyBullet heightfield body of a height map around a moving centre (one world)."""

    def __init__(self, surface: HeightGrid, client: int, half_m: float = TILE_HALF_M):
        # the grid, not the surface: the surface keeps its tiles, and a reference back would be a
        # cycle that only the cyclic collector frees (old courses' grids piled up between runs)
        self.heights, self.client = surface.heights, client
        self.origin, self.spacing = (surface.x0, surface.y0), (surface.dx, surface.dy)
        self.grid_nodes = (surface.nx, surface.ny)
        self.nx = min(surface.nx, 2 * math.ceil(half_m / surface.dx) + 1)
        self.ny = min(surface.ny, 2 * math.ceil(half_m / surface.dy) + 1)
        if self.nx * self.ny > MAX_TILE_SAMPLES:
            raise ValueError(
                f"height map spacing {surface.dx:g} x {surface.dy:g} m is too fine for a "
                f"{2 * half_m:g} m PyBullet tile (at most {MAX_TILE_SAMPLES} samples)"
            )
        # the vehicle may go this far (m) from the tile centre before the tile must move
        self.reach = (
            0.5 * (self.nx - 1) * surface.dx - VEHICLE_REACH_M - FOLLOW_SLACK_M,
            0.5 * (self.ny - 1) * surface.dy - VEHICLE_REACH_M - FOLLOW_SLACK_M,
        )
        pool = world_pool(client)
        self.shape = pool.heightfield(self.nx, self.ny, surface.dx, surface.dy)
        self.corner: tuple[int, int] | None = None  # (i0, j0) of the tile's first node
        self.centre = (math.nan, math.nan)
        self.body = pb.createMultiBody(0.0, self.shape, pool.invisible, physicsClientId=client)
        pb.changeDynamics(
            self.body, -1, lateralFriction=surface.lateral_friction, physicsClientId=client
        )
        x0, x1, y0, y1 = surface.extent
        self.place(0.5 * (x0 + x1), 0.5 * (y0 + y1))

    def follow(self, x: float, y: float, recentre: bool = False) -> bool:
        """Keep the tile under a vehicle at (x, y) m: re-centre it (ahead of the vehicle's motion)
        when the vehicle nears its edge, or at (x, y) exactly when ``recentre`` (a reset, so that
        the world is the same whatever came before). True if the tile moved."""
        if not (math.isfinite(x) and math.isfinite(y)):
            return False  # a numerical failure is reported by the health check, not here
        if recentre:
            return self.place(x, y)
        ex, ey = x - self.centre[0], y - self.centre[1]
        if abs(ex) <= self.reach[0] and abs(ey) <= self.reach[1]:
            return False
        norm = math.hypot(ex, ey)
        return self.place(x + LEAD_M * ex / norm, y + LEAD_M * ey / norm)

    def place(self, x: float, y: float) -> bool:
        """Centre the tile on the grid node nearest (x, y) (kept inside the grid); True if the
        tile moved."""
        if not (math.isfinite(x) and math.isfinite(y)):
            return False
        (x0, y0), (dx, dy) = self.origin, self.spacing
        i0 = _first_node(x, x0, dx, self.grid_nodes[0], self.nx)
        j0 = _first_node(y, y0, dy, self.grid_nodes[1], self.ny)
        if (i0, j0) == self.corner:
            return False
        rows = self.heights[j0 : j0 + self.ny, i0 : i0 + self.nx]
        lo, hi = float(rows.min()), float(rows.max())
        z_ref = 0.5 * (lo + hi)
        if hi - lo > 2.0 * HEIGHT_RANGE_M:
            raise ValueError(f"terrain relief {hi - lo:.0f} m within one tile exceeds 400 m")
        pb.createCollisionShape(
            pb.GEOM_HEIGHTFIELD, meshScale=[dx, dy, 1.0],
            heightfieldData=(rows - z_ref).ravel().tolist(), numHeightfieldRows=self.nx,
            numHeightfieldColumns=self.ny, replaceHeightfieldIndex=self.shape,
            physicsClientId=self.client,
        )  # fmt: skip
        cx = x0 + dx * (i0 + 0.5 * (self.nx - 1))
        cy = y0 + dy * (j0 + 0.5 * (self.ny - 1))
        pb.resetBasePositionAndOrientation(
            self.body, [cx, cy, z_ref], [0.0, 0.0, 0.0, 1.0], physicsClientId=self.client
        )
        self.corner, self.centre = (i0, j0), (cx, cy)
        return True


def _first_node(v: float, v0: float, dv: float, n: int, m: int) -> int:
    """Index of the first of ``m`` nodes (of ``n``) centred as near as can be on coordinate v."""
    centre = round((v - v0) / dv)
    return int(min(max(centre - (m - 1) // 2, 0), n - m))
