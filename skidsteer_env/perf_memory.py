"""``skidsteer perf --memory``: what one environment costs in memory and start-up time, per course,
and how much memory resets add.

Each course is measured in fresh Python processes, as a vector-env worker pays it: the resident
memory (RSS) after the imports; the time to make ``SkidSteer/CourseFollowing-v0`` on the course
and reset it the first time (course file read, terrain built or read from the disk cache,
simulator built), once with an empty terrain cache (the very first build) and once with the
cache that run left; RSS after :data:`STEPS` steps (the memory per environment) and the peak
RSS (VmHWM) reached on the way. The measurement uses a temporary cache folder, never the
user's.
:func:`reset_growth` measures, in the calling process, the RSS growth over many resets (the leak
test of ``tests/test_memory.py``).

RSS is read as :mod:`skidsteer_env.memory` reads it.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
import time
from collections.abc import Sequence
from typing import Any

import numpy as np

from skidsteer_env.memory import peak_mb, rss_mb

STEPS = 100
CHILD_TIMEOUT_S = 600.0


def course_figures(course: str, steps: int = STEPS) -> dict[str, Any]:
    """Memory and start-up figures of one environment on ``course`` (run in a fresh process)."""
    import gymnasium as gym

    import skidsteer_env.envs.course_following  # noqa: F401  (what every worker imports)
    from skidsteer_env.envs import ENV_ID

    base = rss_mb()
    start = time.perf_counter()
    env = gym.make(ENV_ID, course=course)
    env.reset(seed=0)
    first_reset = time.perf_counter() - start
    action = np.array([0.3, 0.3], dtype=np.float32)
    for _ in range(steps):
        _, _, terminated, truncated, _ = env.step(action)
        if terminated or truncated:
            env.reset()
    start = time.perf_counter()
    env.reset(seed=1)
    again = time.perf_counter() - start
    figures = {
        "course": course,
        "import_rss_mb": base,
        "first_reset_s": first_reset,
        "reset_s": again,
        "env_rss_mb": rss_mb(),
        "peak_rss_mb": peak_mb(),
    }
    env.close()
    return figures


def _child(course: str, cache: str) -> dict[str, Any]:
    """:func:`course_figures` in a fresh Python process using the terrain cache ``cache``."""
    from skidsteer_env.courses.cache import ENV_VAR

    code = "import json, sys; from skidsteer_env.perf_memory import course_figures; "
    code += "print(json.dumps(course_figures(sys.argv[1])))"
    done = subprocess.run(
        [sys.executable, "-c", code, course], capture_output=True, text=True,
        timeout=CHILD_TIMEOUT_S, check=False, env=os.environ | {ENV_VAR: cache},
    )  # fmt: skip
    if done.returncode != 0:
        raise RuntimeError(f"measuring {course} failed:\n{done.stderr.strip()}")
    return json.loads(done.stdout.strip().splitlines()[-1])


def measure_course(course: str) -> dict[str, Any]:
    """The figures of ``course``: a first process with an empty terrain cache
    (``first_build_s``: its first reset), then one reading that cache (the rest)."""
    with tempfile.TemporaryDirectory(prefix="skidsteer-perf-cache-") as cache:
        cold = _child(course, cache)
        warm = _child(course, cache)
    return warm | {
        "first_build_s": cold["first_reset_s"],
        "first_build_peak_mb": cold["peak_rss_mb"],
    }


def measure_courses(courses: Sequence[str], progress: bool = False) -> list[dict[str, Any]]:
    """:func:`measure_course` for each course, one after the other (``progress``: on stderr)."""
    rows = []
    for course in courses:
        if progress:
            print(f"measuring {course} ...", file=sys.stderr, flush=True)
        rows.append(measure_course(course))
    return rows


def markdown(rows: list[dict[str, Any]]) -> str:
    """The figures as a table, a row per course."""
    head = ("course", "memory per env MB", "peak, very first build MB", "first reset s",
            "very first build s", "later reset s", "after imports MB")  # fmt: skip
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for r in rows:
        cells = (r["course"], _mb(r["env_rss_mb"]), _mb(r["first_build_peak_mb"]),
                 f"{r['first_reset_s']:.2f}", f"{r['first_build_s']:.2f}", f"{r['reset_s']:.2f}",
                 _mb(r["import_rss_mb"]))  # fmt: skip
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def _mb(value: float | None) -> str:
    return "-" if value is None else f"{value:.0f}"


def reset_growth(resets: int, warmup: int = 20, **env_kwargs: Any) -> dict[str, float]:
    """RSS growth (MB) over ``resets`` resets (with one step each) of an environment made with
    ``env_kwargs``, after ``warmup`` resets (which fill the bounded caches: soil tables for the
    soils met, compiled kernels); also the seconds per reset."""
    import gc

    import gymnasium as gym

    from skidsteer_env.envs import ENV_ID

    env = gym.make(ENV_ID, **env_kwargs)
    action = np.zeros(env.action_space.shape, dtype=np.float32)
    for seed in range(warmup):
        env.reset(seed=seed)
        env.step(action)
    gc.collect()
    before = rss_mb()
    start = time.perf_counter()
    for seed in range(warmup, warmup + resets):
        env.reset(seed=seed)
        env.step(action)
    elapsed = time.perf_counter() - start
    gc.collect()
    after = rss_mb()
    env.close()
    return {
        "rss_before_mb": before,
        "rss_after_mb": after,
        "growth_mb": after - before,
        "seconds_per_reset": elapsed / max(resets, 1),
    }
