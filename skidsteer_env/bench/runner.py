"""Running the benchmark's episodes: in this process (``jobs=1``) or in a pool of worker
processes, each episode in its own fresh environment, results in task order (so the job count
changes nothing but the wall time). With an :class:`~skidsteer_env.bench.store.EpisodeStore`,
episodes it holds are read back, not driven, and each new one is stored as soon as it ends.
Progress (metres driven, all episodes) on a tqdm bar on stderr; workers report their metres
through a queue."""

from __future__ import annotations

import multiprocessing as mp
import sys
import threading
from collections.abc import Callable
from concurrent.futures import ProcessPoolExecutor, as_completed
from typing import Any

from skidsteer_env.bench.protocol import Settings, Task, course_length, run_task
from skidsteer_env.bench.store import EpisodeStore


def run_all(
    settings: Settings, todo: list[Task], jobs: int = 1, progress: bool = False,
    store: EpisodeStore | None = None,
) -> list:  # fmt: skip
    """The results of ``todo`` (``run_task``'s dicts), in the order given."""
    results: list[dict | None] = [store.load(t) if store is not None else None for t in todo]
    missing = [i for i, r in enumerate(results) if r is None]
    total = sum(course_length(t.course, settings.max_distance) for t in todo)
    done_m = total - sum(course_length(todo[i].course, settings.max_distance) for i in missing)
    bar = _progress_bar(total, done_m) if progress else None

    def finished(i: int, result: dict) -> None:
        results[i] = result
        if store is not None:
            store.save(todo[i], result)

    try:
        if jobs <= 1 or len(missing) <= 1:
            report = bar.update if bar is not None else None
            for i in missing:
                finished(i, run_task(todo[i], settings, report))
        else:
            _pool(settings, todo, missing, jobs, bar, finished)
    finally:
        if bar is not None:
            bar.close()
    return results


def _pool(settings: Settings, todo: list[Task], missing: list[int], jobs: int, bar: Any,
          finished: Callable[[int, dict], None]) -> None:  # fmt: skip
    method = "forkserver" if "forkserver" in mp.get_all_start_methods() else "spawn"
    ctx = mp.get_context(method)
    manager = ctx.Manager()
    queue = manager.Queue()
    drain = threading.Thread(target=_drain, args=(queue, bar), daemon=True)
    drain.start()
    try:
        with ProcessPoolExecutor(max_workers=jobs, mp_context=ctx) as pool:
            futures = {pool.submit(_worker, todo[i], settings, queue): i for i in missing}
            for future in as_completed(futures):
                finished(futures[future], future.result())
    finally:
        queue.put(None)
        drain.join()
        manager.shutdown()


def _worker(task: Task, settings: Settings, queue: Any) -> dict:
    return run_task(task, settings, queue.put)


def _drain(queue: Any, bar: Any) -> None:
    """Advance the bar by the metres the workers report, until a None arrives."""
    while (metres := queue.get()) is not None:
        if bar is not None:
            bar.update(metres)


def _progress_bar(total_m: float, done_m: float = 0.0):
    from tqdm import tqdm

    return tqdm(
        total=round(total_m, 1), initial=round(done_m, 1), unit="m", file=sys.stderr, leave=False,
        disable=not sys.stderr.isatty(),
        bar_format="{desc}: {percentage:3.0f}%|{bar}| {n:.0f}/{total:.0f} m "
        "[{elapsed}<{remaining}]",
    )  # fmt: skip
