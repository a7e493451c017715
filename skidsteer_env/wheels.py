"""The one encoding of the six wheels: names, order, sides and axles.

Wheels are named ``LF LM LR RF RM RR`` (left/right, front/middle/rear; DESIGN.md conventions)
and every per-wheel array of the package is in that order. Code asks this object which wheels
are on a side or an axle instead of spelling the order out (``i < 3``, ``[[0, 3]]``): the
kernels receive :attr:`WheelSet.side` (0 left, 1 right) and :attr:`WheelSet.axle` (0 front,
1 middle, 2 rear) as arrays.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np

SIDES = ("left", "right")
AXLES = ("front", "middle", "rear")


class WheelSet:
    """Names, sides and axles of the wheels, and helpers to build and read per-wheel arrays."""

    def __init__(self, names: Sequence[str] = ("LF", "LM", "LR", "RF", "RM", "RR")) -> None:
        self.names: tuple[str, ...] = tuple(names)
        self.count = len(self.names)
        self._index = {name: i for i, name in enumerate(self.names)}
        side = [SIDES.index({"L": "left", "R": "right"}[n[0]]) for n in self.names]
        axle = [AXLES.index({"F": "front", "M": "middle", "R": "rear"}[n[1]]) for n in self.names]
        self.side = np.array(side, dtype=np.int64)
        self.axle = np.array(axle, dtype=np.int64)
        self.left = self.side == 0
        self.right = self.side == 1
        for a in (self.side, self.axle, self.left, self.right):
            a.setflags(write=False)
        self.first_of_side = tuple(int(np.flatnonzero(self.side == s)[0]) for s in range(2))

    def __iter__(self):
        return iter(self.names)

    def __len__(self) -> int:
        return self.count

    def index(self, name: str) -> int:
        """Position of wheel ``name`` in every per-wheel array."""
        try:
            return self._index[name]
        except KeyError:
            raise KeyError(f"no wheel {name!r}; wheels are {', '.join(self.names)}") from None

    def on_side(self, side: str) -> tuple[str, ...]:
        """Names of the wheels on ``side`` (``left`` or ``right``), front to rear."""
        s = SIDES.index(side)
        return tuple(n for n, k in zip(self.names, self.side, strict=True) if k == s)

    def on_axle(self, axle: str) -> tuple[str, ...]:
        """Names of the wheels on ``axle`` (``front``, ``middle`` or ``rear``), left first."""
        a = AXLES.index(axle)
        return tuple(n for n, k in zip(self.names, self.axle, strict=True) if k == a)

    def axle_of(self, name: str) -> str:
        return AXLES[int(self.axle[self.index(name)])]

    def side_of(self, name: str) -> str:
        return SIDES[int(self.side[self.index(name)])]

    def sides(self, left: float, right: float) -> np.ndarray:
        """A per-wheel array holding ``left`` on the left wheels and ``right`` on the right."""
        return np.where(self.left, float(left), float(right))

    def side_values(self, per_wheel: np.ndarray) -> np.ndarray:
        """(left, right): the values of the first wheel of each side (for side commands)."""
        return np.asarray(per_wheel, dtype=float)[list(self.first_of_side)]

    def array(self, values: Mapping[str, float]) -> np.ndarray:
        """A per-wheel array from ``{name: value}`` (every wheel named)."""
        return np.array([float(values[n]) for n in self.names])

    def mapping(self, per_wheel: np.ndarray) -> dict[str, float]:
        """``{name: value}`` from a per-wheel array."""
        return {n: float(v) for n, v in zip(self.names, per_wheel, strict=True)}


WHEELS = WheelSet()
