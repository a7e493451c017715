"""What the tires stand on, per wheel: the soil mix under each wheel turned into model inputs.

From a :class:`~skidsteer_env.terrain.composite.Terrain` (surface + soil map) and the soil
library: each wheel's soil weights give its share of deformable soil (forces from the tabulated
Wong/Shibly model, :mod:`skidsteer_env.terrain.soil_table`), and for the hard share the
friction scale and rolling resistance of the hard soils (on-road force-slip curves). Blending
by the soil map's smooth weights makes the hard/soft transition under one wheel continuous.
The tire's own rolling-resistance coefficient is the one on the reference surface (asphalt);
other hard soils scale it by their coefficient relative to asphalt's.
"""

from __future__ import annotations

import functools

import numpy as np

from skidsteer_env.config.vehicle import TireConfig
from skidsteer_env.kernel import kernel
from skidsteer_env.terrain.composite import Terrain
from skidsteer_env.terrain.soil_table import SoilTable, SoilTableSet
from skidsteer_env.terrain.soilmap import UniformSoilMap
from skidsteer_env.terrain.soils import get_soil
from skidsteer_env.terrain.surface import PlaneSurface, Surface

REFERENCE_SOIL = "asphalt"
ALIASES = {"sand": "dry-sand", "loam": "sandy-loam", "hard": "asphalt", "road": "asphalt"}
MAX_TABLE_LOAD_N = 60000.0
# Soil weights are re-evaluated every substep while a wheel straddles two soils, otherwise once
# a wheel has moved this far (a wheel entering a 0.5 m blend zone moves its weights by < 3%),
# or as far as the soil map says the weights cannot change (its ``clearance``).
REFRESH_DISTANCE_M = 0.05
# GroundModel.gate[0], what update() will do (the compiled read tests it before calling in):
KEEP, SKIP_WITHIN, EVALUATE = 0.0, 1.0, 2.0  # nothing; nothing within gate[1] m; evaluate


def soil_name(name: str) -> str:
    """Library name for a terrain/soil name or alias (``sand`` -> ``dry-sand``)."""
    key = name.strip().lower().replace("_", "-")
    return ALIASES.get(key, key)


def as_terrain(terrain: Terrain | Surface | str | None) -> Terrain:
    """A Terrain from a Terrain, a bare surface (asphalt) or a soil name (flat plane of it)."""
    if terrain is None:
        return Terrain.uniform(PlaneSurface(), REFERENCE_SOIL)
    if isinstance(terrain, Terrain):
        return terrain
    if isinstance(terrain, Surface):
        return Terrain.uniform(terrain, REFERENCE_SOIL)
    name = soil_name(terrain)
    get_soil(name)  # unknown soils fail here, with the list of known ones
    return Terrain.uniform(PlaneSurface(), name)


@functools.lru_cache(maxsize=64)
def _soil_table(
    name: str, wheel: tuple[float, float, float, float], strength: float = 1.0
) -> SoilTable:
    """The tabulated forces of a library soil for a wheel (radius, width, ground pressure,
    tire stiffness), built once per process (~0.1 s each); ``strength`` scales the soil's
    cohesion and Bekker moduli (c, k_c, k_phi: wetter or looser, stronger or more compact
    ground of the same kind), its friction angle and shear modulus kept."""
    radius, width, pressure, stiffness = wheel
    soil = get_soil(name)
    if strength != 1.0:
        soil = soil.model_copy(
            update={key: getattr(soil, key) * strength for key in ("c", "k_c", "k_phi")}
        )
    return SoilTable.build(
        soil,
        radius_m=radius,
        width_m=width,
        ground_pressure_pa=pressure,
        rigid=False,
        tire_stiffness_n_m=stiffness,
        max_load_n=MAX_TABLE_LOAD_N,
    )


