"""With every effect off, the force-element simulator reproduces, bit for bit, the skid turn as
recorded by the hand-wired simulator before it (commit 12127ef), and 300 m of perryman-a as
recorded after the clay fix (issue 14 part 4, commit b98394e: the tire's own flexing loss on
soft soil; those 300 m are lean clay, where the hand-wired simulator's vehicle lost nothing).

``tests/data/reference_runs.json`` holds a SHA-256 prefix of every recorded signal column of
those runs (float64 bytes), per kind of CPU. PyBullet and numba results are reproducible on one
kind of machine, not across them: numba compiles for the host CPU (LLVM's name for it, e.g.
``znver3``), whose instruction set changes the last bits (fused multiply-adds), and a run of
1500 steps carries them into every signal. The first record, from an Intel Xeon machine, has no
CPU name. A run passes when it matches a record in every column the record has (columns added
since are not compared); on a CPU with its own record it must match that one, and on a CPU
with none that matches no record, the test is skipped, naming the CPU. To record a case on
purpose (the reason in the commit) for this machine's CPU: ``python
tests/test_reference_runs.py CASE``.

The runs use the power management they were recorded with, ADVISOR's power follower
(``power.management.strategy: power-follower``; the default is the SOC-feedback follower since
issue 14 part 5, which changes only the power signals).
"""

from __future__ import annotations

import hashlib
import json
from pathlib import Path

import numpy as np
import pytest

from skidsteer_env.scenarios import ScenarioOptions, run_scenario
from skidsteer_env.scenarios.course_run import run_course

REFERENCE_FILE = Path(__file__).parent / "data" / "reference_runs.json"
REFERENCE = json.loads(REFERENCE_FILE.read_text())


def _digest(column: np.ndarray) -> str:
    data = np.ascontiguousarray(column, dtype=np.float64).tobytes()
    return hashlib.sha256(data).hexdigest()[:16]


RECORDED_WITH = {"power.management.strategy": "power-follower"}


def _run(case: str) -> dict[str, np.ndarray]:
    options = ScenarioOptions(overrides=RECORDED_WITH)
    if case == "skid-turn":
        return run_scenario("skid-turn", options).signals
    return run_course("perryman-a", options, max_distance=300.0).signals


def host_cpu() -> str:
    """LLVM's name for this machine's CPU, the target numba compiles for."""
    import llvmlite.binding

    return llvmlite.binding.get_host_cpu_name()


def _changed(signals: dict[str, np.ndarray], record: dict[str, str]) -> list[str]:
    """The recorded columns that differ from ``signals`` (missing ones included)."""
    return [k for k, d in record.items() if k not in signals or _digest(signals[k]) != d]


@pytest.mark.parametrize("case", sorted(REFERENCE))
def test_effects_off_reproduces_the_hand_wired_simulator(case):
    signals = _run(case)
    expected = REFERENCE[case]
    assert len(signals["time_s"]) == expected["rows"]
    machines = expected["machines"]
    changed = {cpu: _changed(signals, record) for cpu, record in machines.items()}
    if any(not c for c in changed.values()):
        return
    cpu = host_cpu()
    if cpu not in machines:
        pytest.skip(
            f"no reference run for this CPU ({cpu}), and it matches none of "
            f"{sorted(machines)}: record one with python tests/test_reference_runs.py"
        )
    missing = sorted(set(machines[cpu]) - set(signals))
    assert not missing, f"signals no longer recorded: {missing}"
    assert not changed[cpu], f"signals that differ from the reference run: {changed[cpu]}"


def _record(case: str) -> None:
    """Record ``case`` for this machine's CPU (the columns of the first record; on purpose only,
    see the module docstring)."""
    signals = _run(case)
    entry = REFERENCE[case]
    if len(signals["time_s"]) != entry["rows"]:
        raise SystemExit(f"{case}: {len(signals['time_s'])} rows, the records have {entry['rows']}")
    columns = next(iter(entry["machines"].values()))
    entry["machines"][host_cpu()] = {k: _digest(signals[k]) for k in columns}
    REFERENCE_FILE.write_text(json.dumps(REFERENCE, indent=1))


if __name__ == "__main__":
    import sys

    for name in sys.argv[1:]:
        _record(name)
