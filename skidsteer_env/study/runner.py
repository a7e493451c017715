"""One run, in a worker process: a plain-data spec in, a plain-data record out.

The worker builds its own Simulator (its own PyBullet DIRECT client) from the spec alone: the
vehicle comes as validated data, so no study or vehicle file is read on the worker (a course
given as a file path must exist at that path on every node). Any exception of the run is caught
and returned in the record (type, message, traceback): a failing run never stops a study.
Nothing here imports the simulator at module level, so a Ray task imports it inside the task.
"""

from __future__ import annotations

import os
import socket
import time
import traceback
from collections.abc import Callable
from typing import Any

Simulate = Callable[[dict[str, Any]], tuple[dict[str, Any], dict[str, Any]]]


def execute(spec: dict[str, Any], simulate_fn: Simulate | None = None) -> dict[str, Any]:
    """Run ``spec`` with ``simulate_fn`` (a module-level function, default :func:`simulate`:
    a course run or maneuver); return ``{id, status, summary, derived, error, started, finished,
    import_s, run_s, host, pid}`` (``status`` ``ok`` or ``failed``; ``started``/``finished``
    wall clock, s since the epoch; ``import_s`` the time to import the simulator, 0 after a
    worker's first run; ``run_s`` the run's own wall time and ``cpu_s`` its CPU time, s)."""
    started = time.time()
    t0, cpu0 = time.perf_counter(), time.process_time()
    record: dict[str, Any] = {"id": spec["id"], "summary": None, "derived": {}, "error": None}
    t1, cpu1 = t0, cpu0
    try:
        _import_simulator()
        t1, cpu1 = time.perf_counter(), time.process_time()
        summary, derived = (simulate_fn or simulate)(spec)
        record |= {"status": "ok", "summary": summary, "derived": derived}
    except Exception as exc:  # a run's failure is data, whatever it is
        record |= {"status": "failed", "error": describe(exc)}
    t2 = time.perf_counter()
    record |= {
        "started": started,
        "finished": started + (t2 - t0),
        "import_s": t1 - t0,
        "run_s": t2 - t1,
        "cpu_s": time.process_time() - cpu1,
        "host": socket.gethostname(),
        "pid": os.getpid(),
    }
    return record


def _import_simulator() -> None:
    """Import what a run needs (once per worker process; the cost is the sweep's, not the
    run's)."""
    import skidsteer_env.scenarios
    import skidsteer_env.scenarios.course_run  # noqa: F401


def simulate(spec: dict[str, Any]) -> tuple[dict[str, Any], dict[str, Any]]:
    """The run's summary and derived metrics, as JSON-able data."""
    from skidsteer_env.config import SimConfig, VehicleConfig, validate
    from skidsteer_env.io import to_jsonable
    from skidsteer_env.scenarios import ScenarioOptions, run_scenario
    from skidsteer_env.scenarios.course_run import run_course
    from skidsteer_env.study.metrics import derived_metrics

    vehicle = validate(VehicleConfig, spec["vehicle"], f"run {spec['id']}")
    options = ScenarioOptions(
        vehicle=vehicle,
        terrain=spec["terrain"],
        sim=validate(SimConfig, spec["sim"], f"run {spec['id']}"),
        params=dict(spec.get("params") or {}),
    )
    if spec["kind"] == "course":
        result = run_course(spec["course"], options, spec["speed"], spec["max_distance"])
    else:
        result = run_scenario(spec["maneuver"], options)
    derived = derived_metrics(result.summary, result.signals, vehicle)
    return to_jsonable(result.summary), to_jsonable(derived)


def describe(exc: BaseException) -> dict[str, str]:
    """Type, message and traceback of an exception, as text."""
    return {
        "type": type(exc).__name__,
        "message": str(exc),
        "traceback": "".join(traceback.format_exception(type(exc), exc, exc.__traceback__)),
    }
