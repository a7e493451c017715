"""A whole study: expand and check its runs, run the unfinished ones on a backend, then write
the table, the plots and the report. Run it again and it picks up where it stopped."""

from __future__ import annotations

import os
import time
from pathlib import Path
from typing import Any

import pandas as pd

from skidsteer_env.io import write_json
from skidsteer_env.study.backends import (
    LocalBackend,
    RayBackend,
    StudyError,
    Task,
    make_backend,
)
from skidsteer_env.study.plan import Plan, Run, expand
from skidsteer_env.study.plots import write_plots
from skidsteer_env.study.progress import Progress
from skidsteer_env.study.report import write_report
from skidsteer_env.study.runner import execute
from skidsteer_env.study.schema import Study, load_study
from skidsteer_env.study.store import RunStore
from skidsteer_env.study.table import build_table, write_table


def default_out(study: Study) -> Path:
    """Where a study writes when no folder is given: ``runs/<study name>``."""
    return Path("runs") / study.name


def run(
    study: str | os.PathLike | dict | Study,
    backend: str = "local",
    jobs: int | None = None,
    out: str | os.PathLike | None = None,
    address: str | None = None,
    limit: int | None = None,
    retry_failed: bool = False,
    progress: bool = True,
) -> pd.DataFrame:
    """Run a study (a YAML path, a mapping or a Study) and return its results table.

    ``backend`` ``local`` (a pool of ``jobs`` processes, default one per core) or ``ray``
    (``address`` ``auto`` joins a running cluster; none starts a local Ray of ``jobs`` CPUs).
    Runs finished in ``out`` (default ``runs/<name>``) are skipped, failed ones too unless
    ``retry_failed``; ``limit`` runs only the first N runs of the design. The table has one row
    per finished run: ``run_id``, the factors, the metrics, ``status``, ``error``.
    """
    t0 = time.perf_counter()
    plan = expand(load_study(study))
    if limit is not None and limit < 1:
        raise StudyError(f"--limit must be >= 1, got {limit}")
    executor = make_backend(backend, jobs, address)
    store = RunStore(out if out is not None else default_out(plan.study))
    if any(store.result(r.id) for r in plan.runs):
        build_table(plan, store)  # a metric no stored run has stops here, before running
    todo = [r for r in plan.runs[:limit] if not store.finished(r.id, retry_failed)]
    store.write_plan(plan)
    timing = {
        "backend": backend,
        "workers": getattr(executor, "jobs", None) or "cluster",
        "expand_s": time.perf_counter() - t0,
    }
    timing |= _execute(plan, store, executor, todo, progress)
    return _finish(plan, store, timing, t0)


def _execute(
    plan: Plan,
    store: RunStore,
    executor: LocalBackend | RayBackend,
    todo: list[Run],
    progress: bool,
) -> dict[str, Any]:
    """Run ``todo``, writing each record as it arrives; timing of this phase."""
    todo_ids = {r.id for r in todo}
    earlier = [store.result(r.id) for r in plan.runs if r.id not in todo_ids]
    earlier = [r for r in earlier if r is not None]
    failed = sum(r["status"] != "ok" for r in earlier)
    bar = Progress(plan.study.name, len(earlier) + len(todo), len(earlier), failed, progress)
    for r in todo:
        store.write_spec(r)
    start_wall, start = time.time(), time.perf_counter()
    records = map_records(executor, [r.spec for r in todo], store, bar)
    return {
        "runs_this_session": len(records),
        "failed_this_session": sum(r["status"] != "ok" for r in records),
        "execute_s": time.perf_counter() - start,
        "execute_started_at": start_wall,
        "execute_ended_at": time.time(),
        "run_s_sum": sum(r["run_s"] for r in records),
    }


def map_records(backend: LocalBackend | RayBackend, specs: list[dict[str, Any]], store: RunStore,
                bar: Progress, task: Task = execute) -> list[dict[str, Any]]:  # fmt: skip
    """Run ``task`` on ``specs``, each record written to ``store`` and shown on ``bar`` as it
    arrives (the bar closed whatever happens): this session's records."""
    records: list[dict[str, Any]] = []

    def on_record(record: dict[str, Any]) -> None:
        store.write_record(record)
        records.append(record)
        bar.update(record)

    try:
        if specs:
            backend.map(specs, on_record, task)
    finally:
        bar.close()
    return records


def _finish(plan: Plan, store: RunStore, timing: dict[str, Any], t0: float) -> pd.DataFrame:
    """Table, plots, report and ``timing.json``; the table."""
    t = time.perf_counter()
    table = build_table(plan, store)
    write_table(table, store.root)
    timing["table_s"] = time.perf_counter() - t
    t = time.perf_counter()
    plots = write_plots(table, plan.study, store.root)
    timing["plots_s"] = time.perf_counter() - t
    timing["wall_s"] = time.perf_counter() - t0
    write_report(table, plan, store.root, plots, timing)
    write_json(store.root / "timing.json", timing)
    return table
