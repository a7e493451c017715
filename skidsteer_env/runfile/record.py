"""Every run the project writes is a measured test: its ``test.yaml`` and its commands.

A scenario or course run describes how it started (vehicle and overrides, terrain or course,
initial state, settling) with :func:`run_test_spec`; :func:`merge_commands` adds the run's
command log (:class:`~skidsteer_env.runfile.commands.CommandLog`: every command change, at full
precision) to its recorded signals, so that ``skidsteer replay`` drives the model exactly as the
run did.
"""

from __future__ import annotations

from collections.abc import Iterable, Iterator, Mapping
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from skidsteer_env.config import VehicleConfig
from skidsteer_env.config.base import parse_override
from skidsteer_env.recording import Signals


def overrides_dict(overrides: Mapping[str, Any] | Iterable[str] | None) -> dict[str, Any]:
    """Dotted overrides as ``{key: value}`` (from a mapping or ``KEY=VALUE`` strings)."""
    if not overrides:
        return {}
    if isinstance(overrides, Mapping):
        return dict(overrides)
    return dict(parse_override(o) for o in overrides)


def run_test_spec(
    name: str,
    vehicle: Any,
    overrides: Mapping[str, Any] | Iterable[str] | None,
    inputs: list[dict[str, Any]],
    terrain: str | None = None,
    course: dict[str, Any] | None = None,
    initial: dict[str, float] | None = None,
    settle: dict[str, float] | bool = False,
    time_step_s: float | None = None,
) -> dict[str, Any]:
    """The ``test.yaml`` of a run (the vehicle as its name or path; a vehicle given as a config
    is written beside it as ``vehicle.yaml`` by :func:`write_test_files`)."""
    spec: dict[str, Any] = {"name": name}
    spec["vehicle"] = "vehicle.yaml" if isinstance(vehicle, VehicleConfig) else str(vehicle)
    spec["overrides"] = overrides_dict(overrides)
    if course is not None:
        spec["course"] = course
    elif terrain is not None:
        spec["terrain"] = terrain
    # where the run started, before any settling (not its first recorded samples)
    start = (
        {"speed": 0.0} if course is not None else {"x": 0.0, "y": 0.0, "yaw_deg": 0.0, "speed": 0.0}
    )
    spec["initial"] = start | (initial or {})
    spec["settle"] = settle
    spec["inputs"] = inputs[0]["kind"] if len(inputs) == 1 else inputs
    spec["interpolation"] = "hold"
    if time_step_s is not None:
        spec["time_step_s"] = time_step_s
    return spec


# two clocks' stamps closer than this are one instant (round-off of resampling, not a new sample)
SAME_TIME_S = 1e-9


def merge_commands(
    signals: Mapping[str, np.ndarray], commands: Mapping[str, np.ndarray]
) -> dict[str, np.ndarray]:
    """Signals with the command columns added: a command change at the time of a signal row
    (within :data:`SAME_TIME_S`) goes into that row, any other gets a row of its own (its other
    cells missing)."""
    if not commands or len(commands.get("time_s", ())) == 0:
        return dict(signals)
    times, rows_sig, rows_cmd = merge_rows(signals["time_s"], commands["time_s"])
    out = {"time_s": times}
    for name, values in signals.items():
        if name != "time_s":
            out[name] = np.full(len(times), np.nan)
            out[name][rows_sig] = values
    for name, values in commands.items():
        if name != "time_s":
            out[name] = np.full(len(times), np.nan)
            out[name][rows_cmd] = values
    return out


def merge_rows(t_sig: np.ndarray, t_cmd: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The merged times (s) of signal rows and command changes, and the merged row of each
    signal row and of each change (:func:`merge_commands`)."""
    t_sig = np.asarray(t_sig, dtype=float)
    t_cmd = np.asarray(t_cmd, dtype=float).copy()
    if len(t_sig):
        nearest = np.clip(np.searchsorted(t_sig, t_cmd), 1, len(t_sig)) - 1
        for k in (nearest, np.minimum(nearest + 1, len(t_sig) - 1)):
            close = np.abs(t_sig[k] - t_cmd) <= SAME_TIME_S
            t_cmd[close] = t_sig[k][close]
    times = np.union1d(t_sig, t_cmd)
    return times, np.searchsorted(times, t_sig), np.searchsorted(times, t_cmd)


def merged_blocks(
    signals: Signals, commands: Mapping[str, np.ndarray]
) -> tuple[list[str], Iterator[np.ndarray]]:
    """:func:`merge_commands` of spooled signals, as the merged table's names and its rows
    block by block (each (rows, names)), read one signal block at a time."""
    names = list(signals)
    if not commands or len(commands.get("time_s", ())) == 0:
        return names, (block.T for block in signals.blocks())
    merged = list(dict.fromkeys(["time_s", *names, *commands]))
    times, rows_sig, rows_cmd = merge_rows(signals["time_s"], commands["time_s"])
    # a command column replaces a signal of its name, as in merge_commands
    from_sig = [(j, merged.index(n)) for j, n in enumerate(names)
                if n != "time_s" and n not in commands]  # fmt: skip
    from_cmd = [merged.index(n) for n in commands if n != "time_s"]
    cmd_table = np.column_stack([commands[n] for n in commands if n != "time_s"])

    def blocks() -> Iterator[np.ndarray]:
        start, lo = 0, 0
        for block in signals.blocks():
            stop = start + block.shape[1]
            hi = rows_sig[stop] if stop < len(rows_sig) else len(times)
            table = np.full((hi - lo, len(merged)), np.nan)
            table[:, 0] = times[lo:hi]
            src, dst = zip(*from_sig, strict=True) if from_sig else ((), ())
            table[np.ix_(rows_sig[start:stop] - lo, dst)] = block[list(src)].T
            mine = (rows_cmd >= lo) & (rows_cmd < hi)
            table[np.ix_(rows_cmd[mine] - lo, from_cmd)] = cmd_table[mine]
            yield table
            start, lo = stop, hi

    return merged, blocks()


def write_test_files(out: Path, spec: dict[str, Any], vehicle: Any) -> None:
    """``test.yaml`` (and ``vehicle.yaml`` for a vehicle given as a config) into ``out``."""
    from skidsteer_env.io import atomic_path

    if isinstance(vehicle, VehicleConfig):
        with atomic_path(out / "vehicle.yaml") as tmp:
            tmp.write_text(yaml.safe_dump(vehicle.model_dump(mode="json"), sort_keys=False))
    with atomic_path(out / "test.yaml") as tmp:
        tmp.write_text(yaml.safe_dump(spec, sort_keys=False))
