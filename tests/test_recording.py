"""Recorded signals kept in memory or spooled to disk: values back bit for bit, a spool's memory
flat in the number of rows, the streamed signals.csv the same text as the in-memory one, and
result files moved into place only together."""

from __future__ import annotations

import json
import tracemalloc

import numpy as np
import pytest

from skidsteer_env import recording
from skidsteer_env.io import staged, write_csv, write_csv_blocks, write_json
from skidsteer_env.recording import Recorder, Signals, SpoolRecorder
from skidsteer_env.runfile.commands import EXACT_COLUMNS
from skidsteer_env.runfile.record import merge_commands, merged_blocks

SMALL_BLOCKS = 64


def _rows(n: int, rng: np.random.Generator) -> list[dict]:
    """Rows as the simulator makes them: python floats, numpy scalars, a bool, huge and tiny
    magnitudes, NaN and inf."""
    out = []
    for i in range(n):
        x = rng.normal() * 10.0 ** rng.integers(-300, 300)
        out.append({"time_s": 0.02 * (i + 1), "x": x, "y": np.float64(rng.normal()),
                    "on": bool(i % 3), "odd": [np.nan, np.inf, -0.0][i % 3]})  # fmt: skip
    return out


@pytest.mark.parametrize("cls", [Recorder, SpoolRecorder])
@pytest.mark.parametrize("n", [0, 1, SMALL_BLOCKS - 1, SMALL_BLOCKS, 3 * SMALL_BLOCKS + 5])
def test_rows_come_back_bit_for_bit(monkeypatch, cls, n):
    monkeypatch.setattr(recording, "BLOCK_ROWS", SMALL_BLOCKS)
    rows = _rows(n, np.random.default_rng(n))
    rec = cls()
    for row in rows:
        rec.append(row)
    cols = rec.columns()
    assert len(cols) == (5 if n else 0)
    for name in rows[0] if rows else ():
        expected = np.array([r[name] for r in rows], dtype=float)
        assert cols[name].dtype == float
        np.testing.assert_array_equal(cols[name], expected)
        assert np.array_equal(np.signbit(cols[name]), np.signbit(expected))


def test_rows_are_kept_by_name():
    rec = Recorder()
    rec.append({"time_s": 0.0, "a": 1.0})
    rec.append({"a": 2.0, "time_s": 0.1, "extra": 5.0})  # another order, an extra name
    np.testing.assert_array_equal(rec.columns()["a"], [1.0, 2.0])
    with pytest.raises(KeyError):
        rec.append({"time_s": 0.2})


def _traced_growth(rec: Recorder, rows: int, width: int) -> int:
    row = {f"s{j}": np.float64(j) for j in range(width)}
    tracemalloc.start()
    try:
        base = tracemalloc.get_traced_memory()[0]
        for _ in range(rows):
            rec.append(row)
        return tracemalloc.get_traced_memory()[1] - base
    finally:
        tracemalloc.stop()


def test_a_spool_holds_one_block_however_many_rows():
    """150 signals: a block is ~1.2 MB; 20 blocks spooled hold no more than ~2 blocks, while
    in memory they hold all 20."""
    width, rows = 150, 20 * recording.BLOCK_ROWS
    block = width * recording.BLOCK_ROWS * 8
    spool = SpoolRecorder()
    assert _traced_growth(spool, rows, width) < 2.5 * block
    assert _traced_growth(Recorder(), rows, width) > 15 * block
    np.testing.assert_array_equal(spool.columns()["s7"], np.full(rows, 7.0))
    spool.close()


def test_downsampled_keeps_the_shape_the_spikes_and_both_ends(monkeypatch):
    monkeypatch.setattr(recording, "BLOCK_ROWS", SMALL_BLOCKS)
    rec = SpoolRecorder()
    v = np.sin(np.arange(1000) / 50.0)
    v[333], v[777] = 9.0, -9.0  # one-row spikes a stride would skip
    for i in range(1000):
        rec.append({"time_s": 0.02 * i, "v": v[i]})
    signals = rec.columns()
    few = signals.downsampled(100)
    assert len(few["time_s"]) <= 100 + 2 * rec.n_blocks + 2  # a short window ends each block
    assert np.all(np.diff(few["time_s"]) >= 0.0)
    assert (few["time_s"][0], few["v"][0]) == (0.0, v[0])
    assert (few["time_s"][-1], few["v"][-1]) == (0.02 * 999, v[-1])
    assert few["v"].max() == 9.0 and few["v"].min() == -9.0
    smooth = np.abs(few["v"]) < 2.0  # off the spikes, each value is within a window's change
    exact = np.interp(few["time_s"], 0.02 * np.arange(1000), v)
    np.testing.assert_allclose(few["v"][smooth], exact[smooth], atol=20 / 50.0)
    everything = signals.downsampled(5000)
    np.testing.assert_array_equal(everything["v"], v)


