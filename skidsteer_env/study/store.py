"""The study folder: one folder per run, written atomically, read back to resume and tabulate.

``DIR/study.json``: the validated study and its run ids, in design order.
``DIR/runs/<id>/spec.json``: what the run is (factors, vehicle changes, the worker spec).
``DIR/runs/<id>/summary.json``: the run's summary (successful runs).
``DIR/runs/<id>/error.txt``: the traceback (failed runs).
``DIR/runs/<id>/result.json``: status, derived metrics, error, timing; written last, so its
presence means the run is finished (``ok`` or ``failed``) and a restart skips it.

Every file goes through a temporary file and a rename (:mod:`skidsteer_env.io`), so a study
killed at any moment leaves whole files only; the driver alone writes (workers return data),
so a Ray cluster needs no shared file system.
"""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any

from skidsteer_env.io import atomic_path, write_json
from skidsteer_env.study.plan import Plan, Run


class RunStore:
    """Reads and writes the run folders under ``out_dir``."""

    def __init__(self, out_dir: str | os.PathLike) -> None:
        self.root = Path(out_dir)
        self.runs = self.root / "runs"

    def folder(self, run_id: str) -> Path:
        """The folder of one run."""
        return self.runs / run_id

    def result(self, run_id: str) -> dict[str, Any] | None:
        """The run's ``result.json``, or None if it has not finished."""
        return _read(self.folder(run_id) / "result.json")

    def summary(self, run_id: str) -> dict[str, Any] | None:
        """The run's ``summary.json``, or None."""
        return _read(self.folder(run_id) / "summary.json")

    def finished(self, run_id: str, retry_failed: bool = False) -> bool:
        """True if the run has a result (a failed one counts unless ``retry_failed``)."""
        result = self.result(run_id)
        return result is not None and not (retry_failed and result["status"] != "ok")

    def finished_count(self) -> int:
        """How many run folders hold a ``result.json`` (finished, ok or failed)."""
        return sum(1 for _ in self.runs.glob("*/result.json")) if self.runs.is_dir() else 0

    def write_plan(self, plan: Plan) -> None:
        """``study.json``: the study as validated and its run ids."""
        write_json(
            self.root / "study.json",
            {
                "name": plan.study.name,
                "source": plan.study.source,
                "study": plan.study.config.model_dump(mode="json"),
                "design_points": plan.points,
                "runs": [r.id for r in plan.runs],
            },
        )

    def write_spec(self, run: Run) -> None:
        """``spec.json`` of a run about to start."""
        write_json(self.folder(run.id) / "spec.json", run.record())

    def write_record(self, record: dict[str, Any]) -> None:
        """A finished run's files; ``result.json`` last."""
        folder = self.folder(record["id"])
        error = record.get("error")
        if record["status"] == "ok":
            write_json(folder / "summary.json", record["summary"])
            (folder / "error.txt").unlink(missing_ok=True)
        else:
            with atomic_path(folder / "error.txt") as tmp:
                tmp.write_text(error["traceback"])
        result = {k: v for k, v in record.items() if k != "summary"}
        if error is not None:
            result["error"] = {"type": error["type"], "message": error["message"]}
        write_json(folder / "result.json", result)


def _read(path: Path) -> dict[str, Any] | None:
    try:
        return json.loads(path.read_text())
    except (FileNotFoundError, json.JSONDecodeError):
        return None
