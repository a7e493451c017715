"""Which maneuver tells candidate effects apart: their predicted responses, side by side.

Each candidate effect, at its fitted size, is added to the vehicle and driven through a
maneuver of the scenario library; the predictions are compared channel by channel like a
measurement and a model (:mod:`.compare`): RMS of the difference over the first one's spread,
over a fixed set of channels a test rig records (speeds, attitude, motor torques and speeds,
wheel loads, battery current and voltage). For more than two candidates the figure of a
maneuver is its smallest pairwise difference: it must separate every pair.

What a maneuver can tell apart follows from what each effect depends on (:data:`DEPENDS_ON`):
a resistance per wheel load (rolling resistance) does not act on a wheel that carries no load,
and scales with the load of one that carries more; a drag per wheel spin (hub friction) acts
whatever the load or the torque, in a coast-down too; a loss per drive torque (gear
efficiency) vanishes in a coast-down, where no torque is driven, and grows on a slope or in a
hard acceleration, where the torque is high at the same load and spin (Wong, Theory of Ground
Vehicles, ch. 1 and 3; the coast-down test of SAE J2263 separates the road load from the
drive). :func:`advice` names the maneuvers that make those differences.
"""

from __future__ import annotations

import itertools
import math
from typing import Any

import numpy as np

from skidsteer_env.config import VehicleConfig, with_overrides
from skidsteer_env.measured.compare import channel_scale, residual, resolution
from skidsteer_env.wheels import WHEELS

CHANNELS = (
    ["vx_m_s", "vy_m_s", "yaw_rate_rad_s", "roll_deg", "pitch_deg", "x_m", "yaw_deg",
     "battery_current_a", "battery_voltage_v", "soc"]
    + [f"motor_{w}_torque_nm" for w in WHEELS]
    + [f"motor_{w}_speed_rad_s" for w in WHEELS]
    + [f"wheel_{w}_fz_n" for w in WHEELS]
)  # fmt: skip


def predicted_run(base: VehicleConfig, changes: dict[str, float], maneuver) -> dict:
    """The signals of ``maneuver`` (scenario, terrain, params) for the vehicle with changes."""
    from skidsteer_env.scenarios import ScenarioOptions, run_scenario

    name, terrain, params = maneuver
    vehicle = with_overrides(base, changes, source="discover") if changes else base
    return run_scenario(name, ScenarioOptions(vehicle=vehicle, terrain=terrain,
                                              params=dict(params))).signals  # fmt: skip


def channel_gaps(a: dict[str, np.ndarray], b: dict[str, np.ndarray]) -> dict[str, float]:
    """Per channel, RMS(b - a) / spread(a) on their common time span."""
    end = min(a["time_s"][-1], b["time_s"][-1])
    sel = a["time_s"] <= end
    t = a["time_s"][sel]
    out = {}
    for name in CHANNELS:
        if name in a and name in b:
            ref = a[name][sel]
            other = np.interp(t, b["time_s"], b[name])
            r = residual(name, other, ref)
            out[name] = float(np.sqrt(np.mean(r * r))) / channel_scale(ref, 0.0, resolution(name))
    return out


def maneuver_gap(
    task: tuple[VehicleConfig, dict[str, dict[str, float]], Any],
) -> tuple[float, dict[str, float]]:
    """The smallest pairwise predicted difference of the candidates in one maneuver and, for
    that pair, the difference per channel (a picklable worker task: base vehicle, {effect:
    size changes}, maneuver)."""
    base, sizes, maneuver = task
    runs = {effect: predicted_run(base, changes, maneuver) for effect, changes in sizes.items()}
    pairs = [channel_gaps(runs[a], runs[b]) for a, b in itertools.combinations(runs, 2)]
    gaps = [math.sqrt(np.mean(np.square(list(p.values())))) if p else 0.0 for p in pairs]
    k = int(np.argmin(gaps))
    return float(gaps[k]), pairs[k]


# what each effect of the library depends on, in the words of the advice
DEPENDS_ON = {
    "rolling_resistance": "load",
    "drive_friction": "spin",
    "drive_efficiency": "torque",
    "aero_drag": "airspeed",
    "payload": "mass",
    "soil_strength": "soil",
    "lateral_scrub": "lateral slip",
    "wheel_radius": "rolling radius",
    "torque_lag": "torque transients",
    "battery_resistance": "battery current",
    "suspension_friction": "suspension travel",
    "chassis_torsion": "chassis twist",
}
# the maneuvers (of the scenario library, or a change of the test) that tell two kinds apart
TELLS_APART = {
    frozenset({"load", "spin"}): "a coast-down and the same run with a payload added (a "
    "load-proportional resistance grows with the load, a spin drag does not), or a wheel "
    "lifted clear of the ground and spun (a spin drag remains, a load resistance vanishes)",
    frozenset({"load", "torque"}): "a coast-down (`brake` at brake=0.001: no drive torque, so a "
    "torque-proportional loss vanishes while a load-proportional one remains) against a hard "
    "acceleration or a climb (torque high at the same load)",
    frozenset({"spin", "torque"}): "a coast-down (`brake` at brake=0.001: a spin drag remains, "
    "a torque loss vanishes) against a hard acceleration or a climb",
    frozenset({"airspeed", "load"}): "a coast-down from high speed against one from low "
    "speed (drag falls with the square of the speed, a rolling resistance does not)",
    frozenset({"airspeed", "spin"}): "coast-downs from two speeds (drag grows with the "
    "square of the speed, a Coulomb spin drag not at all)",
    frozenset({"mass", "load"}): "an acceleration and a braking run (a mass resists both, a "
    "rolling resistance only the first)",
}


def advice(effects: list[str]) -> list[str]:
    """What to run to tell apart the kinds of dependence of ``effects`` (module docstring)."""
    kinds = {e: DEPENDS_ON.get(e, e) for e in effects}
    out = []
    for a, b in itertools.combinations(effects, 2):
        how = TELLS_APART.get(frozenset({kinds[a], kinds[b]}))
        if how is not None:
            out.append(f"{a} ({kinds[a]}) vs {b} ({kinds[b]}): {how}")
    return out
