"""Execution backends: where the runs of a study run.

Both hand each worker a plain-data spec (:func:`skidsteer_env.study.runner.execute`) and give
the driver back a plain-data record per run, in completion order; at most as many runs are in
flight as there are workers, so an interrupt or a lost worker touches few runs.

* ``local``: a pool of ``jobs`` processes (``spawn``: each worker a fresh interpreter that
  builds its own PyBullet client; default: the cores this process may use). A worker that dies
  (killed, out of memory, a crash in native code) fails the runs it had in flight; the pool is
  rebuilt for the rest.
* ``ray``: Ray tasks of one CPU each, on a local Ray started for the study (``jobs`` CPUs) or,
  with ``address`` (``auto`` or ``HOST:PORT``), on a running cluster (``jobs`` defaults to its
  CPUs). Every node needs skidsteer-env installed; Ray retries a task whose worker died.
"""

from __future__ import annotations

import collections
import os
import signal
from collections.abc import Callable, Iterable
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from typing import Any

from skidsteer_env.errors import SkidSteerError
from skidsteer_env.study.runner import describe, execute

BACKENDS = ("local", "ray")
OnRecord = Callable[[dict[str, Any]], None]
Task = Callable[[dict[str, Any]], dict[str, Any]]
"""What a worker runs: a module-level function, spec in, record out (default :func:`execute`)."""


class StudyError(SkidSteerError):
    """A study cannot run as asked (a backend missing, a bad option); not a config file."""


def cpu_count() -> int:
    """Cores this process may use."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not on Linux
        return os.cpu_count() or 1


def make_backend(name: str, jobs: int | None = None, address: str | None = None):
    """The backend called ``name`` (``local`` or ``ray``)."""
    if jobs is not None and jobs < 1:
        raise StudyError(f"--jobs must be >= 1, got {jobs}")
    if name == "local":
        if address is not None:
            raise StudyError("--address is for --backend ray")
        return LocalBackend(jobs)
    if name == "ray":
        return RayBackend(jobs, address)
    raise StudyError(f"no backend {name!r} (allowed: {', '.join(BACKENDS)})")


def _failed(spec: dict[str, Any], exc: BaseException, note: str) -> dict[str, Any]:
    error = describe(exc)
    error["message"] = f"{note}: {error['message']}".rstrip(": ")
    return {
        "id": spec["id"],
        "status": "failed",
        "summary": None,
        "derived": {},
        "error": error,
        "started": None,
        "finished": None,
        "import_s": 0.0,
        "run_s": 0.0,
        "cpu_s": 0.0,
        "host": None,
        "pid": None,
    }


def _ignore_sigint() -> None:
    """Worker initialiser: Ctrl-C goes to the driver, which stops the workers."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)


class LocalBackend:
    """A process pool on this machine."""

    name = "local"

    def __init__(self, jobs: int | None = None) -> None:
        self.jobs = jobs or cpu_count()

    def map(
        self, specs: Iterable[dict[str, Any]], on_record: OnRecord, task: Task = execute
    ) -> None:
        """Run ``task`` on every spec; call ``on_record`` in the driver as each finishes."""
        pending = collections.deque(specs)
        while pending:
            self._drain(pending, on_record, task)

    def _drain(self, pending: collections.deque, on_record: OnRecord, task: Task) -> None:
        import multiprocessing

        ctx = multiprocessing.get_context("spawn")
        pool = ProcessPoolExecutor(self.jobs, mp_context=ctx, initializer=_ignore_sigint)
        inflight: dict[Future, dict[str, Any]] = {}
        try:
            while pending or inflight:
                while pending and len(inflight) < self.jobs:
                    spec = pending.popleft()
                    inflight[pool.submit(task, spec)] = spec
                done, _ = wait(inflight, return_when=FIRST_COMPLETED)
                broken = False
                for future in done:
                    record = _outcome(future, inflight.pop(future))
                    broken = record.pop("broken", False) or broken
                    on_record(record)
                if broken:  # every run still in flight died with the pool
                    wait(inflight)
                    for future, spec in inflight.items():
                        on_record(_outcome(future, spec))
                    return
        except BaseException:  # an interrupt (SIGINT, or SIGTERM turned into one by the cli)
            _terminate(pool)
            _keep_finished(inflight, on_record)
            raise
        finally:
            pool.shutdown(wait=True, cancel_futures=True)


def _keep_finished(inflight: dict[Future, dict[str, Any]], on_record: OnRecord) -> None:
    """Record the runs that finished while the interrupt arrived (nothing finished is lost)."""
    for future in list(inflight):
        if future.done() and not future.cancelled() and future.exception() is None:
            inflight.pop(future)
            on_record(future.result())


def _outcome(future: Future, spec: dict[str, Any]) -> dict[str, Any]:
    """The record of a finished future; a failed record if its worker process died."""
    try:
        return future.result()
    except BrokenProcessPool as exc:
        note = "worker process died with this run in flight (rerun with --retry-failed)"
        return _failed(spec, exc, note) | {"broken": True}


def _terminate(pool: ProcessPoolExecutor) -> None:
    """Stop the pool's worker processes now (an interrupt: their runs are abandoned)."""
    for process in list(getattr(pool, "_processes", {}).values()):  # no public API before 3.14
        process.terminate()
    pool.shutdown(wait=False, cancel_futures=True)


class RayBackend:
    """Ray tasks on a local Ray or a cluster."""

    name = "ray"

    def __init__(self, jobs: int | None = None, address: str | None = None) -> None:
        try:
            import ray  # noqa: F401
        except ImportError:
            raise StudyError(
                "the ray backend needs Ray: pip install 'skidsteer-env[ray]' (or pip install "
                "ray), or use --backend local"
            ) from None
        self.jobs, self.address = jobs, address

    def map(
        self, specs: Iterable[dict[str, Any]], on_record: OnRecord, task: Task = execute
    ) -> None:
        """Run ``task`` on every spec as a Ray task; call ``on_record`` as each finishes."""
        import ray

        started_here = not ray.is_initialized()
        if started_here:
            self._init(ray)
        try:
            self._drain(ray, collections.deque(specs), on_record, task)
        finally:
            if started_here:
                ray.shutdown()

    def _init(self, ray) -> None:
        import logging

        options: dict[str, Any] = {"log_to_driver": False, "logging_level": logging.WARNING}
        if self.address is None:
            options |= {"num_cpus": self.jobs or cpu_count(), "include_dashboard": False}
        # "local": a private instance even where another (or a stale record of one) exists
        ray.init(address=self.address or "local", **options)

    def _drain(self, ray, pending: collections.deque, on_record: OnRecord, fn: Task) -> None:
        task = ray.remote(num_cpus=1)(fn)
        window = self.jobs or max(1, int(ray.cluster_resources().get("CPU", 1)))
        inflight: dict[Any, dict[str, Any]] = {}
        try:
            while pending or inflight:
                while pending and len(inflight) < window:
                    spec = pending.popleft()
                    inflight[task.remote(spec)] = spec
                ready, _ = ray.wait(list(inflight), num_returns=1)
                spec = inflight.pop(ready[0])
                try:
                    on_record(ray.get(ready[0]))
                except ray.exceptions.RayError as exc:
                    on_record(_failed(spec, exc, "Ray task failed"))
        except BaseException:
            for ref in inflight:
                ray.cancel(ref, force=True)
            raise