class GroundModel:
    """Per-wheel soil inputs of the tire kernel, refreshed as the wheels move."""

    def __init__(
        self, terrain: Terrain, tire: TireConfig, n: int = 6, soil_strength: float = 1.0
    ) -> None:
        if not 0.1 <= soil_strength <= 10.0:
            raise ValueError(f"soil_strength must be in [0.1, 10], got {soil_strength}")
        self.terrain = terrain
        self.soil_strength = float(soil_strength)
        soils = [get_soil(soil_name(s)) for s in terrain.soil_names]
        reference = get_soil(REFERENCE_SOIL).rolling_resistance
        self.deformable = np.array([s.deformable for s in soils])
        self.friction_k0 = np.array([s.friction for s in soils])
        self.friction_k = self.friction_k0.copy()
        self.rolling_k = tire.rolling_resistance * np.array(
            [(s.rolling_resistance or 0.0) / reference for s in soils]
        )
        soft = [s for s in soils if s.deformable]
        self.table_of = np.cumsum(self.deformable) - 1  # soil column -> table index
        self.tables = None
        if soft:
            wheel = (
                tire.radius,
                tire.width,
                tire.inflation_pressure + tire.carcass_pressure,
                tire.radial_stiffness,
            )
            names = [soil_name(n) for n in terrain.soil_names]
            soft_names = [n for n, s in zip(names, soils, strict=True) if s.deformable]
            self.tables = SoilTableSet(
                [_soil_table(n, wheel, self.soil_strength) for n in soft_names]
            )
        self.uniform = isinstance(terrain.soil_map, UniformSoilMap)
        self.soft = np.zeros(n)
        self.soil_index = np.zeros(n, dtype=np.int64)
        self.friction = np.ones(n)
        self.rolling = np.full(n, tire.rolling_resistance)
        self._at: np.ndarray | None = None
        self._pure = True  # every wheel on a single soil at the last evaluation
        self._clearance = 0.0  # how far the wheels may move before the weights can change
        # update()'s test in numbers: (KEEP, SKIP_WITHIN or EVALUATE, the distance), and the
        # wheel positions (n, 2) it measures from (_at, kept an array when _at is None)
        self.gate = np.array([EVALUATE, 0.0])
        self.at = np.zeros((n, 2))

    def scale_friction(self, scale: float) -> None:
        """Hard-ground friction of every soil ``scale`` times the library value (re-evaluated
        at the next update)."""
        self.friction_k = self.friction_k0 * float(scale)
        self._at = None
        self.gate[0] = EVALUATE

    def attach(self, record: np.ndarray) -> None:
        """Keep the per-wheel inputs in the fields of the substep's ground record (the
        :data:`~skidsteer_env.elements.state.GROUND` array) from now on."""
        for name in ("soft", "soil_index", "friction", "rolling"):
            field = record[name]
            field[:] = getattr(self, name)
            setattr(self, name, field)

    def update(self, x: np.ndarray, y: np.ndarray) -> bool:
        """Refresh the per-wheel inputs (in place) at wheel positions (x, y); True if they
        were re-evaluated."""
        if self.uniform and self._at is not None:
            return False
        reach = max(REFRESH_DISTANCE_M, self._clearance)
        if self._at is not None and self._pure and _max_move(x, y, self._at) < reach:
            return False
        self.at[:, 0] = x  # (in place: the compiled read holds the array)
        self.at[:, 1] = y
        self._at = self.at
        soil_map = self.terrain.soil_map
        w = soil_map.soil_weights(x, y)  # (n, soils)
        self._pure = bool(np.all(np.max(w, axis=1) > 1.0 - 1e-9))
        self._clearance = soil_map.clearance(x, y) if self._pure else 0.0
        self.gate[0] = KEEP if self.uniform else SKIP_WITHIN if self._pure else EVALUATE
        self.gate[1] = max(REFRESH_DISTANCE_M, self._clearance)
        soft_w = w * self.deformable
        hard_w = w - soft_w
        self.soft[:] = soft_w.sum(axis=1)
        hard = np.maximum(1.0 - self.soft, 1e-12)
        has_hard = hard_w.sum(axis=1) > 1e-12
        self.friction[:] = np.where(has_hard, hard_w @ self.friction_k / hard, 1.0)
        self.rolling[:] = np.where(has_hard, hard_w @ self.rolling_k / hard, 0.0)
        if self.tables is not None:
            dominant = np.argmax(soft_w, axis=1)
            self.soil_index[:] = np.maximum(self.table_of[dominant], 0)
        return True


@kernel
def _max_move(x: np.ndarray, y: np.ndarray, at: np.ndarray) -> float:
    """Largest coordinate change of any point (x[i], y[i]) from ``at[i]`` (m)."""
    moved = 0.0
    for i in range(x.shape[0]):
        moved = max(moved, abs(x[i] - at[i, 0]), abs(y[i] - at[i, 1]))
    return moved
