"""Tabulated wheel-soil forces for the physics loop: the terramechanics model on a grid.

Why: :func:`~skidsteer_env.terrain.terramechanics.wheel_soil_forces` (Bekker pressure-sinkage,
Wong-Reece stress distributions in Shibly's closed form, Janosi-Hanamoto shear, Bekker
bulldozing, Wong's flattened pneumatic tire) costs about 500 us per call for six wheels, while
the vehicle simulator needs soft-soil forces for six wheels every 4 ms substep within ~20 us.
The model is therefore evaluated once per (soil, wheel) at simulator start, on a full grid and
in one vectorised call, and interpolated every substep by numba kernels that loop over the
wheels and write into preallocated arrays (no allocation per call).

What is tabulated (:class:`SoilTable`), for one soil and one wheel (radius, width, ground
pressure ``p_i + p_c``, rigid or pneumatic, vertical tire stiffness):

* **Forces** on a grid of normal load ``W`` (0 .. ``max_load_n``, exponential spacing: about
  8% apart at high load, denser at low load, :func:`load_axis`), longitudinal slip ``i`` in
  [-1, 1] (``i = sign(u) u^2``, dense near 0; 0 and +-1 are nodes) and slip angle ``beta`` in
  [0, pi/2] (quadratic, dense near 0). Outputs per node, in the model's conventions (module
  docstring of ``terramechanics``): ``thrust_n`` (shear thrust, + forward when driven),
  ``resistance_n`` (compaction + bulldozing, >= 0, opposing travel; ``drawbar_pull = thrust -
  resistance``), ``lateral_n`` (along +y, opposing the sliding: negative for beta > 0),
  ``torque_nm`` (moment of the soil shear about the axle, + when it resists forward rolling:
  the steady-state axle torque), ``sinkage_m`` (with slip sinkage). Negative slip angles use
  the model's symmetry: lateral force odd in beta, the longitudinal quantities and sinkage
  even.
* **Vertical contact** (:func:`~skidsteer_env.terrain.terramechanics.solve_vertical`, tire and
  soil springs in series, static zero-slip sinkage): penetration ``delta`` of the undeformed
  tire circle below the undisturbed soil surface (0 .. a maximum reaching ``max_load_n``) ->
  normal load, sinkage, tire deflection. The nodes (a per-soil penetration axis) are picked from
  a fine evaluation so that they sit on the curve's kinks (switch from the rigid to the
  flattened tire, sinkage cap); the load is checked to increase monotonically.

Interpolation (kernels :func:`soil_forces_kernel`, :func:`vertical_kernel`):

* Forces: trilinear in ``(W, i, |beta|)``, the sign of beta applied to ``lateral_n``. Slip is
  clipped to [-1, 1] and ``|beta|`` to pi/2. Loads above the table: forces and torque scale
  linearly with load from the last load node (the model's forces are nearly proportional to
  load at fixed slip), sinkage continues with the slope of the last load interval. Load <= 0:
  all zeros.
* Vertical: linear in penetration; beyond the table extrapolated with the last slope (there the
  tire deflection takes almost all of it); penetration <= 0: zeros.

Several soils in one simulation: :class:`SoilTableSet` stacks tables built on identical axes into
one array ``forces_table`` of shape ``(soil, W, i, beta, 5)`` (the five outputs packed last, so
that the 8 interpolation corners of a wheel touch few cache lines; column order
:data:`FORCE_COLUMNS`) and ``vertical_table`` ``(soil, P, 3)`` over ``penetration_m``
``(soil, P)``; each wheel picks its soil with ``soil_index``.

Accuracy (default grid 40 x 61 x 19 = 46,360 nodes, 1.9 MB per soil; wheel r = 0.5 m,
b = 0.35 m; against direct ``wheel_soil_forces`` calls at 20,000 random points with load 2-40 kN,
slip -0.9..0.9, |beta| < 1.3, error / load): the 99th percentile is below 1% of the load for
every library soil (rigid, 150 and 280 kPa) but Swedish snow (1.3%), the worst points 1-3% of
load, up to 5.5% (torque
/ r) for a rigid wheel braked in dry sand at ~40 kN, next to the sinkage cap, and 11% for
Swedish snow, which reaches the cap already at low load. Those worst points sit at the model's
own kinks (the cap ``THETA_MAX``; the rigid/flattened-tire blend of the pneumatic tire), which
a tensor grid smooths over. Sinkage is within 4% relative (7% for the mm-scale sinkage of a
pneumatic tire on heavy clay). The vertical table is within 0.1% of ``solve_vertical`` above
2 kN (0.5% in snow). Numbers for the test soils in ``tests/test_soil_table.py``.
Hard-ground soils tabulate zero forces and the tire spring alone (``load = k_t delta``).

Cost: building a table takes ~0.1 s; both kernels together ~4 us per call for six wheels
(including the Python call; ~45 ns per wheel inside the force kernel).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from skidsteer_env.config.soil import SoilConfig
from skidsteer_env.kernel import kernel
from skidsteer_env.lookup import cell, interval
from skidsteer_env.terrain.soils import SoilArrays
from skidsteer_env.terrain.terramechanics import (
    solve_vertical,
    static_sinkage,
    wheel_soil_forces,
)

FORCE_COLUMNS = ("thrust_n", "resistance_n", "lateral_n", "torque_nm", "sinkage_m")
"""Column order of the kernel output ``(N, 5)`` and of ``SoilTableSet.forces_table``."""
THRUST, RESISTANCE, LATERAL, TORQUE, SINKAGE = range(5)
VERTICAL_COLUMNS = ("load_n", "sinkage_m", "tire_deflection_m")
"""Column order of the vertical kernel output ``(N, 3)`` and of ``vertical_table``."""
LOAD, VERTICAL_SINKAGE, DEFLECTION = range(3)

LOAD_NODES = 40
"""Default number of load nodes over 0 .. max_load (exponential spacing, :func:`load_axis`)."""
LOAD_STRETCH = 3.0
"""Load-axis stretch ``a``: relative node spacing ~ a/(LOAD_NODES - 1) = 8% at high load."""
SLIP_NODES = 61
"""Default number of slip nodes over [-1, 1] (odd, so that slip 0 is a node)."""
ANGLE_NODES = 19
"""Default number of slip-angle nodes over [0, pi/2]."""
PENETRATION_NODES = 129
"""Default number of penetration nodes of the vertical table."""
FINE_NODES = 8193
"""Fine penetration grid from which the vertical table's nodes are picked."""
VERTICAL_FLOOR = 0.02
"""Vertical-table node choice: load errors count relative to ``max(load, this * max_load)``."""
MONOTONE_TOLERANCE = 1e-9
"""Largest decrease of the vertical load along penetration accepted as round-off, times
``max_load``; the table is then made non-decreasing."""
GRADING = 2.0
"""Exponent of the node spacing ``x = x_max u^GRADING`` (u uniform) of the slip, slip-angle and
penetration axes."""
_HALF_PI = 0.5 * np.pi


