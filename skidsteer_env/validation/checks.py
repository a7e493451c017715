"""A validation check against a paper figure, and the known reasons a check is missed.

A check holds the paper's figure as the paper states it (``paper``) apart from the criterion we
apply to it (``threshold``): "14.5 deg measured" is the paper, "13.5 to 15.5" the threshold. A
missed check carries ``why``: a reason computed from the run where the module can compute one,
else the first :class:`Reason` of its table that applies (the tables sit beside the checks, in
``skid_turn.py`` and ``lane_change.py``; the reasons are the ones docs/VALIDATION.md and
docs/PHYSICS.md work out).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

NO_REASON = (
    "no known reason: not one of the misses docs/VALIDATION.md explains (a new vehicle or a "
    "regression)"
)


@dataclass(frozen=True)
class Reason:
    """Why a check is missed: ``text`` is formatted with the context (figures of the run and
    the vehicle); it applies when ``when(context)`` holds."""

    text: str
    when: Callable[[Mapping[str, Any]], bool] = lambda _ctx: True


def check(
    id: str, name: str, unit: str, paper: str, threshold: str, ours: float | None, passed: bool
) -> dict[str, Any]:
    """A check as the report stores it: ``id`` (stable key of its reasons), ``name``, ``unit``,
    ``paper`` (the paper's figure, text), ``threshold`` (our pass criterion, text), ``ours``
    (our figure in ``unit``, None when the run gives none) and ``passed``."""
    return {"id": id, "name": name, "unit": unit, "paper": paper, "threshold": threshold,
            "ours": ours, "passed": bool(passed)}  # fmt: skip


def explain(
    checks: list[dict[str, Any]],
    reasons: Mapping[str, tuple[Reason, ...]],
    context: Mapping[str, Any],
) -> None:
    """Give every missed check without a ``why`` the first applicable reason of ``reasons``
    (by check id; the context with the check's ``ours``), or :data:`NO_REASON`."""
    for c in checks:
        if c["passed"] or "why" in c:
            continue
        ctx = {**context, "ours": c["ours"]}
        known = [r for r in reasons.get(c["id"], ()) if r.when(ctx)]
        c["why"] = known[0].text.format(**ctx) if known else NO_REASON
