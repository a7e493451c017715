"""A run as a rerun recording: read back, its vehicle's link frames are where the views'
PyBullet body puts them (so the simulated ones), its series are the recorded signals, and
without rerun-sdk the error names the extra and nothing is written."""

from __future__ import annotations

import sys

import numpy as np
import pybullet as pb
import pytest

from skidsteer_env.errors import SkidSteerError
from skidsteer_env.measured.run_folder import load_run
from skidsteer_env.scenarios import ScenarioOptions, run_scenario, write_result
from skidsteer_env.view.bullet import MeshFiles
from skidsteer_env.view.vehicle import VehicleModel, VehicleVisual

FLOAT32_TOL = 1e-5  # rerun keeps translations and quaternions in single precision


def _read_back(path) -> tuple[set[str], dict[tuple[str, str], tuple[np.ndarray, np.ndarray]]]:
    """Entity paths of the recording, and every temporal column by (entity, component) as
    (time s, values (N, k)), in time order."""
    chunk = pytest.importorskip("rerun.chunk")
    if not hasattr(chunk, "RrdReader"):
        pytest.skip("this rerun-sdk cannot read a recording back")
    parts: dict[tuple[str, str], list] = {}
    entities = set()
    for ch in chunk.RrdReader(str(path)).store().stream().to_chunks():
        entities.add(ch.entity_path)
        if ch.is_static:
            continue
        batch = ch.to_record_batch()
        t = batch.column("time").cast("int64").to_numpy() * 1e-9
        for name in batch.schema.names:
            if name.startswith(("Transform3D:", "Scalars:")):
                rows = [
                    np.atleast_1d(np.asarray(v[0], dtype=float))
                    for v in batch.column(name).to_pylist()
                ]
                parts.setdefault((ch.entity_path, name), []).append((t, np.array(rows)))
    columns = {}
    for key, pieces in parts.items():
        t = np.concatenate([p[0] for p in pieces])
        v = np.concatenate([p[1] for p in pieces])
        order = np.argsort(t, kind="stable")
        columns[key] = (t[order], v[order])
    return entities, columns


def test_a_rerun_recording_holds_the_replayed_scene_and_the_signals(tmp_path):
    pytest.importorskip("rerun")
    from skidsteer_env.view.rerun_export import write_rrd

    result = run_scenario("skid-turn", ScenarioOptions(params={"duration": 2.0}))
    run = load_run(write_result(result, tmp_path / "skid"))
    out = write_rrd(run, tmp_path / "skid.rrd")
    assert [p.name for p in tmp_path.iterdir() if p.name.startswith(".")] == []
    entities, columns = _read_back(out)
    assert {"/world/terrain", "/world/vehicle", "/signals/soc"} <= entities

    track = run.track
    model = VehicleModel(run.vehicle)
    paths = ["/" + p for p in model.entity_paths("world/vehicle")]
    assert set(paths) <= entities

    def transform(entity: str) -> tuple[np.ndarray, np.ndarray]:
        t, translation = columns[(entity, "Transform3D:translation")]
        _, quaternion = columns[(entity, "Transform3D:quaternion")]
        assert np.allclose(t, track.time, atol=1e-9)  # one transform per recorded sample
        return translation, quaternion

    base = transform("/world/vehicle")
    links = [transform(p) for p in paths]
    client = pb.connect(pb.DIRECT)
    files = MeshFiles()
    worst_p = worst_q = 0.0
    try:
        visual = VehicleVisual(client, model, files)
        for k in range(0, len(track.time), 7):
            pose = track.pose(float(track.time[k]))
            visual.set_pose(pose.position, pose.quaternion, pose.arm, pose.spin, pose.twist)
            p_bullet, q_bullet = visual.link_frames(list(range(len(model.links))))
            world = []  # compose the recording's tree: parent-from-child, as rerun draws it
            for i, link in enumerate(model.links):
                p0, q0 = (base[0][k], base[1][k]) if link.parent < 0 else world[link.parent]
                p, q = pb.multiplyTransforms(p0, q0, links[i][0][k], links[i][1][k])
                world.append((np.array(p), np.array(q)))
            p_rrd = np.array([w[0] for w in world])
            q_rrd = np.array([w[1] for w in world])
            worst_p = max(worst_p, float(np.abs(p_rrd - p_bullet).max()))
            dot = np.abs(np.sum(q_rrd * q_bullet, axis=1))
            worst_q = max(worst_q, float(np.abs(dot - 1.0).max()))
    finally:
        pb.disconnect(client)
        files.close()
    assert worst_p < FLOAT32_TOL and worst_q < FLOAT32_TOL

    _, soc = columns[("/signals/soc", "Scalars:scalars")]
    assert np.allclose(soc[:, 0], track.signals["soc"], rtol=0, atol=1e-12)
    _, bus = columns[("/signals/power_kw/bus", "Scalars:scalars")]
    assert np.allclose(bus[:, 0], 1e-3 * track.signals["bus_power_w"], rtol=1e-12)


def test_without_rerun_the_error_names_the_extra_and_nothing_is_written(monkeypatch, tmp_path):
    from skidsteer_env.view.rerun_export import write_rrd

    result = run_scenario("settle", ScenarioOptions(params={"duration": 0.5}))
    run = load_run(write_result(result, tmp_path / "settle"))
    monkeypatch.setitem(sys.modules, "rerun", None)
    with pytest.raises(SkidSteerError, match=r"pip install 'skidsteer-env\[rerun\]'"):
        write_rrd(run, tmp_path / "settle.rrd")
    assert not (tmp_path / "settle.rrd").exists()
