"""A run folder read for the views: the world of its ``test.yaml`` (vehicle, terrain, course
path) and the poses of its ``signals.csv`` as a :class:`~skidsteer_env.view.replay.Run`."""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any

from skidsteer_env.errors import SkidSteerError
from skidsteer_env.measured.replay import terrain_of, vehicle_for
from skidsteer_env.measured.spec import SIGNALS_FILE, TEST_FILE, load_test
from skidsteer_env.terrain.ground import as_terrain
from skidsteer_env.view.replay import Run, Track


def load_run(folder: str | os.PathLike) -> Run:
    """The run in ``folder`` (its ``test.yaml`` and ``signals.csv``); a SkidSteerError naming the
    folder and the problem when it is not a run the views can replay."""
    folder = Path(folder)
    for name in (TEST_FILE, SIGNALS_FILE):
        if not (folder / name).is_file():
            raise SkidSteerError(
                f"{folder}: no {name}: not a run folder (skidsteer run and skidsteer scenario "
                "write test.yaml and signals.csv)"
            )
    test = load_test(folder)
    track = Track(test.columns, str(folder / SIGNALS_FILE))
    terrain, course = terrain_of(test)
    summary = _summary(folder)
    path = course.path.points if course is not None else None
    name = summary.get("course") or summary.get("scenario") or test.name
    return Run(str(name), vehicle_for(test), as_terrain(terrain), track, path, summary, folder)


def _summary(folder: Path) -> dict[str, Any]:
    path = folder / "summary.json"
    if not path.is_file():
        return {}
    try:
        return json.loads(path.read_text())
    except (OSError, ValueError):
        return {}
