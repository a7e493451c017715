"""The observation of ``SkidSteer/CourseFollowing-v0`` as blocks: each block is a named quantity
of a few entries with its scale (each entry is the quantity divided by it) and the sign each entry
takes in the left-right mirror image (with the swap of left and right entries, where it has them).
The observation is the blocks' concatenation, and :class:`ObservationLayout` derives from the
same blocks the ``observation_structure`` (name -> size, as Gymnasium's MuJoCo environments
give) and the mirror maps, so the three cannot disagree.

A block reads its quantity from the environment (a ``CourseFollowingEnv`` after ``reset``:
``sim``, ``task``, ``path``, ``action_type``, ``previous_action``). Blocks marked ``sensed``
come first: observation noise applies to them, and to nothing after them.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable
from dataclasses import dataclass, replace
from operator import attrgetter
from types import SimpleNamespace
from typing import Any, Protocol

import numpy as np

from skidsteer_env.control.path import wrap_angle
from skidsteer_env.envs.task import INTEGRAL_LIMITS
from skidsteer_env.frames import rotation_from_rpy
from skidsteer_env.kernel import Direct, kernel
from skidsteer_env.wheels import WHEELS

LOOKAHEAD_M = (5.0, 10.0, 15.0, 20.0, 25.0)  # the look-ahead points along the path, m
LOOKAHEAD = np.array(LOOKAHEAD_M)
OBSERVATION_LIMIT = 10.0  # each entry is clipped to +-this
OBSERVATION_EXTRAS = ("previous_action", "speed_ahead", "error_integrals", "noise_std")
NOISE_SCALE = 0.1  # the noise_std entry: the episode's observation-noise std over this
# each wheel's mirror image: the wheel of the other side on the same axle (LF <-> RF, ...)
WHEEL_MIRROR = tuple(WHEELS.index({"L": "R", "R": "L"}[n[0]] + n[1:]) for n in WHEELS.names)


@dataclass(frozen=True)
class Block:
    """``len(scale)`` entries of the observation: ``read(env)`` divided entry by entry by
    ``scale`` (in ``unit``). In the mirror image entry ``i`` of the block is entry ``swap[i]``
    (None: itself) times ``mirror[i]``."""

    name: str
    quantity: str  # what the entries are, for the tables
    scale: tuple[float, ...]
    unit: str
    read: Callable[[Any], Any]  # env -> the quantity, (size,) or a scalar
    mirror: tuple[float, ...]
    swap: tuple[int, ...] | None = None
    sensed: bool = True  # observation noise applies
    scale_note: str = ""  # the table's scale, where the tuple does not say it

    def __post_init__(self) -> None:
        if len(self.mirror) != len(self.scale) or len(self.swap or self.scale) != len(self.scale):
            raise ValueError(f"block {self.name!r}: scale, mirror and swap differ in size")

    @property
    def size(self) -> int:
        return len(self.scale)


@dataclass(frozen=True)
class StateEntries:
    """A block's read of the vehicle's state (``env.sim.state``, a VehicleState): the entries
    ``index`` of its array ``field``. :class:`ObservationLayout` gathers all such reads of an
    observation in one compiled call."""

    field: str
    index: tuple[int, ...]

    def __call__(self, env: Any) -> Any:
        values = getattr(env.sim.state, self.field)
        return values[self.index[0]] if len(self.index) == 1 else values[list(self.index)]


def _look_ahead(env: Any) -> np.ndarray:
    """The path at :data:`LOOKAHEAD_M` ahead of the vehicle's place on it, in the body frame:
    (10,), x and y of each point, m."""
    st = env.sim.state
    x, y, _ = st.position.tolist()
    return env.path.points_in_frame(env.task.errors.s, LOOKAHEAD, x, y, st.rpy.item(2))


def _soc(env: Any) -> float:
    power = env.sim.power
    return power.battery.soc if power is not None else 1.0


def _speed_ahead(env: Any) -> np.ndarray:
    return env.path.speeds_at(env.task.errors.s + LOOKAHEAD, env.target_speed)


SENSED_BLOCKS: tuple[Block, ...] = (
    Block("velocity", "body-frame velocity forward, left", (25.0, 5.0), "m/s",
          StateEntries("velocity_body", (0, 1)), (1.0, -1.0)),
    Block("yaw_rate", "yaw rate", (1.0,), "rad/s", StateEntries("omega_body", (2,)), (-1.0,)),
    Block("attitude", "roll, pitch", (0.5, 0.5), "rad", StateEntries("rpy", (0, 1)),
          (-1.0, 1.0)),
    Block("attitude_rate", "roll rate, pitch rate", (1.0, 1.0), "rad/s",
          StateEntries("omega_body", (0, 1)), (-1.0, 1.0)),
    Block("cross_track", "lateral error (+ left of the path)", (5.0,), "m",
          attrgetter("task.errors.cross_track"), (-1.0,)),
    Block("heading_error", "heading error", (math.pi,), "rad",
          attrgetter("task.errors.heading"), (-1.0,)),
    Block("look_ahead", "the path 5, 10, 15, 20, 25 m ahead, body-frame x, y",
          (30.0,) * 10, "m", _look_ahead, (1.0, -1.0) * 5),
    Block("speed_target", "speed target where the vehicle is", (25.0,), "m/s",
          attrgetter("task.speed_target"), (1.0,)),
    Block("wheel_speeds", "wheel speeds LF..RR", (60.0,) * 6, "rad/s",
          StateEntries("wheel_speed", tuple(range(6))), (1.0,) * 6, WHEEL_MIRROR),
    Block("soc", "battery state of charge (0..1)", (1.0,), "", _soc, (1.0,)),
)  # fmt: skip
SENSED_SIZE = sum(b.size for b in SENSED_BLOCKS)  # 27: the entries observation noise applies to
_SENSED_SCALE = {b.name: np.array(b.scale) for b in SENSED_BLOCKS}


def sensor_std(std: float) -> dict[str, np.ndarray]:
    """Each sensed block's noise std in its physical unit for an observation noise ``std``
    (in the observation's scaled units): ``std`` times the block's scale, by block name."""
    return {name: std * scale for name, scale in _SENSED_SCALE.items()}


def sensed_state(state: Any, noise: np.random.Generator, std: float) -> Any:
    """A copy of the VehicleState ``state`` as noisy sensors give it to a controller: each
    quantity a sensed block observes plus Gaussian noise of ``std`` times that block's scale,
    the observation's noise in physical units (position x and y at the cross-track scale, 5 m
    per unit; yaw at the heading error's, pi rad; velocity, rates, roll, pitch and wheel speeds at
    their own). ``rotation`` and the world ``velocity`` follow the noisy attitude and body
    velocity; the roadarm states are not sensed and stay as they are."""
    k = sensor_std(std)
    position = state.position.copy()
    position[:2] += noise.normal(0.0, k["cross_track"][0], 2)
    rpy = state.rpy + noise.normal(0.0, np.append(k["attitude"], k["heading_error"]))
    velocity_body = state.velocity_body.copy()
    velocity_body[:2] += noise.normal(0.0, k["velocity"])
    omega_body = state.omega_body + noise.normal(0.0, np.append(k["attitude_rate"], k["yaw_rate"]))
    wheel_speed = state.wheel_speed + noise.normal(0.0, k["wheel_speeds"])
    rotation = rotation_from_rpy(rpy)
    return replace(
        state, position=position, rpy=rpy, rotation=rotation, velocity_body=velocity_body,
        velocity=rotation @ velocity_body, omega_body=omega_body, wheel_speed=wheel_speed,
        previous_velocity=None,
    )  # fmt: skip


class EstimatedView:
    """What the sensed blocks read, as a state estimator sees it: ``sim.state`` the estimated
    VehicleState, ``task.errors`` and ``task.speed_target`` its place on ``env``'s path (found
    near the vehicle's), ``sim.power.battery.soc`` the estimated state of charge."""

    def __init__(self, env: Any, state: Any, soc: float | None) -> None:
        x, y = float(state.position[0]), float(state.position[1])
        proj = env.path.project(x, y, env.task.errors.s)
        heading = wrap_angle(float(state.rpy[2]) - proj.heading)
        errors = SimpleNamespace(s=proj.s, cross_track=proj.lateral, heading=heading)
        speed_target = env.path.speed_at(proj.s, env.target_speed)
        self.task = SimpleNamespace(errors=errors, speed_target=speed_target)
        power = None if soc is None else SimpleNamespace(battery=SimpleNamespace(soc=soc))
        self.sim = SimpleNamespace(state=state, power=power)
        self.path = env.path


