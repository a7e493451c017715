"""Bad measured data is refused before anything runs (exit 2, the file, column and row named,
nothing written), and a command interrupted while writing leaves no output folder."""

from __future__ import annotations

import signal
from pathlib import Path

import pytest
import yaml

from skidsteer_env.cli import Interrupted, main
from skidsteer_env.io import staged_folder

HEADER = "time_s,cmd_left_torque_nm,cmd_right_torque_nm,vx_m_s"
GOOD_ROWS = ["0,0,0,0", "0.5,1000,1000,0.1", "1,1000,1000,0.2"]
SPEC = {"name": "t", "inputs": "side_torque"}


def _csv(*rows: str, header: str = HEADER) -> str:
    return "\n".join([header, *rows]) + "\n"


def _test(folder: Path, csv_text: str | None, spec: dict | None = None) -> Path:
    folder.mkdir(parents=True)
    (folder / "test.yaml").write_text(yaml.safe_dump(spec or SPEC))
    if csv_text is not None:
        (folder / "signals.csv").write_text(csv_text)
    return folder


# (signals.csv, test.yaml, fragments the message names: file, column or key, row)
CASES = {
    "last time 1e30": (_csv(*GOOD_ROWS[:2], "1e30,1000,1000,0.2"), None,
                       ["signals.csv", "line 4", "column time_s", "1e+30"]),
    "command 1e30": (_csv("0,0,0,0", "0.5,1e30,1000,0.1", "1,1,1,1"), None,
                     ["signals.csv", "line 3", "column cmd_left_torque_nm", "N m"]),
    "speed target 1e6": (
        _csv("0,0,0,0", "0.5,1e6,1,0", header="time_s,cmd_left_speed_rad_s,"
             "cmd_right_speed_rad_s,vx_m_s"), SPEC | {"inputs": "side_speed"},
        ["signals.csv", "line 3", "column cmd_left_speed_rad_s"]),
    "negative brake": (
        _csv("0,0,0,-5,0", "1,1,1,0,1", header=HEADER.replace(",vx", ",cmd_brake_nm,vx")), None,
        ["signals.csv", "line 2", "column cmd_brake_nm"]),
    "command 1e30 in test.yaml": (
        _csv("0,0,0", "1,1,1", header="time_s,cmd_right_torque_nm,vx_m_s"),
        SPEC | {"commands": {"cmd_left_torque_nm": 1e30}},
        ["test.yaml", "commands.cmd_left_torque_nm"]),
    "NaN time": (_csv("0,0,0,0", "nan,1,1,1", "1,1,1,1"), None,
                 ["signals.csv", "line 3", "column time_s", "missing"]),
    "time backwards": (_csv("0,0,0,0", "1,1,1,1", "0.5,1,1,1"), None,
                       ["signals.csv", "line 4", "column time_s", "does not increase"]),
    "negative time": (_csv("-1,0,0,0", *GOOD_ROWS), None, ["signals.csv", "line 2", "time_s"]),
    "measured 1e300": (_csv("0,0,0,0", "0.5,1,1,1e300"), None,
                       ["signals.csv", "line 3", "column vx_m_s"]),
    "measured inf": (_csv("0,0,0,0", "0.5,1,1,inf"), None, ["signals.csv", "line 3", "vx_m_s"]),
    "not a number": (_csv("0,0,0,0", "0.5,1,1,fast"), None,
                     ["signals.csv", "line 3", "column vx_m_s", "'fast'"]),
    "empty file": ("", None, ["signals.csv", "line 1", "empty"]),
    "header only": (_csv(), None, ["signals.csv", "line 2", "no samples"]),
    "one sample": (_csv("0,0,0,0"), None, ["signals.csv", "time_s", "single sample"]),
    "repeated column": (_csv("0,0,0,0,0", header=HEADER + ",vx_m_s"), None,
                        ["signals.csv", "line 1", "vx_m_s"]),
    "unnamed column": (_csv("0,0,0,0,0", "1,1,1,1,1", header=HEADER + ","), None,
                       ["signals.csv", "line 1", "column 5 has no name"]),
    "short row": (_csv("0,0,0,0", "1,1,1"), None, ["signals.csv", "line 3", "3 cells"]),
    "command column without data": (_csv("0,,0,0", "1,,1,1"), None,
                                     ["test.yaml", "inputs", "cmd_left_torque_nm", "without"]),
    "no measured channel": (_csv("0,0,0", "1,1,1", header="time_s,cmd_left_torque_nm,"
                                 "cmd_right_torque_nm"), None,
                            ["signals.csv", "columns", "no measured channel"]),
    "only unknown channels": (_csv("0,0,0,0", "1,1,1,1", header=HEADER.replace("vx_m_s", "foo")),
                              None, ["signals.csv", "columns", "foo"]),
    "no signals and no targets": (
        None, SPEC | {"duration_s": 1, "commands": {"cmd_left_torque_nm": 1,
                                                    "cmd_right_torque_nm": 1}},
        ["test.yaml", "nothing measured"]),
    "missing vehicle file": (_csv(*GOOD_ROWS), SPEC | {"vehicle": "gone.yaml"},
                             ["test.yaml", "vehicle", "gone.yaml"]),
}  # fmt: skip


