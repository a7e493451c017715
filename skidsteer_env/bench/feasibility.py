"""Could the vehicle have gone on where every policy stopped? The NG-NRMM gradeability event there.

For an episode no policy completes (:func:`~skidsteer_env.bench.analysis.unsolved`), the
climb event of :mod:`skidsteer_env.scenarios.mobility` (the NRMM's gradeability test: straight
up a plane at a crawl, wheel speeds held, GO when the speed made good over the last half is at
least half the asked one) on the soil where the policies' median episode ended, at the grade
there, with the episode's chassis mass, soil strength, hard-ground friction and the state of
charge the policies ended with (on the prototype: other vehicle overrides of a case are not
in the episode's record, so not carried). The run starts from rest for the genset (it ramps up
at the power management's rate, :data:`DURATION_S` is long enough for it to reach the crawl's
power), so a charge below the battery's floor is tested as it is: the genset alone.

GO says a straight crawl climbs the grade on that ground in those conditions: the episode is
not shown infeasible there, the policies stopped for another reason (too fast, turning on the
grade, a feature). NO-GO on a plane is strong evidence the place cannot be passed at all (a
course's roughness and curve only add to what the plane asks). Neither answers a time limit:
for those, the grade is gentle and GO says nothing about the average speed the limit needs.
"""

from __future__ import annotations

import math
from typing import Any

import pandas as pd

CRAWL_M_S = 1.0  # the gradeability event's asked speed (scenarios.mobility's default)
DURATION_S = 30.0  # s: the genset's ramp (2 kW/s) reaches a crawl's climbing power well within


def climb_where_stopped(row: Any) -> dict[str, Any]:
    """The climb event for one row of the unsolved table: ``{"climb_go", "climb_speed_m_s",
    "climb_limit"}`` (None for a downhill or level stop: no climb to test)."""
    from skidsteer_env.config import load_vehicle, with_overrides
    from skidsteer_env.scenarios.mobility import climb

    if not row.grade_there > 0.0:
        return {"climb_go": None, "climb_speed_m_s": math.nan, "climb_limit": None}
    vehicle = load_vehicle("prototype")
    if math.isfinite(row.mass_kg):
        vehicle = with_overrides(vehicle, {"chassis.mass": float(row.mass_kg)})
    result = climb(
        vehicle, row.soil_there, math.degrees(math.atan(row.grade_there)), CRAWL_M_S, DURATION_S,
        strength=_or(row.soil_strength, 1.0), friction=_or(row.friction_scale, 1.0),
        soc=row.median_end_soc if math.isfinite(row.median_end_soc) else None,
    )  # fmt: skip
    return {"climb_go": result["go"], "climb_speed_m_s": result["speed_made_good_m_s"],
            "climb_limit": result["limit"]}  # fmt: skip


def with_climbs(unsolved: pd.DataFrame) -> pd.DataFrame:
    """The unsolved table with the climb event's answer for each row (columns ``climb_go``,
    ``climb_speed_m_s``, ``climb_limit``)."""
    answers = [climb_where_stopped(r) for r in unsolved.itertuples()]
    columns = ("climb_go", "climb_speed_m_s", "climb_limit")
    extra = pd.DataFrame(answers, columns=list(columns), index=unsolved.index)
    return pd.concat([unsolved, extra], axis=1)


def climb_words(row: Any) -> str:
    """A row's climb in words: "GO, 0.94 m/s", "NO-GO, 0.12 m/s (traction)", "-" (no climb)."""
    go = getattr(row, "climb_go", None)
    if go is None or (isinstance(go, float) and math.isnan(go)):
        return "-"
    limit = "" if row.climb_limit == "none" else f" ({row.climb_limit})"
    return f"{'GO' if go else 'NO-GO'}, {row.climb_speed_m_s:.2f} m/s{limit}"


def _or(value: float, default: float) -> float:
    return float(value) if math.isfinite(value) else default