def extra_block(name: str, n_act: int, action_swap: tuple[int, ...]) -> Block:
    """The ``observation_extras`` block ``name`` with ``n_act`` actions that the mirror image
    permutes by ``action_swap``."""
    # fmt: off
    if name == "previous_action":
        return Block(name, "the last action (0 at the start); 6 entries with six",
                     (1.0,) * n_act, "", attrgetter("previous_action"), (1.0,) * n_act,
                     action_swap, sensed=False)
    if name == "speed_ahead":
        return Block(name, "the speed target at the look-ahead points", (25.0,) * 5, "m/s",
                     _speed_ahead, (1.0,) * 5, sensed=False)
    if name == "error_integrals":
        return Block(name, "speed and lateral error integrals (below)", INTEGRAL_LIMITS, "",
                     attrgetter("task.integrals"), (1.0, -1.0), sensed=False,
                     scale_note="/ 10 m/s s, 5 m s")
    if name == "noise_std":  # what the sensors' data sheet says, not what they read
        return Block(name, "the episode's observation-noise std", (NOISE_SCALE,), "",
                     attrgetter("noise_std"), (1.0,), sensed=False,
                     scale_note=f"/ {NOISE_SCALE:g}")
    # fmt: on
    raise ValueError(f"unknown observation extra {name!r}")  # options.py checks them first


