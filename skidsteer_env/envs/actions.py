"""The action types of ``SkidSteer/CourseFollowing-v0`` (its ``action_type`` option): each maps
an action in [-1, 1] to the six wheel torques requested of the motors (N m; negative: braking,
which the power system regenerates) and declares its action space, the permutation that gives an
action's left-right mirror image, and the observation blocks it adds.

* ``sides`` (:class:`SidesAction`): left and right torque, x ``max_wheel_torque``, the same on the
  three wheels of a side;
* ``six`` (:class:`SixAction`): one per wheel (LF LM LR RF RM RR), x ``max_wheel_torque``;
* ``residual`` (:class:`ResidualAction`): left and right corrections, x ``residual_scale *
  max_wheel_torque``, added to the waypoint navigator's own torques (residual policy learning,
  Silver et al. 2018, arXiv:1812.06298: the agent starts from the classical controller and learns
  corrections to it; a zero action drives exactly as the navigator does). The navigator's
  torques this step are in the observation (block ``navigator_torque``).
"""

from __future__ import annotations

import math
from typing import Any, ClassVar

import gymnasium as gym
import numpy as np

from skidsteer_env.envs.observations import WHEEL_MIRROR, Block
from skidsteer_env.kernel import Direct, kernel
from skidsteer_env.wheels import WHEELS


class ActionType:
    """An action type: ``size`` values in [-1, 1]; ``swap``: the mirror image of an action is
    ``action[..., swap]``; ``blocks``: the observation entries it adds."""

    name: ClassVar[str]
    size: ClassVar[int]
    swap: ClassVar[tuple[int, ...]]
    blocks: ClassVar[tuple[Block, ...]] = ()
    plans: ClassVar[bool] = False  # whether plan() does anything (it reads the sensed state)

    @property
    def space(self) -> gym.spaces.Box:
        """The action space, Box [-1, 1] of ``size`` float32."""
        return gym.spaces.Box(-1.0, 1.0, shape=(self.size,), dtype=np.float32)

    def checked(self, action: Any) -> np.ndarray:
        """The action as float32 (size,), clipped to [-1, 1]; a ValueError for a wrong size or
        a non-finite value (before anything reaches the physics)."""
        try:
            a = np.asarray(action, dtype=np.float32)
        except (TypeError, ValueError):
            raise ValueError(
                f"action must be {self.size} numbers in [-1, 1], got {action!r}"
            ) from None
        if a.size != self.size:
            raise ValueError(f"action must be {self.size} numbers in [-1, 1], got shape {a.shape}")
        if a.ndim != 1 or not a.flags.c_contiguous:
            a = np.ascontiguousarray(a.reshape(self.size))
        out = np.empty(self.size, dtype=np.float32)
        if not _CLIPPED.call(a, out):
            raise ValueError(f"action must be finite numbers in [-1, 1], got {a.tolist()}")
        return out

    def plan(self, task: Any, state: Any, dt: float) -> None:
        """Prepare for the next action from the vehicle ``state`` (a step of ``dt`` s ahead) and
        the ``task`` (``envs.task.CourseTask``); nothing, but for the residual."""

    def wheel_torque(self, a: np.ndarray, max_torque: float) -> np.ndarray:
        """The wheel torques (6,) N m of the checked action ``a``, each within
        ``max_torque``."""
        raise NotImplementedError


@kernel
def _clipped(a, out):
    """``out``: the float32 action ``a`` clipped to [-1, 1] (``np.minimum(np.maximum(a, -1),
    1)``); False, and ``out`` unfinished, if an entry is not finite."""
    for i in range(a.shape[0]):
        v = a[i]
        if not math.isfinite(v):
            return False
        out[i] = -1.0 if v < -1.0 else (1.0 if v > 1.0 else v)
    return True


_CLIPPED = Direct(_clipped)  # (contiguous float32 vectors: checked above)
_EACH_WHEEL = np.arange(WHEELS.count)
_F32 = np.dtype(np.float32)


def _scaled(a: np.ndarray, scale: float, entry: np.ndarray) -> np.ndarray:
    """``(a.astype(float) * scale)[entry]`` (float64 (len(entry),)) of the checked action ``a``:
    the torque of each wheel from the entry of ``a`` it takes."""
    if a.dtype is not _F32 or a.ndim != 1 or not a.flags.c_contiguous:
        return (a.astype(float) * scale)[entry]  # (not as checked: the kernel's types only)
    out = np.empty(entry.shape[0])
    _SCALED.call(a, float(scale), entry, out)
    return out


@kernel
def _scaled_entries(a, scale, entry, out):
    """``out[k] = float(a[entry[k]]) * scale`` (see :func:`_scaled`)."""
    for k in range(entry.shape[0]):
        out[k] = np.float64(a[entry[k]]) * scale


_SCALED = Direct(_scaled_entries)  # (checked actions, float scales, int64 index vectors)


class SidesAction(ActionType):
    """Left and right torque, the same on a side's three wheels."""

    name, size, swap = "sides", 2, (1, 0)

    def wheel_torque(self, a: np.ndarray, max_torque: float) -> np.ndarray:
        return _scaled(a, max_torque, WHEELS.side)


class SixAction(ActionType):
    """One torque per wheel, LF LM LR RF RM RR."""

    name, size, swap = "six", 6, WHEEL_MIRROR

    def wheel_torque(self, a: np.ndarray, max_torque: float) -> np.ndarray:
        return _scaled(a, max_torque, _EACH_WHEEL)


def _navigator_share(env: Any) -> np.ndarray:
    return env.action_type.base_torque / env.sim.cfg.drive.max_wheel_torque


class ResidualAction(ActionType):
    """Left and right corrections of ``scale`` x the maximum torque, on the navigator's own."""

    name, size, swap = "residual", 2, (1, 0)
    blocks = (
        Block("navigator_torque", "the navigator's torques now, left, right", (1.0, 1.0),
              "N m", _navigator_share, (1.0, 1.0), (1, 0), sensed=False,
              scale_note="/ max_wheel_torque"),
    )  # fmt: skip
    plans = True

    def __init__(self, scale: float) -> None:
        self.scale = scale
        self.base_torque = np.zeros(2)  # the navigator's (left, right) torque this step, N m

    def plan(self, task: Any, state: Any, dt: float) -> None:
        """The navigator's torques for ``state`` (its command keeps the task's speed target)."""
        cmd = task.navigator.command(state, dt)
        task.errors.speed_target = task.speed_target
        self.base_torque = WHEELS.side_values(cmd.wheel_torque)

    def wheel_torque(self, a: np.ndarray, max_torque: float) -> np.ndarray:
        torque = self.base_torque + self.scale * (a.astype(float) * max_torque)
        return np.minimum(np.maximum(torque, -max_torque), max_torque)[WHEELS.side]


ACTION_CLASSES: dict[str, type[ActionType]] = {
    c.name: c for c in (SidesAction, SixAction, ResidualAction)
}


def make_action_type(name: str, residual_scale: float = 0.2) -> ActionType:
    """The action type called ``name`` (``residual_scale``: the residual's)."""
    if name == "residual":
        return ResidualAction(residual_scale)
    return ACTION_CLASSES[name]()