@pytest.mark.parametrize("case", list(CASES))
def test_bad_data_is_refused_naming_file_column_and_row(case, tmp_path, capsys):
    csv_text, spec, fragments = CASES[case]
    folder = _test(tmp_path / "test", csv_text, spec)
    out = tmp_path / "out"
    code = main(["compare", "--measured", str(folder), "--out", str(out), "--no-iso"])
    err = capsys.readouterr().err
    assert code == 2, err
    assert "Traceback" not in err and all(f in err for f in fragments), err
    assert not out.exists() and list(tmp_path.iterdir()) == [tmp_path / "test"]


@pytest.mark.parametrize(
    "argv",
    [
        ["calibrate", "--params", "chassis.mass=6000:11000"],
        ["discover", "--effects", "rolling_resistance"],
    ],
)
def test_calibrate_and_discover_refuse_a_test_with_nothing_measured(argv, tmp_path, capsys):
    csv_text = _csv("0,0,0", "1,1,1", header="time_s,cmd_left_torque_nm,cmd_right_torque_nm")
    folder = _test(tmp_path / "test", csv_text)
    out = tmp_path / "out"
    code = main([argv[0], "--measured", str(folder), "--out", str(out), *argv[1:]])
    err = capsys.readouterr().err
    assert code == 2 and "no measured channel" in err and "signals.csv" in err, err
    assert not out.exists()


def test_calibrate_refuses_a_parameter_the_test_itself_sets(tmp_path, capsys):
    """The test's overrides are its conditions, applied over every trial value: a parameter
    they set cannot move, and a fit of it would report a value with no error at all."""
    override = "chassis.mass"
    folder = _test(tmp_path / "test", _csv(*GOOD_ROWS), SPEC | {"overrides": {override: 7440.0}})
    out = tmp_path / "out"
    code = main(["calibrate", "--measured", str(folder), "--params", "chassis.mass=6000:11000",
                 "--out", str(out)])  # fmt: skip
    err = capsys.readouterr().err
    assert code == 2 and "test.yaml" in err and f"overrides.{override}" in err, err
    assert not out.exists()


@pytest.mark.parametrize(
    ("interrupt", "code"),
    [(KeyboardInterrupt(), 130), (Interrupted(signal.SIGTERM), 143)],
    ids=["SIGINT", "SIGTERM"],
)
def test_an_interrupted_compare_leaves_no_output(interrupt, code, tmp_path, monkeypatch, capsys):
    folder = _test(tmp_path / "test", _csv(*GOOD_ROWS))
    written = []

    def interrupted_plots(test, rep, c, out):  # report.json and report.md are written by now
        written.extend(p.name for p in Path(out).iterdir())
        raise interrupt

    monkeypatch.setattr("skidsteer_env.measured.report.plot_comparison", interrupted_plots)
    out = tmp_path / "out"
    assert main(["compare", "--measured", str(folder), "--out", str(out), "--no-iso"]) == code
    assert "report.json" in written  # the interruption came after files were written
    assert "no output written" in capsys.readouterr().err
    assert not out.exists() and list(tmp_path.iterdir()) == [tmp_path / "test"]


def test_a_staged_folder_moves_into_place_only_when_complete(tmp_path):
    out = tmp_path / "out"
    with pytest.raises(KeyboardInterrupt), staged_folder(out) as tmp:
        (tmp / "report.json").write_text("{}")
        raise KeyboardInterrupt
    assert list(tmp_path.iterdir()) == []
    with staged_folder(out) as tmp:
        (tmp / "report.json").write_text("1")
        assert not out.exists()
    assert (out / "report.json").read_text() == "1"
    (out / "notes.txt").write_text("mine")  # an existing folder: entries replaced, others kept
    with staged_folder(out) as tmp:
        (tmp / "report.json").write_text("2")
        (tmp / "plots").mkdir()
        (tmp / "plots" / "a.png").write_text("png")
    assert (out / "report.json").read_text() == "2" and (out / "notes.txt").exists()
    assert (out / "plots" / "a.png").exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out"]
