"""The reward terms of ``SkidSteer/CourseFollowing-v0``: one function per term, each called with
its weight (the :class:`~skidsteer_env.envs.options.RewardWeights` field of the same name) and
the step's :class:`StepMeasures`. The reward is the sum of the terms, in the order of
:data:`TERMS` and then ``terminal``; every term is in ``info["reward_terms"]``.

Progress beyond the speed target earns nothing: the target is the task, not a floor. Its
fraction (the distance gained over speed target x step time, at most 1) also charges the lateral
error per metre in ``cross_track_per_metre``: charged so, the lateral error sums to the same
over a stretch at any speed under the target.

The terms are compiled (numba): :class:`Reward` computes all nine in one call
(:func:`_weighted_terms`); each stays callable from Python, ``term(w, m)``.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any, NamedTuple

from skidsteer_env.kernel import Direct, kernel

ATTITUDE_FREE_RAD = math.radians(15.0)  # roll or pitch the attitude term lets pass


class StepMeasures(NamedTuple):
    """What a step's reward terms are computed from."""

    gained: float  # distance gained along the path, m
    planned: float  # distance the step would have gained at the speed target, m (> 0)
    cross_track: float  # abs(lateral error), m
    heading: float  # abs(heading error), rad
    energy_j: float  # electrical energy drawn from the bus, J
    roll: float  # rad
    pitch: float  # rad
    action_change: float  # squared change of the action (sum over its entries)

    @property
    def fraction(self) -> float:
        """Distance gained over ``planned``, at most 1 (negative going back)."""
        return fraction(self)


@kernel
def fraction(m: StepMeasures) -> float:
    """Distance gained over ``planned``, at most 1 (negative going back)."""
    return min(m.gained, m.planned) / m.planned


@kernel
def progress(w: float, m: StepMeasures) -> float:
    """w x the distance gained / (speed target x step time), at most w."""
    return w * fraction(m)


@kernel
def cross_track(w: float, m: StepMeasures) -> float:
    """-w x abs(lateral error) / 1 m."""
    return -w * m.cross_track


@kernel
def cross_track_per_metre(w: float, m: StepMeasures) -> float:
    """-w x abs(lateral error) / 1 m x (progress's fraction, if positive)."""
    return -w * m.cross_track * max(fraction(m), 0.0)


@kernel
def heading(w: float, m: StepMeasures) -> float:
    """-w x abs(heading error) / 1 rad."""
    return -w * m.heading


@kernel
def energy(w: float, m: StepMeasures) -> float:
    """-w x the electrical energy drawn from the bus this step / 100 kJ."""
    return -w * m.energy_j / 1e5


@kernel
def attitude(w: float, m: StepMeasures) -> float:
    """-w x (roll and pitch beyond 15 deg, in rad)."""
    free = ATTITUDE_FREE_RAD
    return -w * (max(abs(m.roll) - free, 0) + max(abs(m.pitch) - free, 0))


@kernel
def action_rate(w: float, m: StepMeasures) -> float:
    """-w x the squared change of the action."""
    return -w * m.action_change


@kernel
def overspeed(w: float, m: StepMeasures) -> float:
    """-w x (speed along the path over the speed target) / speed target, 0 at or under it."""
    return -w * max(m.gained - m.planned, 0.0) / m.planned


@kernel
def underspeed(w: float, m: StepMeasures) -> float:
    """-w x (speed target less the speed along the path) / speed target, 0 at or over it."""
    return -w * max(m.planned - m.gained, 0.0) / m.planned


def terminal(w: float, outcome: str | None) -> float:
    """+w on completing the course, -w on any other end the task terminates (rollover, stuck,
    left the course, numerical failure), 0 while it goes on or at the time limit."""
    if outcome is None:
        return 0.0
    return w if outcome == "completed" else -w


TERMS: dict[str, Callable[[float, StepMeasures], float]] = {
    f.__name__: f
    for f in (progress, cross_track, cross_track_per_metre, heading, energy, attitude,
              action_rate, overspeed, underspeed)
}  # fmt: skip
REWARD_TERMS = (*TERMS, "terminal")  # the keys of info["reward_terms"], in order


@kernel
def _weighted_terms(w: tuple, m: StepMeasures) -> tuple:
    """Every term of :data:`TERMS`, in its order, with the weights ``w`` (in the same order)."""
    return (progress(w[0], m), cross_track(w[1], m), cross_track_per_metre(w[2], m),
            heading(w[3], m), energy(w[4], m), attitude(w[5], m), action_rate(w[6], m),
            overspeed(w[7], m), underspeed(w[8], m))  # fmt: skip


_WEIGHTED_TERMS = Direct(_weighted_terms)  # (nine float weights, StepMeasures of numbers)


class Reward:
    """The reward terms with ``weights`` (a :class:`~skidsteer_env.envs.options.RewardWeights`):
    each term's weight is the field of its name."""

    def __init__(self, weights: Any) -> None:
        self.weights = weights
        self._weights = tuple(float(getattr(weights, name)) for name in TERMS)

    def __call__(self, m: StepMeasures, outcome: str | None) -> dict[str, float]:
        """Every term of a step with the measures ``m`` that ended with ``outcome`` (None: it
        goes on, or the time limit truncates it)."""
        terms = dict(zip(TERMS, _WEIGHTED_TERMS.call(self._weights, m), strict=True))
        terms["terminal"] = terminal(self.weights.terminal, outcome)
        return terms

    def failure(self) -> dict[str, float]:
        """The terms of a step whose state went non-finite: the terminal penalty alone."""
        return dict.fromkeys(REWARD_TERMS, 0.0) | {"terminal": -self.weights.terminal}


def table() -> str:
    """The reward's table (Markdown rows: term, value), from the term functions' docstrings."""
    rows = [(name, term.__doc__) for name, term in TERMS.items()]
    rows.append(("terminal", terminal.__doc__))
    return "\n".join(f"| `{name}` | {' '.join(doc.split())} |" for name, doc in rows)
