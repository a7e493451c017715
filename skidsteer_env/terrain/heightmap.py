"""Gridded terrain: a height map on a regular (x, y) grid, with its PyBullet bodies.

Interpolation (chosen per surface with ``interpolation=``):

* ``"cubic"`` (default): tensor-product Catmull-Rom (Keys cubic convolution, a = -1/2; R. Keys,
  "Cubic convolution interpolation for digital image processing", IEEE Trans. ASSP 29(6), 1981).
  It interpolates the nodes and is C1: height *and* gradient are continuous across cell edges,
  so the tire normal (and hence the contact force direction) has no jumps when a wheel crosses
  a cell edge. Cost: a 4x4 instead of a 2x2 gather, measured the same as bilinear at 6 points.
* ``"bilinear"``: the classic bilinear patch; the height is C0 and the normal, taken from the
  analytic gradient of the patch, jumps at cell edges (by an amount of the order of the change of
  slope between neighbouring cells).

Both are evaluated by one gather of the 4x4 (or 2x2) neighbouring nodes and three small matrix
products, with no Python loops over points (for six wheels the cost is numpy call overhead).
The grid is padded by one node of linear extrapolation, so planes are reproduced exactly up to
the edges (Catmull-Rom also reproduces quadratics away from the edge cells).

Outside the grid the height is clamped: a point is moved to the nearest point of the grid
rectangle and takes its height. The surface continues horizontally in the clamped direction(s), so
the gradient component across the edge is zero there (the normal may jump at the edge itself when
the edge slope is not zero). Keep the vehicle inside the grid.

PyBullet (chassis collision only; wheels use ``height_and_normal``): a ``GEOM_HEIGHTFIELD``
tile of the grid's own nodes around the vehicle, moved by :meth:`HeightMapSurface.follow`
(:mod:`skidsteer_env.terrain.pybullet_ground` says why: a whole-course heightfield cost PyBullet
~580 bytes a sample, and removed bodies never gave it back), placed so that world heights equal
the grid heights (Bullet centres a field at the middle of its x/y extent and at the midpoint of
its height range). Tiles stay far below the ~2 million samples beyond which PyBullet silently
corrupts heightfields (tests/test_heightmap.py). Bullet splits each cell into two triangles, so
between nodes the collision surface differs from the interpolant by the grid's second
differences (sub-millimetre for smooth terrain at 0.1-0.5 m spacing). TinyRenderer does not draw
heightfields: :meth:`HeightMapSurface.build_visual` adds a triangle-mesh body for rendering
(decimated by striding to at most ``max_visual_vertices``, PyBullet's limit being ~87k for a
grid), coloured by soil when a soil map is given (PyBullet has no per-vertex colours: one visual
link per soil, each triangle in the link of the dominant soil at its centroid).

Non-finite query points (NaN, inf) never read outside the grid: they are clamped like any point
outside it (NaN to the first node), so a diverged state cannot crash the process; the health
check (:mod:`skidsteer_env.health`) reports it.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import TYPE_CHECKING, Literal

import numpy as np
import pybullet as pb

from skidsteer_env.kernel import kernel
from skidsteer_env.terrain.surface import Surface, broadcast_points

if TYPE_CHECKING:
    from skidsteer_env.terrain.pybullet_ground import GroundTile
    from skidsteer_env.terrain.soilmap import SoilMap

Interpolation = Literal["cubic", "bilinear"]

# Catmull-Rom basis: weights of nodes (-1, 0, 1, 2) are [1, u, u^2, u^3] @ _CR.
_CR = 0.5 * np.array(
    [
        [0.0, 2.0, 0.0, 0.0],
        [-1.0, 0.0, 1.0, 0.0],
        [2.0, -5.0, 4.0, -1.0],
        [-1.0, 3.0, -3.0, 1.0],
    ]
)
# Linear basis: weights of nodes (0, 1) are [1, u] @ _LIN.
_LIN = np.array([[1.0, 0.0], [-1.0, 1.0]])

# Default visual colours (RGBA) by soil name (names as in assets/soils.yaml; "_" and "-" are
# interchangeable); unknown names get a stable colour derived from the name.
SOIL_COLORS: dict[str, tuple[float, float, float, float]] = {
    "asphalt": (0.25, 0.25, 0.27, 1.0),
    "concrete": (0.62, 0.62, 0.6, 1.0),
    "gravel": (0.55, 0.53, 0.5, 1.0),
    "belgian-block": (0.45, 0.43, 0.42, 1.0),
    "dry-sand": (0.88, 0.8, 0.58, 1.0),
    "lete-sand": (0.84, 0.76, 0.55, 1.0),
    "sand": (0.86, 0.78, 0.55, 1.0),
    "sandy-loam": (0.66, 0.55, 0.38, 1.0),
    "loam": (0.5, 0.4, 0.28, 1.0),
    "clay": (0.6, 0.42, 0.28, 1.0),
    "lean-clay": (0.62, 0.46, 0.32, 1.0),
    "heavy-clay": (0.5, 0.34, 0.22, 1.0),
    "snow": (0.95, 0.95, 0.97, 1.0),
    "snow-sweden": (0.92, 0.93, 0.96, 1.0),
    "grass": (0.35, 0.55, 0.3, 1.0),
    "mud": (0.4, 0.3, 0.2, 1.0),
}
_DEFAULT_COLOR = (0.55, 0.55, 0.5, 1.0)
_F64 = np.dtype(np.float64)
# PyBullet caps a mesh built from arrays at 131072 vertices and 524288 indices
# (B3_MAX_NUM_VERTICES / B3_MAX_NUM_INDICES); a grid mesh of V vertices has ~6 V indices.
_PB_MAX_GRID_VERTICES = 87_000


def soil_color(name: str) -> tuple[float, float, float, float]:
    """RGBA colour for a soil name: from ``SOIL_COLORS`` or a stable colour hashed from the name."""
    key = name.strip().lower().replace("_", "-")
    if key in SOIL_COLORS:
        return SOIL_COLORS[key]
    h = sum((i + 1) * ord(c) for i, c in enumerate(name))
    return (0.35 + 0.4 * ((h % 7) / 6), 0.35 + 0.4 * ((h % 5) / 4), 0.3 + 0.3 * ((h % 3) / 2), 1.0)


class HeightMapSurface(Surface):
    """Height map on a regular grid: node (j, i) is at x = x0 + i dx, y = y0 + j dy.

    ``heights`` has shape (ny, nx) (rows along y, columns along x), in metres; nx, ny >= 2.
    """

    def __init__(
        self,
        x0: float,
        y0: float,
        dx: float,
        dy: float,
        heights: np.ndarray,
        interpolation: Interpolation = "cubic",
        name: str = "heightmap",
        lateral_friction: float = 0.6,
        max_visual_vertices: int = 80_000,
    ) -> None:
        z = np.array(heights, dtype=float)
        if z.ndim != 2 or z.shape[0] < 2 or z.shape[1] < 2:
            raise ValueError(
                f"heights must be a 2-D array (ny, nx) with nx, ny >= 2, got {z.shape}"
            )
        if not np.all(np.isfinite(z)):
            raise ValueError("heights contain NaN or inf")
        if not (dx > 0.0 and dy > 0.0 and math.isfinite(dx) and math.isfinite(dy)):
            raise ValueError(f"grid spacing must be positive and finite, got dx={dx}, dy={dy}")
        if interpolation not in ("cubic", "bilinear"):
            raise ValueError(f"interpolation {interpolation!r} not in ('cubic', 'bilinear')")
        self.x0, self.y0, self.dx, self.dy = float(x0), float(y0), float(dx), float(dy)
        self.heights = z
        self.heights.setflags(write=False)
        self.ny, self.nx = z.shape
        self.interpolation: Interpolation = interpolation
        self.name = name
        self.lateral_friction = float(lateral_friction)
        self.max_visual_vertices = max(4, min(int(max_visual_vertices), _PB_MAX_GRID_VERTICES))
        self._tiles: dict[int, GroundTile] = {}  # PyBullet ground tile per client id
        self._prepare()

    # ------------------------------------------------------------------ construction helpers
    @classmethod
    def from_function(
        cls,
        f: Callable[[np.ndarray, np.ndarray], np.ndarray],
        x_range: tuple[float, float],
        y_range: tuple[float, float],
        spacing: float | tuple[float, float],
        **kwargs,
    ) -> HeightMapSurface:
        """Sample ``f(X, Y) -> Z`` (vectorised, metres) on a grid covering the ranges exactly.

        ``spacing`` (m, scalar or (dx, dy)) is the largest allowed spacing; the node count is
        rounded up so that the first and last nodes lie on the range ends.
        """
        sx, sy = (spacing, spacing) if np.isscalar(spacing) else spacing
        xs = _axis(x_range, float(sx), "x")
        ys = _axis(y_range, float(sy), "y")
        xg, yg = np.meshgrid(xs, ys)
        z = np.broadcast_to(np.asarray(f(xg, yg), dtype=float), xg.shape)
        return cls(xs[0], ys[0], xs[1] - xs[0], ys[1] - ys[0], z, **kwargs)

    def with_heights(self, heights: np.ndarray, name: str | None = None) -> HeightMapSurface:
        """A copy on the same grid with new ``heights`` (ny, nx), e.g. ``self.heights + dz``."""
        return HeightMapSurface(
            self.x0,
            self.y0,
            self.dx,
            self.dy,
            heights,
            interpolation=self.interpolation,
            name=self.name if name is None else name,
            lateral_friction=self.lateral_friction,
            max_visual_vertices=self.max_visual_vertices,
        )

    @property
    def x_axis(self) -> np.ndarray:
        """Node x coordinates (nx,), m."""
        return self.x0 + self.dx * np.arange(self.nx)

    @property
    def y_axis(self) -> np.ndarray:
        """Node y coordinates (ny,), m."""
        return self.y0 + self.dy * np.arange(self.ny)

    @property
    def extent(self) -> tuple[float, float, float, float]:
        """(x_min, x_max, y_min, y_max) of the grid, m."""
        return (
            self.x0,
            self.x0 + (self.nx - 1) * self.dx,
            self.y0,
            self.y0 + (self.ny - 1) * self.dy,
        )

    def grid(self) -> tuple[np.ndarray, np.ndarray]:
        """Node coordinates ``(X, Y)``, each (ny, nx), m."""
        return np.meshgrid(self.x_axis, self.y_axis)

    def _prepare(self) -> None:
        """Pad the grid, precompute the gather offsets and the weight table of the stencil."""
        z = self.heights
        if self.interpolation == "cubic":
            basis, lo, hi = _CR, 1, 2
        else:
            basis, lo, hi = _LIN, 0, 1
        # Pad by linear extrapolation (planes stay exact up to the edges). The extra node on the
        # high side lets a point exactly on the last node use "cell nx - 1, t = 0" (same values
        # and slopes as "cell nx - 2, t = 1"), which saves a clamp of the cell index.
        z = _pad_linear(_pad_linear(z, lo, hi, axis=0), lo, hi, axis=1)
        k = basis.shape[0]
        self._k = k
        self._flat = np.ascontiguousarray(z).ravel()
        self._ncols = int(z.shape[1])  # flat index of node (ix, iy) is ix + iy * ncols
        # Weight table: [t^0..t^(k-1) of x, same of y] (2k,) @ table (2k, 4k) gives
        # [w_x (k), -dw_x/dx (k), w_y (k), -dw_y/dy (k)]: node weights of the value and of minus
        # the world slope, so the patch product yields [h, -dh/dx, -dh/dy, .] directly.
        deriv = np.zeros_like(basis)
        deriv[:-1] = basis[1:] * np.arange(1, k)[:, None]
        table = np.zeros((2 * k, 4 * k))
        table[:k, :k] = basis
        table[:k, k : 2 * k] = -deriv / self.dx
        table[k:, 2 * k : 3 * k] = basis
        table[k:, 3 * k :] = -deriv / self.dy
        self._table = table
        self._origin = np.array([self.x0, self.y0])
        self._inv_d = (1.0 / self.dx, 1.0 / self.dy)
        self._upper = (self.nx - 1.0, self.ny - 1.0)

    # ------------------------------------------------------------------ queries
    def height(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """Interpolated height (m), shape of ``x``; clamped to the edge heights outside the grid."""
        shape, r, _ = self._evaluate(x, y)
        return r[:, 0].reshape(shape)

    def height_and_normal(self, x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Height (m, shape of ``x``) and upward unit normal (``x.shape + (3,)``)."""
        simple = (  # the simulator's query: two float vectors (strided views are fine)
            type(x) is np.ndarray and type(y) is np.ndarray and x.ndim == 1
            and x.shape == y.shape and x.dtype == _F64 and y.dtype == _F64
        )  # fmt: skip
        shape = x.shape
        if not simple:
            shape, x, y = broadcast_points(x, y)
        h = np.empty(x.shape[0])
        n = np.empty((x.shape[0], 3))
        height_normal_kernel(
            self._flat, self._ncols, self._k, self._table, self.x0, self.y0,
            self._inv_d[0], self._inv_d[1], self._upper[0], self._upper[1], x, y, h, n,
        )  # fmt: skip
        return (h, n) if simple else (h.reshape(shape), n.reshape(shape + (3,)))

    def fill_height_and_normal(
        self, x: np.ndarray, y: np.ndarray, height: np.ndarray, normal: np.ndarray
    ) -> None:
        kernel_, grid = self.ground_kernel()
        kernel_(*grid, x, y, height, normal)

    def ground_kernel(self) -> tuple[object, tuple]:
        grid = (self._flat, self._ncols, self._k, self._table, self.x0, self.y0,
                self._inv_d[0], self._inv_d[1], self._upper[0], self._upper[1])  # fmt: skip
        return height_normal_kernel, grid

    def gradient(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """Slopes (dh/dx, dh/dy), shape ``x.shape + (2,)`` (dimensionless)."""
        shape, r, inside = self._evaluate(x, y)
        return (-r[:, 1:3] * inside).reshape(shape + (2,))

    def _evaluate(
        self, x: np.ndarray, y: np.ndarray
    ) -> tuple[tuple[int, ...], np.ndarray, np.ndarray]:
        """Query shape, r (N, 4) = [h, -dh/dx, -dh/dy, unused] of the (clamped) patch, and the
        mask (N, 2) of points not clamped in x, y (numba kernel, a loop over the points)."""
        shape, x, y = broadcast_points(x, y)
        r = np.empty((x.shape[0], 4))
        inside = np.empty((x.shape[0], 2), dtype=np.bool_)
        _patch_kernel(
            self._flat, self._ncols, self._k, self._table, self.x0, self.y0,
            self._inv_d[0], self._inv_d[1], self._upper[0], self._upper[1], x, y, r, inside,
        )  # fmt: skip
        return shape, r, inside

    # ------------------------------------------------------------------ PyBullet
    def build_pybullet(self, client: int) -> int:
        """Create the static ground body in ``client``: a heightfield tile of the grid (the
        nodes within ``TILE_HALF_M`` of a centre, see :mod:`.pybullet_ground`) that
        :meth:`follow` keeps under the vehicle; its body id. No visual: see :meth:`build_visual`.
        """
        from skidsteer_env.terrain.pybullet_ground import GroundTile

        tile = GroundTile(self, client)
        self._tiles[client] = tile
        return tile.body

    def follow(self, client: int, x: float, y: float, recentre: bool = False) -> None:
        """Keep the ground tile of ``client`` under a vehicle at (x, y) m (``recentre``: centre
        it there exactly, as after a reset); nothing if this surface has no body there."""
        tile = self._tiles.get(client)
        if tile is not None:
            tile.follow(x, y, recentre)

    def ground_tile(self, client: int) -> GroundTile | None:
        """The ground tile of ``client`` (:meth:`build_pybullet`), or None."""
        return self._tiles.get(client)

    def build_visual(
        self,
        client: int,
        soil_map: SoilMap | None = None,
        soil_colors: dict[str, Sequence[float]] | None = None,
        color: Sequence[float] = _DEFAULT_COLOR,
    ) -> int:
        """Create a visual-only body (a triangle mesh of the whole grid, decimated, for
        TinyRenderer and the GUI, which draw no heightfields) in ``client``; its body id.

        With ``soil_map``, each triangle is coloured by the dominant soil at its centroid
        (colours from ``soil_colors``, then ``SOIL_COLORS``); otherwise uniformly ``color``.
        PyBullet keeps a mesh visual's memory until its world is destroyed (and the vertex lists
        for the process's life): build one only to render.
        """
        verts, tris = self._visual_mesh()
        normals = self.height_and_normal(verts[:, 0], verts[:, 1])[1]
        x_min, x_max, y_min, y_max = self.extent
        base = np.array([0.5 * (x_min + x_max), 0.5 * (y_min + y_max), 0.0])
        local = verts - base
        groups = self._triangle_groups(verts, tris, soil_map, soil_colors, color)
        vis = [self._mesh_visual(client, local, normals, tris[sel], rgba) for sel, rgba in groups]
        n = len(vis) - 1
        zero, ident = [0.0, 0.0, 0.0], [0.0, 0.0, 0.0, 1.0]
        return pb.createMultiBody(
            baseMass=0.0, baseCollisionShapeIndex=-1, baseVisualShapeIndex=vis[0],
            basePosition=base.tolist(), baseOrientation=ident, linkMasses=[0.0] * n,
            linkCollisionShapeIndices=[-1] * n, linkVisualShapeIndices=vis[1:],
            linkPositions=[zero] * n, linkOrientations=[ident] * n,
            linkInertialFramePositions=[zero] * n, linkInertialFrameOrientations=[ident] * n,
            linkParentIndices=[0] * n, linkJointTypes=[pb.JOINT_FIXED] * n,
            linkJointAxis=[[0.0, 0.0, 1.0]] * n, physicsClientId=client,
        )  # fmt: skip

    def _visual_mesh(self) -> tuple[np.ndarray, np.ndarray]:
        """Decimated vertices (V, 3) in world frame and triangles (T, 3) of the visual mesh."""
        step = max(1, math.ceil(math.sqrt(self.nx * self.ny / self.max_visual_vertices)))
        ii = _strided(self.nx, step)
        jj = _strided(self.ny, step)
        while ii.size * jj.size > self.max_visual_vertices:  # the kept last row/column
            step += 1
            ii, jj = _strided(self.nx, step), _strided(self.ny, step)
        xg, yg = np.meshgrid(self.x0 + self.dx * ii, self.y0 + self.dy * jj)
        zg = self.heights[np.ix_(jj, ii)]
        verts = np.stack([xg.ravel(), yg.ravel(), zg.ravel()], axis=1)
        mx = ii.size
        a = (np.arange(jj.size - 1)[:, None] * mx + np.arange(mx - 1)[None, :]).ravel()
        b, c, d = a + 1, a + mx, a + mx + 1
        tris = np.concatenate([np.stack([a, b, d], 1), np.stack([a, d, c], 1)])  # CCW from +z
        return verts, tris

    @staticmethod
    def _triangle_groups(
        verts: np.ndarray,
        tris: np.ndarray,
        soil_map: SoilMap | None,
        soil_colors: dict[str, Sequence[float]] | None,
        color: Sequence[float],
    ) -> list[tuple[np.ndarray, Sequence[float]]]:
        """Triangles grouped by colour: list of (boolean selector (T,), RGBA)."""
        everything = np.ones(len(tris), dtype=bool)
        if soil_map is None or len(soil_map.soil_names) <= 1:
            if soil_map is not None:
                color = _color_for(soil_map.soil_names[0], soil_colors)
            return [(everything, color)]
        centroid = verts[tris].mean(axis=1)
        dom = soil_map.dominant(centroid[:, 0], centroid[:, 1])
        groups = [
            (dom == k, _color_for(name, soil_colors)) for k, name in enumerate(soil_map.soil_names)
        ]
        groups = [g for g in groups if g[0].any()]
        return groups or [(everything, color)]

    @staticmethod
    def _mesh_visual(
        client: int, local: np.ndarray, normals: np.ndarray, tris: np.ndarray, rgba: Sequence[float]
    ) -> int:
        """One mesh visual shape from the triangles ``tris`` over the vertices ``local``."""
        used, inverse = np.unique(tris.ravel(), return_inverse=True)
        vid = pb.createVisualShape(
            pb.GEOM_MESH,
            vertices=local[used].tolist(),
            indices=inverse.astype(int).tolist(),
            normals=normals[used].tolist(),
            rgbaColor=list(rgba),
            specularColor=[0.05, 0.05, 0.05],
            physicsClientId=client,
        )
        if vid < 0:
            raise RuntimeError(f"PyBullet could not create the terrain mesh visual ({len(used)} v)")
        return vid


def _color_for(name: str, soil_colors: dict[str, Sequence[float]] | None) -> Sequence[float]:
    if soil_colors and name in soil_colors:
        return soil_colors[name]
    return soil_color(name)


def _pad_linear(z: np.ndarray, lo: int, hi: int, axis: int) -> np.ndarray:
    """Extend ``z`` by ``lo``/``hi`` nodes along ``axis``, extrapolating the end slopes."""
    z = np.moveaxis(z, axis, 0)
    first, last = z[1] - z[0], z[-1] - z[-2]
    before = [z[0] - (lo - j) * first for j in range(lo)]
    after = [z[-1] + (j + 1) * last for j in range(hi)]
    return np.moveaxis(np.stack(before + list(z) + after), 0, axis)


def _axis(rng: tuple[float, float], spacing: float, label: str) -> np.ndarray:
    """Node coordinates covering ``rng`` exactly with spacing <= ``spacing``."""
    lo, hi = float(rng[0]), float(rng[1])
    if not (hi > lo) or not (spacing > 0.0):
        raise ValueError(f"{label}_range must be increasing and spacing positive: {rng}, {spacing}")
    n = max(2, math.ceil((hi - lo) / spacing - 1e-9) + 1)
    return np.linspace(lo, hi, n)


def _strided(n: int, step: int) -> np.ndarray:
    """Indices 0, step, 2 step, ... always including the last index n - 1."""
    idx = np.arange(0, n, step)
    if idx[-1] != n - 1:
        idx = np.append(idx, n - 1)
    return idx


@kernel
def _patch_kernel(flat, ncols, k, table, x0, y0, inv_dx, inv_dy, ux, uy, x, y, r, inside):
    """Per point: clamp to the grid, gather the k x k stencil of the padded grid ``flat``
    (row-major, ``ncols`` columns), weight it with the basis ``table`` (2k, 4k), and write
    r = [h, -dh/dx, -dh/dy, 0] and ``inside`` (not clamped in x, y)."""
    powers = np.empty(2 * k)
    w = np.empty(4 * k)
    for n in range(x.shape[0]):
        sx = (x[n] - x0) * inv_dx
        sy = (y[n] - y0) * inv_dy
        # written so that NaN lands on node 0 (every comparison with NaN is false) and +-inf on
        # the edges: no index outside the grid, whatever the input
        cx = sx if sx > 0.0 else 0.0
        cx = cx if cx < ux else ux
        cy = sy if sy > 0.0 else 0.0
        cy = cy if cy < uy else uy
        inside[n, 0] = sx == cx
        inside[n, 1] = sy == cy
        ix = int(math.floor(cx))
        iy = int(math.floor(cy))
        tx, ty = cx - ix, cy - iy
        px = py = 1.0
        for j in range(k):
            powers[j] = px
            powers[k + j] = py
            px *= tx
            py *= ty
        for m in range(4 * k):
            acc = 0.0
            for j in range(2 * k):
                acc += powers[j] * table[j, m]
            w[m] = acc
        base = ix + iy * ncols
        h = hx = hy = 0.0
        for row in range(k):
            wy0, wy1 = w[2 * k + row], w[3 * k + row]
            for col in range(k):
                z = flat[base + row * ncols + col]
                h += wy0 * z * w[col]
                hx += wy0 * z * w[k + col]
                hy += wy1 * z * w[col]
        r[n, 0], r[n, 1], r[n, 2], r[n, 3] = h, hx, hy, 0.0


@kernel
def _normals_kernel(r, inside, h, n):
    """Height and unit normal from patch results r = [h, -dh/dx, -dh/dy, .]; outside the grid
    the clamped surface is flat across the edge."""
    for i in range(r.shape[0]):
        gx = r[i, 1] if inside[i, 0] else 0.0
        gy = r[i, 2] if inside[i, 1] else 0.0
        norm = math.sqrt(gx * gx + gy * gy + 1.0)
        h[i] = r[i, 0]
        n[i, 0], n[i, 1], n[i, 2] = gx / norm, gy / norm, 1.0 / norm


@kernel
def height_normal_kernel(flat, ncols, k, table, x0, y0, inv_dx, inv_dy, ux, uy, x, y, h, n):
    """:func:`_patch_kernel` then :func:`_normals_kernel` in one call (the simulator's query)."""
    r = np.empty((x.shape[0], 4))
    inside = np.empty((x.shape[0], 2), dtype=np.bool_)
    _patch_kernel(flat, ncols, k, table, x0, y0, inv_dx, inv_dy, ux, uy, x, y, r, inside)
    _normals_kernel(r, inside, h, n)