class Acting(Protocol):
    """What the layout needs of an action type (``envs.actions``)."""

    size: int
    swap: tuple[int, ...]
    blocks: tuple[Block, ...]


class ObservationLayout:
    """The observation made of ``SENSED_BLOCKS``, the action type's blocks and the extras."""

    def __init__(self, action: Acting, extras: Iterable[str] = ()) -> None:
        extra = tuple(extra_block(n, action.size, action.swap) for n in extras)
        self.blocks: tuple[Block, ...] = (*SENSED_BLOCKS, *action.blocks, *extra)
        if any(b.sensed for b in self.blocks[len(SENSED_BLOCKS) :]):
            raise ValueError("only the leading SENSED_BLOCKS are sensed (noise covers them)")
        self.size = sum(b.size for b in self.blocks)
        self.scale = np.concatenate([b.scale for b in self.blocks])
        edges = np.cumsum([0, *(b.size for b in self.blocks)]).tolist()
        self._slices = [slice(a, b) for a, b in zip(edges[:-1], edges[1:], strict=True)]
        self._gather = _StateGather(self.blocks, self._slices)
        # (read, where) per other block; an index for one entry (a scalar's store is cheaper)
        others = [(b, w) for b, w in zip(self.blocks, self._slices, strict=True)
                  if not isinstance(b.read, StateEntries)]  # fmt: skip
        self._reads = [(b.read, w.start if b.size == 1 else w) for b, w in others]
        self._sensed_reads = sum(b.sensed for b, _ in others)  # the leading ones of _reads
        self.action_swap = np.array(action.swap)
        self._raw = np.empty(self.size)  # the quantities before scaling

    @property
    def structure(self) -> dict[str, int]:
        """Block name -> its number of entries, in order."""
        return {b.name: b.size for b in self.blocks}

    def observe(
        self, env: Any, noise: np.random.Generator | None, std: float, sensed: Any = None
    ) -> np.ndarray:
        """The observation of ``env`` now, float32 (size,): each block's quantity over its
        scale, the sensed ones plus Gaussian noise of ``std`` (drawn from ``noise``, if given)
        or, with ``sensed``, read from it instead (an :class:`EstimatedView`), clipped to
        +-:data:`OBSERVATION_LIMIT`."""
        raw = self._raw  # (every entry is written again: the result is a new array)
        if sensed is None:
            self._gather(env.sim.state, raw)
            for read, where in self._reads:
                raw[where] = read(env)
        else:
            self._gather(sensed.sim.state, raw)  # (the estimate's arrays: fresh float64)
            for k, (read, where) in enumerate(self._reads):
                raw[where] = read(sensed if k < self._sensed_reads else env)
        obs = np.empty(self.size, dtype=np.float32)
        if noise is None:
            _SCALED.call(raw, self.scale, OBSERVATION_LIMIT, obs)
            return obs
        scaled = np.divide(raw, self.scale)
        scaled[:SENSED_SIZE] += noise.normal(0.0, std, SENSED_SIZE)
        _clipped(scaled, OBSERVATION_LIMIT, obs)
        return obs

    def mirror_maps(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(perm, sign, action_perm)``: the mirror image of an observation is
        ``obs[..., perm] * sign``, of an action ``action[..., action_perm]``."""
        perm: list[int] = []
        for block, where in zip(self.blocks, self._slices, strict=True):
            local = block.swap if block.swap is not None else range(block.size)
            perm.extend(where.start + i for i in local)
        sign = np.concatenate([b.mirror for b in self.blocks])
        return np.array(perm), sign, self.action_swap.copy()


class _StateGather:
    """The :class:`StateEntries` reads of ``blocks`` (at ``slices`` of the observation) in one
    compiled call: entry ``source[k]`` of the state array ``which[k]`` to ``target[k]``."""

    def __init__(self, blocks: Iterable[Block], slices: Iterable[slice]) -> None:
        reads = [(b.read, w) for b, w in zip(blocks, slices, strict=True)
                 if isinstance(b.read, StateEntries)]  # fmt: skip
        fields = list(dict.fromkeys(read.field for read, _ in reads))
        self._arrays = attrgetter(*fields) if fields else None
        self._one = len(fields) == 1  # (attrgetter of one name gives the array, not a tuple)
        entries = [(fields.index(read.field), i, where.start + j)
                   for read, where in reads for j, i in enumerate(read.index)]  # fmt: skip
        self.which, self.source, self.target = (
            np.array([e[n] for e in entries], dtype=np.int64) for n in range(3)
        )

    def __call__(self, state: Any, out: np.ndarray) -> None:
        """Write the entries of the VehicleState ``state`` (its arrays float64 vectors, as the
        simulator builds them) into ``out``."""
        if self._arrays is None:
            return
        arrays = self._arrays(state)
        _GATHER.call((arrays,) if self._one else arrays, self.which, self.source, self.target,
                     out)  # fmt: skip


@kernel
def _gather(arrays, which, source, target, out):
    """``out[target[k]] = arrays[which[k]][source[k]]`` for every k."""
    for k in range(target.shape[0]):
        out[target[k]] = arrays[which[k]][source[k]]


_GATHER = Direct(_gather)  # (a VehicleState's vectors, the gather's int64 indices)


@kernel
def _clipped(values, limit, out):
    """``out`` (float32): ``values`` clipped to +-``limit``, as ``np.minimum(np.maximum(values,
    -limit), limit).astype(np.float32)`` gives them (NaN stays NaN, -0.0 stays -0.0)."""
    for i in range(values.shape[0]):
        out[i] = _clip(values[i], limit)


@kernel
def _scaled(raw, scale, limit, out):
    """``out`` (float32): ``raw / scale`` entry by entry, clipped to +-``limit`` (see
    :func:`_clipped`)."""
    for i in range(raw.shape[0]):
        out[i] = _clip(raw[i] / scale[i], limit)


@kernel
def _clip(v, limit):
    """``v`` within +-``limit``; NaN stays NaN (as numpy's maximum and minimum give it)."""
    if v < -limit:
        return -limit
    if v > limit:
        return limit
    return v


_SCALED = Direct(_scaled)  # (a layout's own float64 arrays and a new float32 one)


def table(blocks: Iterable[Block], start: int | None = 0) -> str:
    """Markdown rows (entries, block, quantity, scale, mirror) of ``blocks``: their indices
    from ``start``, or (None) their sizes."""
    rows, n = [], start or 0
    for b in blocks:
        where = str(n) if b.size == 1 else f"{n}-{n + b.size - 1}"
        where = f"+{b.size}" if start is None else where
        scales = ", ".join(dict.fromkeys("pi" if s == math.pi else f"{s:g}" for s in b.scale))
        plain = scales == "1" and b.unit in ("", "1")
        scale = b.scale_note or ("1" if plain else f"/ {scales} {b.unit}")
        rows.append(f"| {where} | `{b.name}` | {b.quantity} | {scale} | {_mirror_text(b)} |")
        n += b.size
    return "\n".join(rows)


def _mirror_text(b: Block) -> str:
    """How the mirror image changes a block: ``swap`` (left and right entries exchange), or the
    signs of its entries (a repeating pair once, with its count)."""
    signs = ["+" if m > 0 else "-" for m in b.mirror]
    swap = "swap" if b.swap is not None else ""
    if set(signs) == {"+"}:
        return swap or "+"
    if set(signs) == {"-"}:
        return f"{swap} -".strip()
    pair = signs[:2]
    if len(signs) > 2 and signs == pair * (len(signs) // 2):
        return f"{swap} ({' '.join(pair)}) x {len(signs) // 2}".strip()
    return f"{swap} {' '.join(signs)}".strip()
