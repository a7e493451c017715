"""Measured data a test engineer can trust, on field tests made outside the project
(:mod:`fieldlab`: hidden effects as external forces, a payload body on a fixed constraint):
compare's headline sits at the noise floor for a clean twin and moves with a hidden effect;
calibrate's interval holds the truth or says the model cannot represent the data."""

from __future__ import annotations

from pathlib import Path

import pytest
from fieldlab import make_field_test

from skidsteer_env.measured.compare import compare
from skidsteer_env.measured.replay import replay
from skidsteer_env.measured.spec import load_test

ACCEL_S = 6.0  # the accel-coast's ramp, hold and the first second of its coast


def _compared(folder: Path):
    test = load_test(folder)
    return compare(test, replay(test), iso=False)


@pytest.fixture(scope="module")
def accel(tmp_path_factory) -> dict[str, Path]:
    root = tmp_path_factory.mktemp("field")
    hidden = {"clean": {}, "rolling": {"rolling_resistance": 0.03}}
    return {
        k: make_field_test(root / k, "accel_coast", h, seed=11, duration_s=ACCEL_S)
        for k, h in hidden.items()
    }


def test_a_clean_twin_sits_at_the_noise_floor(accel):
    c = _compared(accel["clean"])
    assert c.chi2 == pytest.approx(c.chi2_floor, rel=0.2)
    assert c.chi2_floor == pytest.approx(1.0, rel=0.05)  # the loggers' noise is far above q
    worst = c.worst_first()[0][1]
    assert worst.chi2 < 10.0  # no channel far off: the start pose came from the data


def test_a_hidden_rolling_resistance_moves_the_headline(accel):
    clean, rolling = _compared(accel["clean"]), _compared(accel["rolling"])
    assert rolling.chi2 >= 2.0 * clean.chi2
    worst = [n for n, m in rolling.worst_first()[:6] if m.significant]
    assert any(n.startswith(("motor_", "x_m", "vx_m_s", "ax_")) for n in worst)
