"""A recorded run as a rerun recording (``skidsteer video RUN_DIR --out run.rrd``; the ``rerun``
extra, ``pip install 'skidsteer-env[rerun]'``, a ~190 MB wheel with its viewer), so the 3D scene
and the signals are scrubbed together on one time line (``rerun run.rrd``).

What it holds, on the time line ``time`` (s of the run):

* ``world/terrain``: the terrain as a mesh with vertex colours (soils and relief, as the videos
  paint them), ``world/path``: the course path and its waypoints (static);
* ``world/vehicle``: the vehicle's pose at every recorded sample, with its parts as meshes
  under it, each link (roadarm, wheel, strut housing and rod, the front part of a split chassis)
  an entity whose transform is its joint's, the same kinematic tree as the views' PyBullet body
  (:class:`~skidsteer_env.view.vehicle.VehicleModel`);
* ``signals/...``: speed and its target, SOC, power flows (kW), attitude, cross-track, motor
  torques, as scalar series.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from skidsteer_env.errors import SkidSteerError
from skidsteer_env.view.geometry import Mesh
from skidsteer_env.view.replay import Run, Track
from skidsteer_env.view.vehicle import VehicleModel
from skidsteer_env.wheels import WHEELS

INSTALL_RERUN = "pip install 'skidsteer-env[rerun]'"
SERIES = {  # entity under signals/ -> (column, scale)
    "speed/actual_m_s": ("vx_m_s", 1.0),
    "speed/target_m_s": ("speed_target_m_s", 1.0),
    "soc": ("soc", 1.0),
    "power_kw/engine": ("engine_power_w", 1e-3),
    "power_kw/generator": ("generator_power_w", 1e-3),
    "power_kw/battery": ("battery_power_w", 1e-3),
    "power_kw/bus": ("bus_power_w", 1e-3),
    "attitude_deg/roll": ("roll_deg", 1.0),
    "attitude_deg/pitch": ("pitch_deg", 1.0),
    "attitude_deg/yaw": ("yaw_unwrapped_deg", 1.0),
    "cross_track_m": ("cross_track_m", 1.0),
    **{f"motor_torque_nm/{w}": (f"motor_{w}_torque_nm", 1.0) for w in WHEELS.names},
}


def _rerun():
    try:
        import rerun as rr
    except ImportError:
        raise SkidSteerError(f"a rerun recording needs rerun-sdk: {INSTALL_RERUN}") from None
    return rr


def write_rrd(run: Run, out: str | os.PathLike) -> Path:
    """The rerun recording of ``run`` into ``out`` (module docstring), written under a
    temporary name and renamed when complete."""
    from skidsteer_env.io import atomic_path

    rr = _rerun()
    rec = rr.RecordingStream("skidsteer-env", recording_id=str(run.folder or run.name))
    with atomic_path(out, suffix=".rrd") as tmp:
        rec.save(str(tmp))
        rec.log("world", rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
        _log_terrain(rr, rec, run)
        _log_vehicle(rr, rec, VehicleModel(run.vehicle), run.track)
        _log_signals(rr, rec, run.track)
        rec.flush()
        rec.disconnect()
    return Path(out)


def _mesh(rr, m: Mesh):
    colors = np.round(255 * np.clip(m.colors, 0.0, 1.0)).astype(np.uint8)
    return rr.Mesh3D(
        vertex_positions=m.vertices,
        triangle_indices=m.faces,
        vertex_normals=m.normals,
        vertex_colors=colors,
    )


def _log_terrain(rr, rec, run: Run) -> None:
    from skidsteer_env.view.terrain import TerrainView

    view = TerrainView(run.terrain, run.path, run.drawn_extent)
    rec.log("world/terrain", _mesh(rr, view.colored_mesh()), static=True)
    if run.path is not None:
        p = run.path
        z = run.terrain.surface.height(p[:, 0], p[:, 1]) + 0.15
        points = np.column_stack([p, z])
        rec.log(
            "world/path", rr.LineStrips3D([points], colors=[(255, 237, 89)], radii=0.1), static=True
        )
        rec.log(
            "world/path/waypoints",
            rr.Points3D(points, colors=[(242, 89, 26)], radii=0.2),
            static=True,
        )


def _quaternions(axis: np.ndarray, angle: np.ndarray) -> np.ndarray:
    """(N, 4) quaternions (x, y, z, w) of rotations by ``angle`` (N,) rad about ``axis``."""
    half = 0.5 * angle[:, None]
    return np.concatenate([np.sin(half) * np.asarray(axis, float), np.cos(half)], axis=1)


def _log_vehicle(rr, rec, model: VehicleModel, track: Track) -> None:
    """Static meshes of every part; the base pose and every joint's transform over time."""
    times = [rr.TimeColumn("time", duration=track.time)]
    position, quat, arm, spin, twist = track.arrays()
    base = "world/vehicle"
    rec.log(base, _mesh(rr, model.base), static=True)
    rec.send_columns(
        base, indexes=times, columns=rr.Transform3D.columns(translation=position, quaternion=quat)
    )
    values = model.joint_values(arm, spin, twist)  # (N, links)
    paths = model.entity_paths(base)
    for k, link in enumerate(model.links):
        rec.log(paths[k], _mesh(rr, link.mesh), static=True)
        v = values[:, k]
        offset = np.tile(np.asarray(link.position, float), (len(v), 1))
        if link.prismatic:
            columns = rr.Transform3D.columns(
                translation=offset + v[:, None] * link.axis,
                quaternion=np.tile([0.0, 0.0, 0.0, 1.0], (len(v), 1)),
            )
        else:
            columns = rr.Transform3D.columns(
                translation=offset, quaternion=_quaternions(link.axis, v)
            )
        rec.send_columns(paths[k], indexes=times, columns=columns)


def _log_signals(rr, rec, track: Track) -> None:
    times = [rr.TimeColumn("time", duration=track.time)]
    for entity, (column, factor) in SERIES.items():
        values = track.signals.get(column)
        if values is not None:
            rec.send_columns(
                f"signals/{entity}",
                indexes=times,
                columns=rr.Scalars.columns(scalars=np.asarray(values) * factor),
            )
