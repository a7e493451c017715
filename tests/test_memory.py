"""Resets cost no memory: new procedural courses (a new ground each reset) and mass
randomisation (a new vehicle each reset) must not grow the process (PyBullet never frees a
shape: before the ground tile, every procedural course leaked ~125 MB)."""

from __future__ import annotations

import pytest

from skidsteer_env.perf_memory import reset_growth

RESETS = 300
MAX_GROWTH_MB = 20.0


@pytest.mark.slow("hundreds of resets to see memory growth above noise")
def test_procedural_course_resets_do_not_grow_memory():
    """At the training setting's 300 m (the heap's fragmentation shows with arrays of that size:
    it grew 123 MB over 300 resets before the heap was trimmed at a new course)."""
    figures = reset_growth(RESETS, course="random")
    assert figures["growth_mb"] < MAX_GROWTH_MB, figures


@pytest.mark.slow("hundreds of resets to see memory growth above noise")
def test_mass_randomised_resets_do_not_grow_memory():
    """A new vehicle every reset (and a new course, kept short for time)."""
    options = {"random_length": 60.0, "randomise": {"mass": 0.1, "cg_height": 0.05}}
    figures = reset_growth(RESETS, course="random", **options)
    assert figures["growth_mb"] < MAX_GROWTH_MB, figures


@pytest.mark.slow("the largest course built in a fresh process")
def test_course_worlds_are_lean():
    """The largest course in a fresh process: memory per environment under 600 MB (its first
    reset time is a benchmark figure, `skidsteer perf --memory`, not asserted here: timings on
    a shared machine swing by more than the margin)."""
    from skidsteer_env.perf_memory import measure_course

    figures = measure_course("churchville-b")
    assert figures["env_rss_mb"] < 600.0, figures