def graded_axis(count: int, x_max: float, exponent: float = GRADING) -> np.ndarray:
    """``count`` nodes ``x_max u^exponent``, u uniform in [0, 1] (dense near 0), shape (count,)."""
    if count < 2:
        raise ValueError("an axis needs at least 2 nodes")
    u = np.linspace(0.0, 1.0, count)
    axis = x_max * u**exponent
    axis[-1] = x_max
    return axis


def load_axis(count: int, max_load_n: float, stretch: float = LOAD_STRETCH) -> np.ndarray:
    """``count`` load nodes ``max_load (exp(a u) - 1)/(exp(a) - 1)``, ``a = stretch``, u uniform
    in [0, 1], shape (count,) in N: near-constant relative spacing (~a/(count-1)) at high load,
    a first node of ~``max_load a/((exp(a) - 1)(count - 1))`` (250 N with the defaults)."""
    if count < 2:
        raise ValueError("an axis needs at least 2 nodes")
    u = np.linspace(0.0, 1.0, count)
    axis = max_load_n * np.expm1(stretch * u) / np.expm1(stretch)
    axis[-1] = max_load_n
    return axis


def symmetric_slip_axis(count: int, exponent: float = GRADING) -> np.ndarray:
    """Symmetric slip nodes ``sign(u) |u|^exponent`` over [-1, 1], ``count`` odd, (count,)."""
    if count < 3 or count % 2 == 0:
        raise ValueError("the slip axis needs an odd number (>= 3) of nodes")
    half = graded_axis((count + 1) // 2, 1.0, exponent)
    return np.concatenate([-half[:0:-1], half])


def _frozen(a: np.ndarray) -> np.ndarray:
    out = np.ascontiguousarray(a, dtype=np.float64).copy()
    out.setflags(write=False)
    return out


@dataclass(frozen=True, eq=False)
class SoilTable:
    """The terramechanics model tabulated for one soil and one wheel (SI units, radians).

    Axes: ``load_axis_n`` (W,), ``slip_axis`` (I,), ``slip_angle_axis_rad`` (B,) with
    ``slip_angle >= 0``. Force outputs, each (W, I, B): ``thrust_n``, ``resistance_n``,
    ``lateral_n``, ``torque_nm``, ``sinkage_m`` (conventions in the module docstring).
    Vertical table, each (P,): ``penetration_m`` (0 .. a maximum where the load reaches
    ``max_load_n``), ``vertical_load_n``, ``vertical_sinkage_m``, ``tire_deflection_m``.
    All arrays are contiguous, read-only float64. Build with :meth:`build`.
    """

    load_axis_n: np.ndarray
    slip_axis: np.ndarray
    slip_angle_axis_rad: np.ndarray
    thrust_n: np.ndarray
    resistance_n: np.ndarray
    lateral_n: np.ndarray
    torque_nm: np.ndarray
    sinkage_m: np.ndarray
    penetration_m: np.ndarray
    vertical_load_n: np.ndarray
    vertical_sinkage_m: np.ndarray
    tire_deflection_m: np.ndarray
    radius_m: float
    width_m: float
    ground_pressure_pa: float
    rigid: bool
    tire_stiffness_n_m: float
    deformable: bool
    name: str = ""

    @property
    def max_load_n(self) -> float:
        """Largest tabulated load (N)."""
        return float(self.load_axis_n[-1])

    @property
    def shape(self) -> tuple[int, int, int]:
        """``(W, I, B)``: node counts of the force table."""
        return self.thrust_n.shape

    @classmethod
    def build(
        cls,
        soil: SoilConfig,
        radius_m: float,
        width_m: float,
        ground_pressure_pa: float,
        rigid: bool,
        tire_stiffness_n_m: float,
        max_load_n: float = 60000.0,
        load_nodes: int = LOAD_NODES,
        slip_nodes: int = SLIP_NODES,
        angle_nodes: int = ANGLE_NODES,
        penetration_nodes: int = PENETRATION_NODES,
        name: str = "",
    ) -> SoilTable:
        """Evaluate the model on the full grid (one vectorised call for the forces, one for the
        vertical table; ~0.1 s in all with the default 40 x 61 x 19 grid).

        ``radius_m``, ``width_m`` undeformed tire size (m); ``ground_pressure_pa`` inflation
        plus carcass pressure (Pa, unused when ``rigid``); ``rigid`` rigid-wheel behaviour;
        ``tire_stiffness_n_m`` vertical tire stiffness (N/m, vertical table only);
        ``max_load_n`` top of the load axis (N). Tables built with the same ``max_load_n`` and
        node counts share their axes and can be stacked in a :class:`SoilTableSet`.
        """
        if max_load_n <= 0.0 or tire_stiffness_n_m <= 0.0:
            raise ValueError("max_load_n and tire_stiffness_n_m must be > 0")
        loads = load_axis(load_nodes, float(max_load_n))
        slips = symmetric_slip_axis(slip_nodes)
        angles = graded_axis(angle_nodes, _HALF_PI)
        w, i, b = np.meshgrid(loads, slips, angles, indexing="ij")
        one = SoilArrays.uniform(soil, 1)
        grid_soil = one.take(np.zeros(w.size, dtype=np.intp))
        f = wheel_soil_forces(
            grid_soil, w.ravel(), i.ravel(), b.ravel(), radius_m, width_m, ground_pressure_pa, rigid
        )
        shape = w.shape

        def grid(a: np.ndarray) -> np.ndarray:
            return _frozen(np.reshape(a, shape))

        pen, v_load, v_sink, v_defl = _vertical_table(
            one,
            max_load_n,
            tire_stiffness_n_m,
            radius_m,
            width_m,
            ground_pressure_pa,
            rigid,
            penetration_nodes,
        )
        return cls(
            load_axis_n=_frozen(loads),
            slip_axis=_frozen(slips),
            slip_angle_axis_rad=_frozen(angles),
            thrust_n=grid(f.thrust_n),
            resistance_n=grid(f.compaction_n + f.bulldozing_n),
            lateral_n=grid(f.lateral_n),
            torque_nm=grid(f.torque_nm),
            sinkage_m=grid(f.sinkage_m),
            penetration_m=_frozen(pen),
            vertical_load_n=_frozen(v_load),
            vertical_sinkage_m=_frozen(v_sink),
            tire_deflection_m=_frozen(v_defl),
            radius_m=float(radius_m),
            width_m=float(width_m),
            ground_pressure_pa=float(ground_pressure_pa),
            rigid=bool(rigid),
            tire_stiffness_n_m=float(tire_stiffness_n_m),
            deformable=bool(soil.deformable),
            name=name,
        )


def _vertical_table(
    one: SoilArrays, max_load, k_t, radius, width, p_g, rigid, count
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Penetration axis (P,) reaching ``max_load`` and ``solve_vertical`` on it (each (P,)).

    The top penetration is ``max_load/k_t + static sinkage(max_load)``, the penetration at which
    ``solve_vertical`` balances ``max_load``; it is raised (a few tries) until the load there is
    at least ``max_load``. ``solve_vertical`` is evaluated on a fine grid (:data:`FINE_NODES`)
    and ``count`` of its points are kept: a graded start (a quarter of them) and then, one at a
    time, the fine point worst represented by linear interpolation (error relative to
    ``max(load, VERTICAL_FLOOR max_load)``). This puts nodes at the kinks of the curve (the
    rigid-to-flattened-tire switch, the sinkage cap, where the soil stops yielding and the tire
    spring takes over). Raises ``ValueError`` if the load is not increasing along the axis.
    """
    z_max = float(static_sinkage(one, max_load, radius, width, p_g, rigid)[0])
    top = (max_load / k_t + z_max) * (1.0 + 1e-6)
    for _ in range(20):
        load_top = float(solve_vertical(np.array([top]), k_t, one, radius, width, p_g, rigid)[0][0])
        if load_top >= max_load:
            break
        top += 1.5 * (max_load - load_top) / k_t + 1e-6
    else:  # pragma: no cover - solve_vertical always ends on the tire spring
        raise ValueError("the vertical table does not reach max_load")
    fine_pen = graded_axis(max(FINE_NODES, 4 * count), top)
    fine_soil = one.take(np.zeros(fine_pen.shape[0], dtype=np.intp))
    fine = solve_vertical(fine_pen, k_t, fine_soil, radius, width, p_g, rigid)
    if not np.all(np.diff(fine[0]) >= -MONOTONE_TOLERANCE * max_load):
        raise ValueError("vertical load is not increasing with penetration")
    # Remove round-off wiggles (1e-11 N at sub-micron penetrations in soft snow).
    fine_load = np.maximum.accumulate(fine[0])
    start = max(count // 4, 2)
    keep = np.unique(np.round(np.linspace(0.0, 1.0, start) ** 0.5 * (fine_pen.size - 1)))
    keep = keep.astype(np.intp)
    scale = 1.0 / np.maximum(fine_load, VERTICAL_FLOOR * max_load)
    chosen = np.zeros(fine_pen.size, dtype=bool)
    chosen[keep] = True
    while np.count_nonzero(chosen) < count:
        nodes = np.flatnonzero(chosen)
        err = np.abs(np.interp(fine_pen, fine_pen[nodes], fine_load[nodes]) - fine_load) * scale
        worst = int(np.argmax(err))
        if err[worst] <= 0.0:
            break
        chosen[worst] = True
    nodes = np.flatnonzero(chosen)
    load = fine_load[nodes]
    deflection = load / k_t
    sinkage = np.where(one.deformable[0], np.maximum(fine_pen[nodes] - deflection, 0.0), 0.0)
    return fine_pen[nodes], load, sinkage, deflection


class SoilTableSet:
    """Several :class:`SoilTable` stacked for the kernels; wheels pick one by ``soil_index``.

    Attributes (read-only float64, contiguous): shared axes ``load_axis_n`` (W,),
    ``slip_axis`` (I,), ``slip_angle_axis_rad`` (B,); ``forces_table`` (S, W, I, B, 5) with
    the columns :data:`FORCE_COLUMNS`; ``penetration_m`` (S, P); ``vertical_table``
    (S, P, 3) with the columns :data:`VERTICAL_COLUMNS`. All tables need identical force axes
    and the same number of penetration nodes (build them with the same ``max_load_n`` and node
    counts). For the hot path call the kernels directly with preallocated outputs::

        soil_forces_kernel(ts.load_axis_n, ts.slip_axis, ts.slip_angle_axis_rad,
                           ts.forces_table, soil_index, load, slip, slip_angle, out5)
        vertical_kernel(ts.penetration_m, ts.vertical_table, soil_index, penetration, out3)

    (or :meth:`forces_into` / :meth:`vertical_into`, which add only the Python call).
    """

    def __init__(self, tables: Sequence[SoilTable]) -> None:
        tables = list(tables)
        if not tables:
            raise ValueError("at least one SoilTable is needed")
        first = tables[0]
        for t in tables[1:]:
            same = (
                np.array_equal(t.load_axis_n, first.load_axis_n)
                and np.array_equal(t.slip_axis, first.slip_axis)
                and np.array_equal(t.slip_angle_axis_rad, first.slip_angle_axis_rad)
                and t.penetration_m.shape == first.penetration_m.shape
            )
            if not same:
                raise ValueError("SoilTables must share their axes (same max_load and nodes)")
        self.tables: tuple[SoilTable, ...] = tuple(tables)
        self.load_axis_n = first.load_axis_n
        self.slip_axis = first.slip_axis
        self.slip_angle_axis_rad = first.slip_angle_axis_rad
        self.forces_table = _frozen(
            np.stack([np.stack([getattr(t, c) for c in FORCE_COLUMNS], axis=-1) for t in tables])
        )
        self.penetration_m = _frozen(np.stack([t.penetration_m for t in tables]))
        self.vertical_table = _frozen(
            np.stack(
                [
                    np.stack([t.vertical_load_n, t.vertical_sinkage_m, t.tire_deflection_m], -1)
                    for t in tables
                ]
            )
        )

    @classmethod
    def from_soils(cls, soils: Sequence[SoilConfig], **wheel) -> SoilTableSet:
        """One table per soil, all with the same wheel: ``wheel`` as for :meth:`SoilTable.build`
        (``radius_m``, ``width_m``, ``ground_pressure_pa``, ``rigid``, ``tire_stiffness_n_m``,
        ...)."""
        return cls([SoilTable.build(s, **wheel) for s in soils])

    def __len__(self) -> int:
        return len(self.tables)

    def _index(self, idx: np.ndarray) -> np.ndarray:
        if idx.size and (idx.min() < 0 or idx.max() >= len(self.tables)):
            raise IndexError(f"soil_index out of range 0..{len(self.tables) - 1}")
        return idx

    def forces(self, soil_index, load_n, slip, slip_angle_rad) -> np.ndarray:
        """Interpolated forces, shape (N, 5), columns :data:`FORCE_COLUMNS` (N, N, N, N m, m).

        Arguments broadcast to (N,): ``soil_index`` (int, into the set), ``load_n`` normal load
        (N), ``slip`` longitudinal slip (-), ``slip_angle_rad`` (rad). Not for the hot path (it
        allocates and validates); see :func:`soil_forces_kernel`.
        """
        idx, load, s, a = _flat(soil_index, load_n, slip, slip_angle_rad)
        idx = self._index(idx)
        out = np.empty((load.shape[0], 5))
        soil_forces_kernel(
            self.load_axis_n,
            self.slip_axis,
            self.slip_angle_axis_rad,
            self.forces_table,
            idx,
            load,
            s,
            a,
            out,
        )
        return out

    def vertical(self, soil_index, penetration_m) -> np.ndarray:
        """Load, sinkage and tire deflection, shape (N, 3), columns :data:`VERTICAL_COLUMNS`
        (N, m, m), for the penetration (m, (N,)) of each wheel's undeformed tire circle below
        the undisturbed soil surface. Not for the hot path; see :func:`vertical_kernel`."""
        idx, pen = _flat(soil_index, penetration_m)
        idx = self._index(idx)
        out = np.empty((pen.shape[0], 3))
        vertical_kernel(self.penetration_m, self.vertical_table, idx, pen, out)
        return out

    def forces_into(self, soil_index, load_n, slip, slip_angle_rad, out) -> None:
        """:func:`soil_forces_kernel` on this set: (N,) int64 / float64 inputs, ``out`` (N, 5).
        No checks and no allocation."""
        soil_forces_kernel(
            self.load_axis_n,
            self.slip_axis,
            self.slip_angle_axis_rad,
            self.forces_table,
            soil_index,
            load_n,
            slip,
            slip_angle_rad,
            out,
        )

    def vertical_into(self, soil_index, penetration_m, out) -> None:
        """:func:`vertical_kernel` on this set: (N,) inputs, ``out`` (N, 3). No checks."""
        vertical_kernel(self.penetration_m, self.vertical_table, soil_index, penetration_m, out)


def _flat(soil_index, *values) -> list[np.ndarray]:
    """Broadcast to a common shape and flatten: int64 index and float64 arrays, each (N,)."""
    arrays = np.broadcast_arrays(np.asarray(soil_index), *(np.asarray(v, float) for v in values))
    out = [np.ascontiguousarray(arrays[0], dtype=np.int64).ravel()]
    return out + [np.ascontiguousarray(a, dtype=np.float64).ravel() for a in arrays[1:]]


@kernel
def soil_forces_kernel(
    load_axis, slip_axis, angle_axis, table, soil_index, load, slip, slip_angle, out
):
    """Trilinear interpolation of the stacked force tables for N wheels.

    ``load_axis`` (W,), ``slip_axis`` (I,), ``angle_axis`` (B,) and ``table``
    (S, W, I, B, 5) as held by :class:`SoilTableSet`; per wheel (each (N,)): ``soil_index``
    (int, not range-checked), ``load`` (N), ``slip`` (-), ``slip_angle`` (rad). Writes
    ``out`` (N, 5) = [thrust, resistance, lateral, torque, sinkage] (N, N, N, N m, m), each
    row :func:`soil_forces_at`.
    """
    for k in range(load.shape[0]):
        f = soil_forces_at(load_axis, slip_axis, angle_axis, table, soil_index[k], load[k],
                           slip[k], slip_angle[k])  # fmt: skip
        for c in range(5):
            out[k, c] = f[c]


@kernel
def soil_forces_at(load_axis, slip_axis, angle_axis, table, s, w, slip, beta):
    """(thrust, resistance, lateral, torque, sinkage) (N, N, N, N m, m) of one wheel on soil
    ``s`` of the tables (not range-checked) at load ``w`` (N), ``slip`` (-) and slip angle
    ``beta`` (rad); the arrays as in :func:`soil_forces_kernel`.

    Load <= 0 gives zeros; above the last load node forces and torque scale with
    ``load / max_load`` and sinkage continues along the last load interval; slip is clipped
    to [-1, 1], ``|slip_angle|`` to pi/2; lateral takes the sign of ``slip_angle``.
    """
    n_w, n_i, n_b = load_axis.shape[0], slip_axis.shape[0], angle_axis.shape[0]
    w_max = load_axis[n_w - 1]
    if w <= 0.0:
        return 0.0, 0.0, 0.0, 0.0, 0.0
    scale = 1.0
    jw, tw = interval(load_axis, 0, n_w, w)
    if jw == n_w - 1:  # at or above the last load node
        jw = n_w - 2
        if w > w_max:
            scale = w / w_max
        # sinkage: linear continuation of the last load interval
        tz = (w - load_axis[jw]) / (w_max - load_axis[jw])
    else:
        jw = max(jw, 0)
        tz = tw
    i = min(max(slip, -1.0), 1.0)
    ji, ti = cell(slip_axis, 0, n_i, i)
    sign = 1.0
    if beta < 0.0:
        sign = -1.0
        beta = -beta
    jb, tb = cell(angle_axis, 0, n_b, beta)  # clamps |beta| > pi/2 to the last node
    uw = 1.0 - tw
    ui = 1.0 - ti
    ub = 1.0 - tb
    c00 = ui * ub
    c01 = ui * tb
    c10 = ti * ub
    c11 = ti * tb
    lo, hi = _corners(table, s, jw, ji, jb, 0, c00, c01, c10, c11)
    thrust = (uw * lo + tw * hi) * scale
    lo, hi = _corners(table, s, jw, ji, jb, 1, c00, c01, c10, c11)
    resistance = (uw * lo + tw * hi) * scale
    lo, hi = _corners(table, s, jw, ji, jb, 2, c00, c01, c10, c11)
    lateral = (uw * lo + tw * hi) * scale * sign
    lo, hi = _corners(table, s, jw, ji, jb, 3, c00, c01, c10, c11)
    torque = (uw * lo + tw * hi) * scale
    lo, hi = _corners(table, s, jw, ji, jb, 4, c00, c01, c10, c11)
    return thrust, resistance, lateral, torque, (1.0 - tz) * lo + tz * hi


@kernel
def _corners(table, s, jw, ji, jb, c, c00, c01, c10, c11):
    """Column ``c`` of the force table bilinear in (slip, angle) on the load nodes ``jw`` and
    ``jw + 1``: (at jw, at jw + 1)."""
    lo = (
        c00 * table[s, jw, ji, jb, c]
        + c01 * table[s, jw, ji, jb + 1, c]
        + c10 * table[s, jw, ji + 1, jb, c]
        + c11 * table[s, jw, ji + 1, jb + 1, c]
    )
    hi = (
        c00 * table[s, jw + 1, ji, jb, c]
        + c01 * table[s, jw + 1, ji, jb + 1, c]
        + c10 * table[s, jw + 1, ji + 1, jb, c]
        + c11 * table[s, jw + 1, ji + 1, jb + 1, c]
    )
    return lo, hi


@kernel
def vertical_kernel(penetration_axis, table, soil_index, penetration, out):
    """Linear interpolation of the stacked vertical tables for N wheels.

    ``penetration_axis`` (S, P) and ``table`` (S, P, 3) as held by :class:`SoilTableSet`;
    per wheel (each (N,)): ``soil_index`` (int, not range-checked), ``penetration`` (m) of the
    undeformed tire circle below the undisturbed soil surface. Writes ``out`` (N, 3) =
    [load, sinkage, tire_deflection] (N, m, m), each row :func:`vertical_at`.
    """
    for k in range(penetration.shape[0]):
        v = vertical_at(penetration_axis, table, soil_index[k], penetration[k])
        for c in range(3):
            out[k, c] = v[c]


@kernel
def vertical_at(penetration_axis, table, s, x):
    """(load, sinkage, tire_deflection) (N, m, m) of one wheel on soil ``s`` (not
    range-checked) at penetration ``x`` (m); penetration <= 0 gives zeros, beyond the table
    the last interval's slope is continued."""
    if x <= 0.0:
        return 0.0, 0.0, 0.0
    n_p = penetration_axis.shape[1]
    axis = penetration_axis[s]
    j, t = interval(axis, 0, n_p, x)
    if j == n_p - 1:  # at or beyond the last node: the last interval continued
        j = n_p - 2
        t = (x - axis[j]) / (axis[j + 1] - axis[j])
    else:
        j = max(j, 0)
    u = 1.0 - t
    return (
        u * table[s, j, 0] + t * table[s, j + 1, 0],
        u * table[s, j, 1] + t * table[s, j + 1, 1],
        u * table[s, j, 2] + t * table[s, j + 1, 2],
    )
