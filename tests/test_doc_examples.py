"""The worked examples in the docs are the output of their commands, run here (slow tier), so
their numbers cannot go stale: each example's output block in the docs (after a marker
``<!-- example output: NAME -->``) must be what the commands print today, lines that carry a
wall time left out. ``UPDATE_DOC_EXAMPLES=1 pytest tests/test_doc_examples.py -m slow`` writes
today's output into the docs instead."""

from __future__ import annotations

import os
import re
from collections.abc import Callable
from pathlib import Path

import pytest
import yaml

from skidsteer_env.cli import main

ROOT = Path(__file__).parents[1]
TIMED = re.compile(r"\b\d+(\.\d+)? s\b|\bruntime\b")  # a line that reports wall time


def _discover_payload(folder: Path, capsys) -> str:
    """docs/MEASURED.md: a field test with 1.5 t the model is not told of, discovered."""
    field = folder / "field"
    assert main(["scenario", "accel", "--terrain", "sandy-loam", "--param", "speed=8",
                 "--param", "throttle=0.4", "--set", "effects.payload.mass_kg=1500",
                 "--out", str(field)]) == 0  # fmt: skip
    spec = field / "test.yaml"
    data = yaml.safe_load(spec.read_text())
    data["overrides"] = {}
    spec.write_text(yaml.safe_dump(data))
    capsys.readouterr()
    assert main(["discover", "--measured", str(field), "--out", str(folder / "found")]) == 0
    return capsys.readouterr().out.replace(str(folder) + "/", "runs/")


EXAMPLES: dict[str, tuple[str, Callable[[Path, object], str]]] = {
    "discover-payload": ("docs/MEASURED.md", _discover_payload),
}


def _untimed(text: str) -> list[str]:
    return [line.rstrip() for line in text.strip().splitlines() if not TIMED.search(line)]


def _block(doc: str, name: str) -> tuple[int, int]:
    """Start and end offsets of the fenced block after the example's marker in ``doc``."""
    marker = f"<!-- example output: {name} -->"
    at = doc.index(marker)
    start = doc.index("```text\n", at) + len("```text\n")
    return start, doc.index("```", start)


@pytest.mark.slow("runs each worked example's commands (a discover over the whole library)")
@pytest.mark.parametrize("name", sorted(EXAMPLES))
def test_a_worked_example_shows_what_its_commands_print(name, tmp_path, capsys):
    path, run = EXAMPLES[name]
    doc_path = ROOT / path
    doc = doc_path.read_text()
    start, end = _block(doc, name)
    printed = run(tmp_path, capsys)
    if os.environ.get("UPDATE_DOC_EXAMPLES"):
        doc_path.write_text(doc[:start] + "\n".join(_untimed(printed)) + "\n" + doc[end:])
        return
    assert _untimed(doc[start:end]) == _untimed(printed)


def test_the_timed_lines_are_left_out_and_the_rest_kept():
    text = "named: payload 1481 kg\n83 model evaluations, 86 s; report in runs/found/\ngap 2.7"
    assert _untimed(text) == ["named: payload 1481 kg", "gap 2.7"]
