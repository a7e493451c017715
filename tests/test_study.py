"""Trade studies (``skidsteer sweep``, ``skidsteer_env.study``): designs, checks, followers,
derived metrics, backends giving the same table, resume after a kill, failed runs."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import yaml

from skidsteer_env.cli import main
from skidsteer_env.config import load_vehicle
from skidsteer_env.errors import ConfigError
from skidsteer_env.study import expand, load_study, run
from skidsteer_env.study.metrics import derived_metrics, energy_per_km_kwh, mobility, sinkage
from skidsteer_env.study.table import pareto_front

FLAT_2X2 = {
    "name": "flat-2x2",
    "run": {"course": "flat", "max_distance": 200},
    "factors": {"speed": [6, 8], "chassis.mass": [7440, 8440]},
    "metrics": ["completed", "distance_m", "time_s", "fuel_l", "energy_per_km_kwh", "mobility"],
    "pareto": ["fuel_l", "time_s"],
}


def settle_study(durations: list, name: str = "settle") -> dict:
    """Short settle maneuvers (fast runs for the bookkeeping tests)."""
    return {
        "name": name,
        "run": {"maneuver": "settle"},
        "factors": {"params.duration": durations},
        "metrics": ["at_rest", "final_speed_m_s", "load_error_pct"],
    }


def write_study(path: Path, data: dict) -> Path:
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


def results(folder: Path) -> dict[str, dict]:
    return {p.parent.name: json.loads(p.read_text()) for p in folder.glob("runs/*/result.json")}


# -- designs and checks (no simulation) -------------------------------------------------------


def test_grid_crosses_the_factors_first_slowest_and_list_pairs_them():
    study = {
        "run": {"course": "flat"},
        "factors": {"speed": [4, 5, 6], "terrain": ["sand", "clay"]},
    }
    grid = expand(load_study(study)).runs
    assert [(r.factors["speed"], r.factors["terrain"]) for r in grid] == [
        (4, "sand"),
        (4, "clay"),
        (5, "sand"),
        (5, "clay"),
        (6, "sand"),
        (6, "clay"),
    ]
    listed = load_study(
        study | {"design": "list", "factors": {"speed": [4, 5], "terrain": ["sand", "clay"]}}
    )
    assert [tuple(r.factors.values()) for r in expand(listed).runs] == [(4, "sand"), (5, "clay")]


def test_latin_hypercube_has_one_sample_per_stratum_and_follows_its_seed():
    n = 12
    study = {
        "run": {"course": "flat"},
        "design": "lhs",
        "samples": n,
        "seed": 3,
        "factors": {
            "chassis.mass": {"range": [7000, 9400]},
            "speed": {"range": [2.0, 16.0], "log": True},
            "power.battery.cells_parallel": {"range": [2, 7], "integer": True},
        },
    }
    runs = expand(load_study(study)).runs
    mass = np.array([r.factors["chassis.mass"] for r in runs])
    speed = np.array([r.factors["speed"] for r in runs])
    assert sorted(np.floor((mass - 7000) / 2400 * n).astype(int)) == list(range(n))
    log_u = (np.log(speed) - np.log(2.0)) / (np.log(16.0) - np.log(2.0))
    assert sorted(np.floor(log_u * n).astype(int)) == list(range(n))
    cells = [r.factors["power.battery.cells_parallel"] for r in runs]
    assert all(isinstance(c, int) and 2 <= c <= 7 for c in cells)
    assert set(cells) == set(range(2, 8))  # 12 strata over 6 integers: each twice
    again = [r.factors for r in expand(load_study(study)).runs]
    other = [r.factors for r in expand(load_study(study | {"seed": 4})).runs]
    assert again == [r.factors for r in runs] and other != again


def test_run_ids_are_a_stable_function_of_the_run():
    base = {"run": {"course": "flat", "max_distance": 200}, "factors": {"speed": [5, 6]}}
    ids = [r.id for r in expand(load_study(base)).runs]
    assert ids == [r.id for r in expand(load_study(base)).runs]
    assert len(set(ids)) == 2 and ids[0].startswith("speed=5-")
    more = base | {"factors": {"speed": [4, 5, 6]}}
    assert set(ids) < {r.id for r in expand(load_study(more)).runs}  # old runs keep their folders
    heavier = base | {"overrides": {"chassis.mass": 8000}}
    assert not set(ids) & {r.id for r in expand(load_study(heavier)).runs}
    twice = base | {"design": "list", "factors": {"speed": [5, 5, 6]}}
    plan = expand(load_study(twice))
    assert plan.points == 3 and [r.id for r in plan.runs] == ids  # identical points: one run


BAD_STUDIES = [
    (
        {"factors": {"power.battery.cells_paralel": [3, 4]}},
        "factors.power.battery.cells_paralel",
        "unknown key",
    ),
    (
        {"factors": {"power.battery.cells_parallel": [3, 0]}},
        "factors.power.battery.cells_parallel",
        ">= 1",
    ),
    (
        {"factors": {"chassis.mass": {"range": [9000, 7000], "steps": 3}}},
        "factors.chassis.mass.range",
        "lo < hi",
    ),
    ({"factors": {"terrain": ["sand", "mud"]}}, "factors.terrain", "unknown soil"),
    ({"factors": {"speed": [5, 30]}}, "factors.speed", "(0, 25]"),
    ({"design": "lhs", "factors": {"speed": {"range": [2, 5]}}}, "samples", "needs samples"),
    ({"pareto": ["fuel_l", "time"]}, "pareto.y", "not a metric"),
    ({"factorz": {}}, "factorz", "unknown key"),
    (
        {"factors": {"g": {"scale": ["power.engine.max_torq"], "values": [1.5]}}},
        "factors.g.scale",
        "no vehicle key",
    ),
    ({"run": {"course": "no-such-course"}}, "run.course", "no such course"),
    (
        {"follow": ["chassis_inertia"], "factors": {"chassis.inertia": [[1, 2, 3]]}},
        "follow",
        "also follows",
    ),
]


@pytest.mark.parametrize(("change", "key", "problem"), BAD_STUDIES)
def test_a_bad_study_stops_before_anything_runs_naming_file_and_key(
    tmp_path, capsys, change, key, problem
):
    base_run = {"course": "flat", "max_distance": 100}
    data = {"run": base_run, "factors": {"speed": [5]}, "metrics": ["fuel_l", "time_s"]} | change
    data["run"] = base_run | change.get("run", {})
    path = write_study(tmp_path / "bad.yaml", data)
    with pytest.raises(ConfigError) as err:
        expand(load_study(path))
    assert str(path) in str(err.value) and key in str(err.value) and problem in str(err.value)
    out = tmp_path / "out"
    assert main(["sweep", str(path), "--out", str(out)]) == 2
    assert key in capsys.readouterr().err
    assert not out.exists()


# -- followers, scale factors, derived metrics --------------------------------------------------


def test_battery_mass_and_chassis_inertia_follow_only_when_asked():
    proto = load_vehicle("prototype")
    b = proto.power.battery
    per_string = b.cells_series * b.thermal.mass_per_cell_kg  # 192 x 0.378 kg
    study = {"run": {"course": "flat"}, "factors": {"power.battery.cells_parallel": [3, 6]}}

    def chassis(follow):
        runs = expand(load_study(study | {"follow": follow})).runs
        cfgs = [type(proto).model_validate(r.spec["vehicle"]) for r in runs]
        return [(c.chassis.mass, c.chassis.inertia, c.power.battery.cells_parallel) for c in cfgs]

    literal = chassis([])
    assert [m for m, _, _ in literal] == [proto.chassis.mass] * 2  # --set stays literal
    followed = chassis(["battery_mass"])
    assert followed[0][0] == proto.chassis.mass  # the file's own pack: no change
    assert followed[1][0] == pytest.approx(proto.chassis.mass + 3 * per_string, rel=1e-12)
    assert followed[1][1] == proto.chassis.inertia and followed[1][2] == 6
    both = chassis(["battery_mass", "chassis_inertia"])
    ratio = both[1][0] / proto.chassis.mass
    assert both[1][1] == pytest.approx([i * ratio for i in proto.chassis.inertia], rel=1e-12)


def test_a_scale_factor_sizes_the_genset_like_advisor():
    from skidsteer_env.config import VehicleConfig
    from skidsteer_env.power.generator import Genset

    keys = [
        "power.engine.max_torque_nm",
        "power.engine.bsfc_torque_nm",
        "power.engine.friction.torque_nm",
        "power.generator.max_torque.torque_nm",
        "power.generator.efficiency.torque_nm",
    ]
    study = {"run": {"course": "flat"}, "factors": {"genset": {"scale": keys, "values": [1, 1.5]}}}
    cfgs = [VehicleConfig.model_validate(r.spec["vehicle"]) for r in expand(load_study(study)).runs]
    gensets = [Genset(c.power.engine, c.power.generator) for c in cfgs]
    assert gensets[1].peak_power_w / gensets[0].peak_power_w == pytest.approx(1.5, rel=1e-6)
    assert gensets[1].peak_power_w > 80e3  # 1.5 x the prototype's ~57 kW
    bsfc = [g.line_bsfc_g_per_kwh[g.line_bsfc_g_per_kwh < np.inf].min() for g in gensets]
    assert bsfc[1] == pytest.approx(bsfc[0], rel=0.02)  # the map's shape (best BSFC) is kept


def test_derived_metrics_from_summary_and_signals():
    t = np.linspace(0.0, 10.0, 101)
    sig = {"time_s": t, "vx_m_s": np.full_like(t, 4.0), "speed_target_m_s": np.full_like(t, 5.0)}
    for i, w in enumerate(("LF", "LM", "LR", "RF", "RM", "RR")):
        sig[f"wheel_{w}_sinkage_m"] = np.full_like(t, 0.01 * (i + 1))
        sig[f"wheel_{w}_slip"] = np.full_like(t, 0.1 if i < 3 else -0.3)
        sig[f"wheel_{w}_speed_rad_s"] = np.full_like(t, 10.0)
    summary = {"distance_m": 40.0, "energy": {"fuel_kwh": 2.0, "battery_kwh": -0.5}}
    assert energy_per_km_kwh(summary) == pytest.approx(1.5 / 0.04)
    assert energy_per_km_kwh({"distance_m": 0.2, "energy": summary["energy"]}) is None
    assert mobility(summary, sig) == pytest.approx(40.0 / 50.0)
    assert sinkage(sig) == pytest.approx({"mean_sinkage_m": 0.035, "max_sinkage_m": 0.06})
    proto = load_vehicle("prototype")
    d = derived_metrics(summary, sig, proto)
    assert d["mean_slip"] == pytest.approx(0.2)
    assert d["vehicle_mass_kg"] == pytest.approx(proto.total_mass)
    assert 50.0 < d["genset_peak_kw"] < 65.0  # the ~58 kW genset (assets/power/default.yaml)


def test_pareto_front_keeps_the_runs_no_other_beats_on_both():
    table = pd.DataFrame(
        {
            "fuel": [1.0, 2.0, 3.0, 4.0, 2.0, 5.0],
            "time": [5.0, 3.0, 4.0, 1.0, 3.0, 0.5],
            "status": ["ok"] * 5 + ["failed"],
        }
    )
    assert pareto_front(table, "fuel", "time").tolist() == [True, True, False, True, True, False]
    table["speed"] = -table["time"]  # maximising speed is minimising time
    maxed = pareto_front(table, "fuel", "speed", ("speed",)).tolist()
    assert maxed == [True, True, False, True, True, False]


# -- running studies ---------------------------------------------------------------------------


@pytest.mark.slow("starts a Ray cluster and runs the study twice")
def test_local_and_ray_backends_give_the_same_table(tmp_path, capsys):
    study = write_study(tmp_path / "flat.yaml", FLAT_2X2)
    local = run(study, backend="local", jobs=2, out=tmp_path / "local", progress=False)
    assert (
        main(
            ["sweep", str(study), "--out", str(tmp_path / "ray"), "--backend", "ray", "--jobs", "2"]
        )
        == 0
    )
    ray_table = pd.read_parquet(tmp_path / "ray" / "results.parquet")
    pd.testing.assert_frame_equal(local, ray_table, check_exact=True, check_dtype=False)
    csv = [(tmp_path / d / "results.csv").read_bytes() for d in ("local", "ray")]
    assert csv[0] == csv[1]
    assert local["completed"].all() and (local["distance_m"] > 199.0).all()
    by = local.set_index(["speed", "chassis.mass"])
    # the mass took effect (energy, not fuel: in 200 m the default soc-follower leaves it all
    # to the battery, the genset's goal being the bus power through a 500 s filter)
    e = "energy_per_km_kwh"
    assert by.loc[(6, 8440), e] > by.loc[(6, 7440), e]
    assert by.loc[(8, 7440), "time_s"] < by.loc[(6, 7440), "time_s"]  # so did the speed
    for folder in ("local", "ray"):
        out = tmp_path / folder
        assert (out / "report.md").read_text().count("speed=") >= 4
        assert (out / "plots" / "fuel_l.png").stat().st_size > 10_000
        assert (out / "plots" / "pareto.png").exists()
    assert {r["pid"] for r in results(tmp_path / "local").values()}.isdisjoint({os.getpid()})


@pytest.mark.slow("a study killed in a subprocess and resumed")
def test_a_killed_study_resumes_and_ends_with_every_run_exactly_once(tmp_path):
    durations = [15.0, 16.0, 17.0, 18.0, 19.0, 20.0]  # ~0.5 s each: the kill lands mid-study
    study = write_study(tmp_path / "settle.yaml", settle_study(durations))
    out = tmp_path / "out"
    cmd = [
        sys.executable,
        "-m",
        "skidsteer_env.cli",
        "sweep",
        str(study),
        "--out",
        str(out),
        "--jobs",
        "1",
    ]
    proc = subprocess.Popen(
        cmd, start_new_session=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL
    )
    deadline = time.monotonic() + 120.0
    try:
        while not results(out) and time.monotonic() < deadline and proc.poll() is None:
            time.sleep(0.02)
    finally:
        os.killpg(proc.pid, signal.SIGKILL)  # the study and its worker, mid-run
        proc.wait()
    before = results(out)
    assert 1 <= len(before) < len(durations)
    table = run(study, jobs=1, out=out, progress=False)
    after = results(out)
    assert sorted(table["params.duration"]) == durations and table["run_id"].is_unique
    assert (table["status"] == "ok").all() and table["at_rest"].all()
    assert all(after[k] == v for k, v in before.items())  # finished runs were not run again
    timing = json.loads((out / "timing.json").read_text())
    assert timing["runs_this_session"] == len(durations) - len(before)
    assert len(after) == len(durations)


@pytest.mark.slow("a study of several whole runs")
def test_a_failing_run_is_reported_and_the_others_finish(tmp_path, capsys):
    study = write_study(tmp_path / "s.yaml", settle_study([0.5, "not-a-number", 0.6]))
    out = tmp_path / "out"
    assert main(["sweep", str(study), "--out", str(out), "--jobs", "2"]) == 1
    table = pd.read_csv(out / "results.csv")
    assert list(table["status"]) == ["ok", "failed", "ok"]
    bad = table.iloc[1]
    assert "duration" in bad["error"] and "not-a-number" in bad["error"]
    assert np.isnan(bad["final_speed_m_s"])  # no value, not a made-up one
    assert table.loc[[0, 2], "final_speed_m_s"].notna().all()
    folder = out / "runs" / bad["run_id"]
    assert "Traceback" in (folder / "error.txt").read_text()
    assert not (folder / "summary.json").exists()
    assert "not-a-number" in (out / "report.md").read_text()
    assert main(["sweep", str(study), "--out", str(out)]) == 1  # kept, not run again
    assert json.loads((out / "timing.json").read_text())["runs_this_session"] == 0


def test_dry_run_and_limit(tmp_path, capsys):
    study = write_study(tmp_path / "s.yaml", settle_study([0.3, 0.4, 0.5, 0.6]))
    out = tmp_path / "out"
    assert main(["sweep", str(study), "--dry-run"]) == 0
    listing = capsys.readouterr().out
    assert "4 runs" in listing and listing.count("todo") == 4 and not out.exists()
    assert main(["sweep", str(study), "--out", str(out), "--limit", "2", "--jobs", "1"]) == 0
    assert len(results(out)) == 2 and len(pd.read_csv(out / "results.csv")) == 2
    main(["sweep", str(study), "--out", str(out), "--dry-run"])
    assert capsys.readouterr().out.count("todo") == 2
    typo = write_study(
        tmp_path / "typo.yaml",
        settle_study([0.3, 0.4, 0.5, 0.6]) | {"metrics": ["at_rest", "final_sped_m_s"]},
    )
    with pytest.raises(ConfigError, match=r"metrics\.1.*final_sped_m_s.*final_speed_m_s"):
        run(typo, out=out, progress=False)  # checked against the stored runs before running
    assert len(results(out)) == 2


def test_ray_backend_without_ray_is_a_clear_error(tmp_path, capsys, monkeypatch):
    monkeypatch.setitem(sys.modules, "ray", None)  # import ray -> ImportError
    study = write_study(tmp_path / "s.yaml", settle_study([0.3]))
    out = tmp_path / "out"
    assert main(["sweep", str(study), "--out", str(out), "--backend", "ray"]) == 2
    err = capsys.readouterr().err
    assert "pip install" in err and "Traceback" not in err
    assert not out.exists()


def _children(pid: int) -> set[int]:
    """Process ids whose parent is ``pid`` (Linux /proc)."""
    kids = set()
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        if int(fields[1]) == pid:
            kids.add(int(stat.parent.name))
    return kids


def _alive(pid: int) -> bool:
    try:
        fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    except OSError:
        return False
    return fields[0] != "Z"


@pytest.mark.skipif(not Path("/proc").is_dir(), reason="reads process parents from /proc")
@pytest.mark.slow("a study stopped by SIGTERM in a subprocess and resumed")
def test_sigterm_stops_the_workers_keeps_finished_runs_and_a_resume_repeats_nothing(tmp_path):
    durations = [3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0, 10.0]
    study = write_study(tmp_path / "settle.yaml", settle_study(durations))
    out = tmp_path / "out"
    cmd = [sys.executable, "-m", "skidsteer_env.cli", "sweep", str(study), "--out", str(out)]
    proc = subprocess.Popen(
        [*cmd, "--jobs", "2"], stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True
    )
    deadline = time.monotonic() + 180.0
    while not results(out) and time.monotonic() < deadline and proc.poll() is None:
        time.sleep(0.02)
    children = _children(proc.pid)  # two workers and the resource tracker
    proc.send_signal(signal.SIGTERM)  # the driver alone, as a scheduler or `kill` sends it
    _, stderr = proc.communicate(timeout=60)
    assert proc.returncode == 143, stderr
    assert "SIGTERM" in stderr and "workers are stopped" in stderr and "Traceback" not in stderr
    assert len(children) >= 3
    gone_by = time.monotonic() + 10.0
    while any(_alive(p) for p in children) and time.monotonic() < gone_by:
        time.sleep(0.05)
    assert not any(_alive(p) for p in children)
    before = results(out)
    assert 1 <= len(before) < len(durations)
    assert f"{len(before)} finished runs are kept" in stderr
    table = run(study, jobs=1, out=out, progress=False)
    after = results(out)
    assert (table["status"] == "ok").all() and sorted(table["params.duration"]) == durations
    assert all(after[k] == v for k, v in before.items())  # finished runs were not run again
    timing = json.loads((out / "timing.json").read_text())
    assert timing["runs_this_session"] == len(durations) - len(before)
