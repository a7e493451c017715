"""Towed rolling resistance of the vehicle on every soil of the library, against the soil model.

The measurement: the prototype without its power system (``power: null``: no motor drag, no
reflected rotor inertia) coasts on a flat plane of one soil with zero wheel torque. Over the
stretch it rolls at more than 1.5 m/s (above the speed fades of rolling and soil resistance, 0.1
and 0.3 m/s), the work taken by the tire account of the energy ledger (everything the tires
take: the on-road rolling-resistance lever, soil compaction and bulldozing, shear, tread and
radial damping) over the distance and the wheel loads gives the vehicle's equivalent towed
coefficient ``f = loss / (sum of wheel loads x distance)`` -- the force that would tow it at a
constant speed, over its weight. Air drag is booked under its own account and so left out.

The reference, by soil kind:

* **Hard soils** (asphalt, concrete, Belgian block, gravel): the library's
  ``rolling_resistance``. On hard ground it is the model: the tire's own coefficient (its value
  on the reference surface, asphalt) scaled by the soil's coefficient over asphalt's
  (:mod:`skidsteer_env.terrain.ground`), as a shift of the contact point; nothing else dissipates
  in steady rolling.
* **Deformable soils**: the terramechanics model's towed motion resistance
  (:func:`~skidsteer_env.terrain.terramechanics.towed_motion_resistance`: Bekker compaction and
  bulldozing of the Wong-Reece / Wong flattened-tire model at the slip of zero axle torque), at
  each wheel's measured load, plus the tire's own flexing loss, its rolling-resistance
  coefficient (Wong, Theory of Ground Vehicles, pneumatic tires on deformable terrain: motion
  resistance = compaction + bulldozing + tire flexing; the soil model leaves the flexing out,
  the tire deflects on soil by the same radial spring as on a road). The library's
  ``rolling_resistance`` of a deformable soil is not the reference: it is a generic handbook or
  assumed value (Carvill's "sand 0.1-0.2", "medium-hard soil 0.08"; "assumption" for the
  clays and snows) that the simulator never uses (it applies to on-road tire curves only), and
  the soil model gives 0.02 to 0.36 against it for this tire, which the model, not the handbook,
  decides.

On the firm WES clays (lean clay n = 0.2, heavy clay n = 0.13, c = 69 kPa) the prototype's tire
at 120 + 30 kPa flattens (Wong's critical pressure under a rigid wheel of its size is ~760 kPa)
and the Bekker sinkage under 150 kPa is 4e-6 m and 1e-8 m: the soil model's resistance is ~0
there, and before the tire's flexing loss was kept on soft soil the vehicle lost nothing at all
(coefficient 0.0000, where every other surface costs at least the tire's 0.015). Tolerance: 10%
of the reference (the issue's); the vehicle is within 1% on every soil.
"""

from __future__ import annotations

import numpy as np
import pytest

from skidsteer_env.config.vehicle import TireConfig
from skidsteer_env.sim import Simulator
from skidsteer_env.terrain.soils import SoilArrays, get_soil, load_soils
from skidsteer_env.terrain.terramechanics import towed_motion_resistance
from skidsteer_env.vehicle.drive import DriveCommand
from skidsteer_env.wheels import WHEELS

START_SPEED_M_S = 8.0
"""Coast-down start (m/s); 1 s is left for the wheels to sink in before the measurement."""
MIN_SPEED_M_S = 1.5
"""The measurement ends below this speed (tanh(1.5/0.3) = 0.9999: no fade left)."""
TOLERANCE = 0.10
J_PER_KWH = 3.6e6


def towed_coefficient(soil: str) -> tuple[float, np.ndarray]:
    """The vehicle's equivalent towed coefficient (-) on a flat plane of ``soil`` and its
    distance-weighted mean wheel loads (N, per wheel)."""
    with Simulator("prototype", terrain=soil, overrides={"power": None}) as sim:
        sim.reset(speed=START_SPEED_M_S)
        zero = DriveCommand.sides(0.0, 0.0)
        sim.run(1.0, zero)
        sim.start_recording()
        sim.run(10.0, zero, stop=lambda s: s.state.speed < MIN_SPEED_M_S)
        sig = sim.signals()
        loss_j = sim.energy()["losses_kwh"]["tires"] * J_PER_KWH
    dx = np.gradient(sig["x_m"])
    loads = np.array([np.sum(sig[f"wheel_{w}_fz_n"] * dx) for w in WHEELS.names]) / np.sum(dx)
    distance = sig["x_m"][-1] - sig["x_m"][0]
    assert distance > 2.0, f"{soil}: coasted only {distance:.2f} m"
    return loss_j / (loads.sum() * distance), loads


def reference_coefficient(soil: str, loads: np.ndarray, tire: TireConfig) -> float:
    """The soil model's towed coefficient (-) for ``tire`` at the wheel loads ``loads`` (N)."""
    cfg = get_soil(soil)
    if not cfg.deformable:
        asphalt = get_soil("asphalt").rolling_resistance
        return tire.rolling_resistance * cfg.rolling_resistance / asphalt
    arrays = SoilArrays.uniform(cfg, len(loads))
    pressure = tire.inflation_pressure + tire.carcass_pressure
    soil_n, _ = towed_motion_resistance(arrays, loads, tire.radius, tire.width, pressure, False)
    return float(soil_n.sum() / loads.sum()) + tire.rolling_resistance


@pytest.mark.parametrize("soil", sorted(load_soils()))
def test_towed_rolling_resistance_matches_the_soil_model(soil, prototype):
    measured, loads = towed_coefficient(soil)
    reference = reference_coefficient(soil, loads, prototype.tire)
    assert reference > 0.005  # every surface costs at least the tire's flexing
    assert measured == pytest.approx(reference, rel=TOLERANCE), (
        f"{soil}: towed coefficient {measured:.4f}, soil model {reference:.4f}"
    )


def test_the_hard_soil_references_are_the_library_values(prototype):
    """For the prototype (tire 0.015 = asphalt 0.015) the hard-soil reference is the library's
    coefficient itself: the test above checks the library number, not a derived one."""
    for name, cfg in load_soils().items():
        if not cfg.deformable:
            ref = reference_coefficient(name, np.full(6, 15000.0), prototype.tire)
            assert ref == pytest.approx(cfg.rolling_resistance, rel=1e-12)