def _signals_and_commands(rng: np.random.Generator):
    """Signal rows at 50 Hz and command changes between rows, at row times, before the first
    row, after the last and at one time twice; some channels missing (NaN)."""
    t_sig = 0.02 * np.arange(1, 301)
    t_cmd = np.sort(np.r_[0.0, 0.05 * np.arange(1, 120), t_sig[10], t_sig[10], 7.0])
    signals = {"time_s": t_sig, "a": rng.normal(size=300), "b": rng.normal(size=300) * 1e-7}
    signals["b"][::7] = np.nan
    commands = {"time_s": t_cmd, "cmd_left_torque_nm": rng.normal(size=len(t_cmd)) * 1e3,
                "cmd_brake_nm": np.where(rng.random(len(t_cmd)) < 0.5, np.nan, 10.0)}  # fmt: skip
    return signals, commands


def test_streamed_merge_writes_the_same_csv_as_the_whole_table(monkeypatch, tmp_path):
    monkeypatch.setattr(recording, "BLOCK_ROWS", SMALL_BLOCKS)
    signals, commands = _signals_and_commands(np.random.default_rng(2))
    rec = SpoolRecorder()
    for i in range(len(signals["time_s"])):
        rec.append({k: v[i] for k, v in signals.items()})
    names, blocks = merged_blocks(rec.columns(), commands)
    write_csv_blocks(tmp_path / "streamed.csv", names, blocks, exact=EXACT_COLUMNS)
    whole = merge_commands(signals, commands)
    write_csv(tmp_path / "whole.csv", whole, exact=EXACT_COLUMNS)
    assert names == list(whole)
    text = (tmp_path / "whole.csv").read_text()
    assert (tmp_path / "streamed.csv").read_text() == text
    assert text.count("\n") == 1 + len(whole["time_s"]) > 1 + len(signals["time_s"])


def test_a_failed_staged_write_moves_nothing_into_place(tmp_path):
    write_json(tmp_path / "summary.json", {"run": 1})
    with pytest.raises(RuntimeError), staged():
        write_csv(tmp_path / "signals.csv", {"t": [1.0]})
        write_json(tmp_path / "summary.json", {"run": 2})
        raise RuntimeError("interrupted")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["summary.json"]
    assert json.loads((tmp_path / "summary.json").read_text()) == {"run": 1}
    with staged():
        write_json(tmp_path / "summary.json", {"run": 3})
        assert json.loads((tmp_path / "summary.json").read_text()) == {"run": 1}
    assert json.loads((tmp_path / "summary.json").read_text()) == {"run": 3}


def test_a_spooled_course_run_writes_what_the_in_memory_one_does(monkeypatch, tmp_path):
    """``skidsteer run`` spools; the files (signals.csv, summary.json, test.yaml) are those of
    the same run kept in memory, byte for byte (plots too: fewer rows than PLOT_ROWS)."""
    from skidsteer_env.scenarios import ScenarioOptions, write_result
    from skidsteer_env.scenarios.course_run import run_course

    monkeypatch.setattr(recording, "BLOCK_ROWS", SMALL_BLOCKS)
    kept = run_course("flat", ScenarioOptions(), max_distance=15.0)
    spooled = run_course("flat", ScenarioOptions(), max_distance=15.0, spool=True)
    assert isinstance(spooled.signals, Signals) and spooled.signals.rows > 2 * SMALL_BLOCKS
    a, b = write_result(kept, tmp_path / "kept"), write_result(spooled, tmp_path / "spooled")
    for name in ("signals.csv", "summary.json", "test.yaml", "map.png", "run.png"):
        assert (a / name).read_bytes() == (b / name).read_bytes(), name
