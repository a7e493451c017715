"""A terrain: surface geometry plus the soil map over it, queried together under the wheels."""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from skidsteer_env.terrain.heightmap import HeightMapSurface
from skidsteer_env.terrain.soilmap import SoilMap, UniformSoilMap
from skidsteer_env.terrain.surface import Surface

if TYPE_CHECKING:
    from skidsteer_env.terrain.pybullet_ground import GroundTile


@dataclass
class Terrain:
    """``surface`` (height, normal, PyBullet body) and ``soil_map`` (soil blending weights)."""

    surface: Surface
    soil_map: SoilMap

    @classmethod
    def uniform(cls, surface: Surface, soil: str) -> Terrain:
        """The surface covered by one soil."""
        return cls(surface, UniformSoilMap(soil))

    @property
    def soil_names(self) -> tuple[str, ...]:
        """Soil names in the column order of the weights from ``query``."""
        return self.soil_map.soil_names

    def query(self, x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Height (m, shape of x), unit normal (x.shape + (3,)) and soil weights
        (x.shape + (n_soils,)) at the points, e.g. the six wheel contact points."""
        h, n = self.surface.height_and_normal(x, y)
        return h, n, self.soil_map.soil_weights(x, y)

    def build_pybullet(self, client: int) -> int:
        """Create the ground's collision body in ``client`` (for a height map a tile that
        :meth:`follow` keeps under the vehicle); body id."""
        return self.surface.build_pybullet(client)

    def follow(self, client: int, x: float, y: float, recentre: bool = False) -> None:
        """Keep the ground body of ``client`` under a vehicle at (x, y) m; ``recentre`` after a
        reset (the world is then the same whatever came before). Cheap when nothing moves."""
        self.surface.follow(client, x, y, recentre)

    def ground_tile(self, client: int) -> GroundTile | None:
        """The tile :meth:`follow` moves in ``client``, or None (a whole-surface body)."""
        return self.surface.ground_tile(client)

    def build_visual(self, client: int) -> int | None:
        """A visual-only body for rendering (height maps: a mesh coloured by soil), or None when
        the collision body is drawn already. Only for rendering: PyBullet never frees it."""
        if isinstance(self.surface, HeightMapSurface):
            return self.surface.build_visual(client, soil_map=self.soil_map)
        return self.surface.build_visual(client)
