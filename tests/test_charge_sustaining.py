"""The SOC-feedback power follower (``management.strategy: soc-follower``, the default): its
rules, its closed loop on the power system alone, and the two whole-vehicle goals of the issue
"Validation against the paper": charge-sustaining on the whole of perryman-1-outer (the SOC at
the end inside the strategy's band, and never below it) and the paper's lane change (engine
under 10 kW during the S after the run-up, Sec. 3.2).

Thresholds come from the configuration (band, fractions, time constants) or the paper, never
from a run of this model.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from skidsteer_env.config.base import with_overrides
from skidsteer_env.config.power import PowerConfig, load_power_config
from skidsteer_env.errors import ConfigError
from skidsteer_env.power.management import PowerManager
from skidsteer_env.power.system import PowerSystem
from skidsteer_env.scenarios import ScenarioOptions, run_scenario
from skidsteer_env.scenarios.course_run import run_course
from skidsteer_env.scenarios.lane_change import RUN_UP_M

N = 6
PEAK = 57e3  # W, a genset of this vehicle's class
ENERGY = 52e6  # J per unit SOC, this vehicle's pack class


@pytest.fixture(scope="module")
def cfg() -> PowerConfig:
    return load_power_config()


def manager(cfg: PowerConfig, **settings) -> PowerManager:
    """A soc-follower manager with ``soc_follower.<key>`` overrides."""
    c = with_overrides(cfg, {f"management.soc_follower.{k}": v for k, v in settings.items()})
    return PowerManager(c.management, peak_power_w=PEAK, best_power_w=30e3, energy_per_soc_j=ENERGY)


def test_the_default_strategy_is_the_soc_follower_with_its_own_band(cfg: PowerConfig) -> None:
    mc = cfg.management
    f = mc.soc_follower
    assert mc.strategy == "soc-follower"
    assert mc.band == (f.soc_low, f.soc_high) and mc.target_soc == f.target_soc
    assert f.soc_low < cfg.battery.initial_soc <= f.soc_high
    old = with_overrides(cfg, {"management.strategy": "power-follower"}).management
    assert old.band == (mc.soc_low, mc.soc_high)  # the ADVISOR strategies keep theirs


def test_filter_is_a_first_order_lag_of_the_bus_power(cfg: PowerConfig) -> None:
    pm = manager(cfg)
    tau = cfg.management.soc_follower.demand_time_constant_s
    dt = 0.5
    for _ in range(int(tau / dt)):
        pm.update(20e3, pm.soc_target, True, dt, bus_power_w=20e3)
    assert pm.filtered_w == pytest.approx(20e3 * (1.0 - math.exp(-1.0)), rel=1e-9)
    assert pm.soc_gain_w == pytest.approx(ENERGY / cfg.management.soc_follower.soc_time_constant_s)


def test_goal_is_filtered_power_plus_soc_feedback_with_start_stop_hysteresis(cfg):
    f = cfg.management.soc_follower
    pm = manager(cfg, demand_time_constant_s=1.0)  # a fast filter: the goal settles in seconds
    dt = 0.05
    p_start, p_stop = f.start_power_fraction * PEAK, f.stop_power_fraction * PEAK

    def run(bus_w: float, soc: float, seconds: float) -> np.ndarray:
        n = int(seconds / dt)
        return np.array([pm.update(bus_w, soc, True, dt, bus_power_w=bus_w) for _ in range(n)])

    target = f.target_soc
    run(0.5 * (p_start + p_stop), target, 20.0)
    assert not pm.on  # between the thresholds, off: stays off
    cmd = run(1.1 * p_start, target, 40.0)
    assert pm.on and cmd[-1] == pytest.approx(1.1 * p_start, rel=1e-6)
    cmd = run(0.5 * (p_start + p_stop), target, 40.0)
    assert pm.on and cmd[-1] == pytest.approx(0.5 * (p_start + p_stop), rel=1e-6)  # on: stays
    soc = target - 0.02  # SOC below the target: the feedback adds K x 0.02
    cmd = run(20e3, soc, 40.0)
    assert cmd[-1] == pytest.approx(20e3 + pm.soc_gain_w * 0.02, rel=1e-6)
    cmd = run(0.5 * p_stop, target, 60.0)
    assert not pm.on and cmd[-1] == 0.0  # below the stop threshold: ramps down and stops
    run(1.1 * p_start, f.soc_high + 0.01, 60.0)
    assert not pm.on  # above the band: never on


def test_charge_request_latches_below_the_band_and_releases_at_the_target(cfg):
    f = cfg.management.soc_follower
    pm = manager(cfg)
    dt = 0.1
    low = f.soc_low + f.derate_band
    for soc in (low - 0.001, low + 0.01, f.target_soc - 0.001):
        for _ in range(400):
            cmd = pm.update(0.0, soc, True, dt)
        assert pm.on and pm.charging and cmd == pytest.approx(PEAK)  # genset at its peak
    pm.update(0.0, f.target_soc, True, dt)
    assert not pm.charging
    assert pm.discharge_factor(f.soc_low) == 0.0
    assert pm.discharge_factor(f.soc_low + 0.5 * f.derate_band) == pytest.approx(0.5)
    assert pm.discharge_factor(low) == pytest.approx(1.0) and pm.discharge_factor(1.0) == 1.0


def test_old_strategies_have_no_traction_derate(cfg: PowerConfig) -> None:
    for strategy in ("thermostat", "power-follower"):
        mc = with_overrides(cfg, {"management.strategy": strategy}).management
        pm = PowerManager(mc, peak_power_w=PEAK, best_power_w=30e3)
        assert pm.discharge_factor(0.0) == 1.0


def test_bad_settings_are_refused_naming_the_key(cfg: PowerConfig) -> None:
    for key, value, named in [
        ("soc_low", 0.7, "soc_high"),
        ("start_power_fraction", 0.1, "start_power_fraction"),
        ("derate_band", 0.2, "derate_band"),
        ("demand_time_constant_s", 0.0, "demand_time_constant_s"),
        ("soc_target", 0.65, "soc_target"),
    ]:
        with pytest.raises(ConfigError) as err:
            with_overrides(cfg, {f"management.soc_follower.{key}": value})
        assert f"soc_follower.{named}" in str(err.value)
    with pytest.raises(ValueError, match="energy per unit SOC"):
        PowerManager(cfg.management, peak_power_w=PEAK, best_power_w=30e3)


def linear_dip(step_w: float, energy_j: float, tau: float, tau_soc: float) -> float:
    """Deepest SOC error of the linearised loop after a demand step (management.py)."""
    t = math.log(tau / tau_soc) * tau * tau_soc / (tau - tau_soc)
    return (
        step_w
        / energy_j
        * tau
        * tau_soc
        / (tau - tau_soc)
        * (math.exp(-t / tau) - math.exp(-t / tau_soc))
    )


def test_soc_returns_to_the_target_after_a_demand_step_without_overshoot(cfg: PowerConfig):
    """The power system alone under a constant drive (constant wheel torque and speed): the
    battery covers the step, the SOC dips, then comes back to the target from below without
    overshoot (two real poles). The dip is the linearised loop's, deepened by the genset's start
    threshold (it runs only once the goal reaches the start power) and its ramp."""
    ps = PowerSystem(cfg)
    f = cfg.management.soc_follower
    ps.reset(soc=f.target_soc)
    w = np.full(N, 30.0)  # wheel speed, rad/s
    torque = np.full(N, 65.0)  # N m at the wheel: ~20 kW at the bus, a third of the peak
    dt = 0.5
    soc, bus = [], []
    for _ in range(int(8 * f.demand_time_constant_s / dt)):
        ps.step(torque, w, dt)
        soc.append(ps.battery.soc)
        bus.append(ps.signals()["bus_power_w"])
    soc = np.array(soc)
    e = ps.battery.energy_per_soc_j(f.target_soc)
    dip = linear_dip(np.mean(bus), e, f.demand_time_constant_s, f.soc_time_constant_s)
    depth = f.target_soc - soc.min()
    assert dip < depth < 2.0 * dip
    assert soc.min() > f.soc_low + f.derate_band  # no charge request, no derate
    assert not ps.manager.charging
    assert soc.max() <= f.target_soc + 1e-9  # no overshoot past the target
    assert f.target_soc - soc[-1] < 0.1 * depth  # settled back


def test_half_the_genset_peak_dips_the_soc_by_the_free_zone(cfg: PowerConfig) -> None:
    """The reason for soc_time_constant_s (default.yaml): a sustained step of half the genset's
    peak dips the linearised SOC loop by the free zone between target and charge request."""
    f = cfg.management.soc_follower
    ps = PowerSystem(cfg)
    e = ps.battery.energy_per_soc_j(f.target_soc)
    tau, tau_soc = f.demand_time_constant_s, f.soc_time_constant_s
    dip = linear_dip(0.5 * ps.manager.peak_power_w, e, tau, tau_soc)
    assert dip == pytest.approx(f.target_soc - f.soc_low - f.derate_band, rel=0.05)


def test_a_drive_above_the_genset_peak_is_held_at_the_band_floor(cfg: PowerConfig) -> None:
    """Asked for twice the genset's peak for long, the drive gets the genset's power once the SOC
    reaches the band floor: the SOC never leaves the band."""
    ps = PowerSystem(cfg)
    f = cfg.management.soc_follower
    ps.reset(soc=f.target_soc)
    w = np.full(N, 30.0)
    dt = 0.2
    socs, bus = [], []
    for _ in range(int(900 / dt)):
        ps.step(np.full(N, 1500.0), w, dt)  # ~6 x 31 kW x 1500/650: about 2 x peak
        socs.append(ps.battery.soc)
        bus.append(ps.signals()["bus_power_w"])
    socs = np.array(socs)
    assert socs.min() >= f.soc_low - 1e-4
    assert socs[-1] < f.soc_low + f.derate_band  # it did reach the floor
    gen = ps.signals()["generator_power_w"]
    assert gen == pytest.approx(ps.manager.peak_power_w, rel=0.03)  # genset at its peak
    assert np.mean(bus[-500:]) == pytest.approx(gen, rel=0.05)  # the drive gets the genset's


# --------------------------------------------------------------------------------------------
# the whole vehicle


@pytest.mark.slow("a whole course driven")
def test_charge_sustaining_on_the_whole_of_perryman_1_outer() -> None:
    """The course that drained the old default (power-follower) to SOC 0.05, power-limited at
    the battery's own floor: now it completes with the SOC inside the band all the way."""
    result = run_course("perryman-1-outer", ScenarioOptions())
    s, soc = result.summary, result.signals["soc"]
    low, high = load_power_config().management.band
    assert s["completed"], s["reason"]
    assert low <= s["soc_end"] <= high
    assert np.nanmin(soc) >= low - 1e-3 and np.nanmax(soc) <= high + 1e-3


def test_lane_change_engine_power_during_the_s_is_below_the_papers_10_kw() -> None:
    """Paper Sec. 3.2: after the run-up (up to 150 kW), the S takes "<10kW from the engine";
    the battery covers the run-up, the genset's filtered goal stays below its start power."""
    result = run_scenario("lane-change", ScenarioOptions())
    s, sig = result.summary, result.signals
    assert s["completed"], s["reason"]
    assert s["engine_power_kw_maneuver"] < 10.0
    during = (sig["x_m"] >= RUN_UP_M - 20.0) & (sig["x_m"] <= RUN_UP_M + 100.0)
    assert np.nanmax(sig["engine_power_w"][during]) < 10e3
