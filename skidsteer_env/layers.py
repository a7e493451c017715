"""The package's floors: each module stands on one, and imports only from its own floor or the
floors below it, with no circle of imports anywhere (``tests/test_layers.py`` walks every
import, type-only ones included, and fails on any other). DESIGN.md's layout is this table.

A floor lists the top-level names of ``skidsteer_env`` (a module or a subpackage) that stand on
it; ``agents`` (the training code beside the package) stands on its own floor.
"""

from __future__ import annotations

from typing import NamedTuple


class Floor(NamedTuple):
    name: str
    what: str
    modules: tuple[str, ...]


FLOORS: tuple[Floor, ...] = (
    Floor("base", "errors, files, compiled kernels, worlds, recording, the wheel convention, "
          "frames, memory, the version, command-line value types, figures for reading",
          ("errors", "io", "kernel", "lookup", "worlds", "recording", "wheels", "frames",
           "memory", "version", "layers", "value_types", "formatting")),
    Floor("config", "typed configuration: every section's schema and bounds", ("config",)),
    Floor("model", "the vehicle model: elements, multibody, tires, power, terrain, effects, the "
          "simulator that steps them, and the run-file format its commands are logged in",
          ("elements", "vehicle", "power", "terrain", "effects", "energy", "health",
           "core_step", "query", "sim_signals", "sim", "runfile")),
    Floor("tasks", "what the vehicle is asked to do: courses, the navigator, scenarios",
          ("courses", "control", "scenarios")),
    Floor("views", "3D scenes, cameras, video and the replay of a recorded run", ("view",)),
    Floor("environments", "the Gymnasium environments (single and vector)", ("envs",)),
    Floor("agents", "policies and trainers (the top-level ``agents`` package)", ("agents",)),
    Floor("workflows", "what runs many simulations: measured data, studies, mobility maps, "
          "benchmarks, validation, performance",
          ("measured", "study", "mobility", "bench", "validation", "perf", "perf_discover",
           "perf_memory")),
    Floor("interface", "the command line and the package's face", ("cli", "__init__")),
)  # fmt: skip


def floor_of(module: str) -> int | None:
    """The floor index of a dotted module name (``skidsteer_env.sim``, ``agents.policies``), or
    None for a module no floor lists."""
    parts = module.split(".")
    if parts[0] == "agents":
        key = "agents"
    elif parts[0] == "skidsteer_env":
        key = parts[1] if len(parts) > 1 else "__init__"
    else:
        return None
    for i, floor in enumerate(FLOORS):
        if key in floor.modules:
            return i
    return None
