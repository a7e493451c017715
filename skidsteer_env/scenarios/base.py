"""What every scenario shares: user options and typed settings, building the simulator, the
fields every summary carries, and the result files.

A scenario declares its settings (``--param KEY=VALUE`` and the flags ``--speed``, ``--load``,
``--duration``) as a :class:`ScenarioParams` subclass beside its function; they are validated
before anything is built (an unknown key is refused with the list of known ones). It returns a
:class:`ScenarioResult` (summary, signals, plots); :func:`write_result` writes ``signals.csv``,
``summary.json`` and the PNG plots into the output folder, all moved into place together once
written, and only after the run has finished, so a failed or interrupted run leaves nothing
half-written (and no folder) and never mixes its files with an earlier run's.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, TypeVar

import numpy as np

from skidsteer_env.config import SimConfig, VehicleConfig, load_vehicle
from skidsteer_env.config.base import Section, parse_override, validate
from skidsteer_env.io import save_figure, staged, write_csv, write_csv_blocks, write_json
from skidsteer_env.recording import Signals
from skidsteer_env.sim import Simulator
from skidsteer_env.terrain.composite import Terrain
from skidsteer_env.terrain.ground import soil_name
from skidsteer_env.terrain.surface import Surface

PlotFn = Callable[[dict[str, np.ndarray], dict[str, Any]], Any]
PLOT_ROWS = 10_000  # rows of spooled signals a plot draws (every k-th): 200 s at 50 Hz
P = TypeVar("P", bound="ScenarioParams")


class ScenarioParams(Section):
    """Base of a scenario's settings: strict keys, finite numbers, declared ranges."""

    @classmethod
    def of(cls: type[P], scenario: str, params: Mapping[str, Any] | None) -> P:
        """The validated settings of ``scenario`` from raw ``--param`` values (ConfigError
        naming the scenario, the key and what is allowed)."""
        return validate(cls, dict(params or {}), f"scenario {scenario} (--param or flag)")


@dataclass
class ScenarioOptions:
    """User choices common to every scenario (the CLI's ``--vehicle``, ``--set``, ...)."""

    vehicle: str | os.PathLike | VehicleConfig = "prototype"
    overrides: Mapping[str, Any] | Iterable[str] | None = None
    terrain: str | None = None
    sim: SimConfig = field(default_factory=SimConfig)
    params: dict[str, Any] = field(default_factory=dict)
    command_line: list[str] | None = None  # sys.argv when run from the CLI (for the summary)

    def vehicle_config(self) -> VehicleConfig:
        if isinstance(self.vehicle, VehicleConfig):
            from skidsteer_env.config import with_overrides

            return with_overrides(self.vehicle, self.overrides) if self.overrides else self.vehicle
        return load_vehicle(self.vehicle, self.overrides)


@dataclass
class ScenarioResult:
    """Summary (JSON-able), recorded signal columns and named plot functions; ``test`` is the
    run as a measured test (its ``test.yaml``, :mod:`skidsteer_env.runfile.record`) with its
    command changes ``commands`` and the ``vehicle`` it names."""

    summary: dict[str, Any]
    signals: Mapping[str, np.ndarray]  # arrays, or spooled Signals (``skidsteer run``)
    plots: dict[str, PlotFn] = field(default_factory=dict)
    test: dict[str, Any] | None = None
    commands: dict[str, np.ndarray] = field(default_factory=dict)
    vehicle: Any = None


def as_measured_test(
    result: ScenarioResult,
    sim: Simulator,
    options: ScenarioOptions,
    name: str,
    **start: Any,
) -> ScenarioResult:
    """``result`` with the run described as a measured test; ``start`` as for
    :func:`~skidsteer_env.runfile.record.run_test_spec` (terrain or course, initial, settle)."""
    from skidsteer_env.runfile.record import run_test_spec

    if "terrain" not in start and "course" not in start and options.terrain:
        start["terrain"] = soil_name(options.terrain)
    result.test = run_test_spec(
        name, options.vehicle, options.overrides, sim.command_log.segments(),
        time_step_s=sim.dt, **start,
    )  # fmt: skip
    result.commands = sim.command_log.columns()
    result.vehicle = options.vehicle
    return result


def make_simulator(options: ScenarioOptions, surface: Surface | None = None) -> Simulator:
    """A simulator for the options' vehicle, settings and terrain: ``options.terrain`` names a
    soil (a flat plane of it), default flat asphalt; ``surface`` gives another ground shape."""
    if surface is not None:
        terrain = Terrain.uniform(surface, soil_name(options.terrain or "asphalt"))
    else:
        terrain = options.terrain
    return Simulator(options.vehicle_config(), options.sim, terrain=terrain)


def run_metadata(
    vehicle: str | os.PathLike | VehicleConfig,
    overrides: Mapping[str, Any] | Iterable[str] | None = None,
    command_line: Iterable[str] | None = None,
) -> dict[str, Any]:
    """What every summary records about how it was made (scenario, run and bench alike):
    ``package_version``, ``command_line`` (the CLI's argv, None from Python), ``vehicle`` (name,
    or the file given) and ``overrides`` (``{dotted key: value}``)."""
    from skidsteer_env.version import __version__

    name = vehicle.name if isinstance(vehicle, VehicleConfig) else os.fspath(vehicle)
    if overrides is None:
        changes: dict[str, Any] = {}
    elif isinstance(overrides, Mapping):
        changes = dict(overrides)
    else:
        changes = dict(parse_override(o) for o in overrides)
    return {
        "package_version": __version__,
        "command_line": list(command_line) if command_line is not None else None,
        "vehicle": name,
        "overrides": changes,
    }


def options_metadata(options: ScenarioOptions) -> dict[str, Any]:
    """:func:`run_metadata` of scenario options."""
    return run_metadata(options.vehicle, options.overrides, options.command_line)


def base_summary(name: str, sim: Simulator, options: ScenarioOptions, duration: float) -> dict:
    """The fields every scenario summary carries (a contract)."""
    return {
        "scenario": name,
        **options_metadata(options),
        "terrain": soil_name(options.terrain) if options.terrain else "flat asphalt",
        "duration_s": float(duration),
        "time_step_s": sim.dt,
    }


def write_result(result: ScenarioResult, out_dir: str | os.PathLike) -> Path:
    """Write signals.csv (with the command changes, at full precision), test.yaml,
    summary.json and the plots into ``out_dir``, moved into place together at the end
    (:func:`~skidsteer_env.io.staged`); return the folder. Spooled signals
    (:class:`~skidsteer_env.recording.Signals`) stream to the CSV a block at a time, and the
    plots draw at most :data:`PLOT_ROWS` rows of them."""
    from skidsteer_env.runfile.commands import EXACT_COLUMNS
    from skidsteer_env.runfile.record import merge_commands, merged_blocks, write_test_files

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    signals = result.signals
    with staged():
        if isinstance(signals, Signals):
            if signals:
                names, blocks = merged_blocks(signals, result.commands)
                write_csv_blocks(out / "signals.csv", names, blocks, exact=EXACT_COLUMNS)
            signals = signals.downsampled(PLOT_ROWS)
        elif signals:
            columns = merge_commands(signals, result.commands)
            write_csv(out / "signals.csv", columns, exact=EXACT_COLUMNS)
        if result.test is not None:
            write_test_files(out, result.test, result.vehicle)
        for name, plot in result.plots.items():
            save_figure(plot(signals, result.summary), out / f"{name}.png")
        write_json(out / "summary.json", result.summary)
    return out
