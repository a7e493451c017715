"""The single-wheel drawbar pull against an independent Wong-Reece integration.

The project's wheel-soil model (:mod:`skidsteer_env.terrain.terramechanics`) uses Shibly's
piecewise-linear stress profiles in closed form. Here the original distributions are integrated
numerically, written from the sources and not from the project's code:

* Wong, J.Y. and Reece, A.R., "Prediction of rigid wheel performance based on the analysis of
  soil-wheel stresses, Part I", J. Terramechanics 4(1), 81-98 (1967): normal stress
  ``sigma = k r^n (cos t - cos t_1)^n`` ahead of the angle of maximum stress
  ``t_m = (c1 + c2 i) t_1`` (c1 = 0.43, c2 = 0.32 in Wong's worked examples), and behind it
  the same curve with the angle mapped linearly, ``t* = t_1 - (t / t_m)(t_1 - t_m)``
  (rear angle ``t_2 = 0``), ``k = k_c/b + k_phi``.
* Shear stress (Janosi and Hanamoto 1961; Wong, *Theory of Ground Vehicles*, 4th ed., ch. 2,
  eq. 2.56-2.66): ``tau = (c + sigma tan phi)(1 - exp(-j/K))``,
  ``j = r[(t_1 - t) - (1 - i)(sin t_1 - sin t)]``.
* Equilibrium (Wong ch. 2): ``W = r b Int(sigma cos t + tau sin t)``, drawbar pull
  ``DP = r b Int(tau cos t - sigma sin t)``, entry angle solved from ``W = load``.

Bulldozing is not part of the stress integrals: the project's bulldozing term is added back
before comparing, so the check is of the stress model alone. Criterion (issue 31): within 10%
of the wheel load at every slip, on two soils of different sinkage exponent.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import quad
from scipy.optimize import brentq

from skidsteer_env.scenarios.wheel_rig import run_wheel_rig
from skidsteer_env.terrain.soils import SoilArrays, get_soil
from skidsteer_env.terrain.terramechanics import wheel_soil_forces

RADIUS_M, WIDTH_M = 0.5, 0.35  # the prototype's tire
LOAD_N = 9000.0 * 9.81 / 6.0  # its static wheel load
SLIPS = np.array([0.02, 0.05, 0.1, 0.2, 0.3, 0.5, 0.7, 0.9])


def _stresses(t: float, t1: float, slip: float, soil) -> tuple[float, float]:
    """Wong-Reece normal and Janosi-Hanamoto shear stress at angle ``t`` (Pa)."""
    k = soil.k_c / WIDTH_M + soil.k_phi
    tm = (0.43 + 0.32 * slip) * t1
    t_eq = t if t >= tm else t1 - t / tm * (t1 - tm)
    sigma = k * RADIUS_M**soil.n * max(np.cos(t_eq) - np.cos(t1), 0.0) ** soil.n
    j = RADIUS_M * ((t1 - t) - (1.0 - slip) * (np.sin(t1) - np.sin(t)))
    tau = (soil.c + sigma * np.tan(np.radians(soil.phi_deg))) * (1.0 - np.exp(-j / soil.K))
    return sigma, tau


def _integral(f, t1: float, slip: float, soil) -> float:
    """``r b`` times the integral of ``f(sigma, tau, t)`` over the contact arc [0, t_1]."""
    tm = (0.43 + 0.32 * slip) * t1
    g = lambda t: f(*_stresses(t, t1, slip, soil), t)  # noqa: E731
    return RADIUS_M * WIDTH_M * (quad(g, 0.0, tm, limit=200)[0] + quad(g, tm, t1, limit=200)[0])


def wong_reece_drawbar_pull(soil, slip: float) -> float:
    """Drawbar pull of a rigid wheel (N) at ``slip`` under :data:`LOAD_N`, integrated."""

    def load(t1: float) -> float:
        return _integral(lambda s, tau, t: s * np.cos(t) + tau * np.sin(t), t1, slip, soil)

    t1 = brentq(lambda x: load(x) - LOAD_N, 1e-4, 1.4, xtol=1e-10)
    return _integral(lambda s, tau, t: tau * np.cos(t) - s * np.sin(t), t1, slip, soil)


@pytest.mark.parametrize("soil_name", ["sandy-loam", "clay"])
def test_wheel_rig_drawbar_pull_agrees_with_a_numerical_wong_reece_integration(soil_name):
    soil = get_soil(soil_name)
    rig = run_wheel_rig(soil, soil_name, LOAD_N, RADIUS_M, WIDTH_M, 0.0, True, None, SLIPS)
    bulldozing = wheel_soil_forces(
        SoilArrays.uniform(soil, SLIPS.size), LOAD_N, SLIPS, 0.0, RADIUS_M, WIDTH_M, 0.0, True
    ).bulldozing_n
    ours = (np.asarray(rig["drawbar_pull_n"]) + bulldozing) / LOAD_N
    reference = np.array([wong_reece_drawbar_pull(soil, s) for s in SLIPS]) / LOAD_N
    assert np.max(np.abs(ours - reference)) < 0.10, (ours.round(3), reference.round(3))
    # the reference itself is physical: pull grows with slip at small slip
    assert reference[3] > reference[0]
