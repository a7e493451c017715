"""The views: a replay puts every link where the simulation had it, a video has the frames its
length and rate say, and a course frame shows vehicle, terrain and sky as different things."""

from __future__ import annotations

import math
import sys

import numpy as np
import pybullet as pb
import pytest

from skidsteer_env.config import load_vehicle
from skidsteer_env.errors import SkidSteerError
from skidsteer_env.measured.run_folder import load_run
from skidsteer_env.scenarios import ScenarioOptions, run_scenario, write_result
from skidsteer_env.sim import Simulator
from skidsteer_env.vehicle.drive import DriveCommand
from skidsteer_env.view.bullet import MeshFiles
from skidsteer_env.view.cameras import Camera
from skidsteer_env.view.replay import Track
from skidsteer_env.view.scene import Pose, Scene, pose_of
from skidsteer_env.view.vehicle import VehicleVisual

# PyBullet hands link frames back in single precision (2^-23 relative): 1e-6 m at a few metres
FRAME_TOL_M = 1e-6
QUAT_TOL = 1e-6


def _drive_and_capture(overrides=None) -> tuple[Simulator, dict, list]:
    """2 s of a turn on asphalt, recording; PyBullet's own arm and wheel link frames at every
    recorded row (captured by a signal hook, after the substep's forward kinematics)."""
    sim = Simulator("prototype", overrides=overrides)
    sim.reset(yaw=0.4)
    links = [*sim.body.arm_joints, *sim.body.wheel_joints]
    frames = []

    def capture() -> dict:
        states = pb.getLinkStates(sim.body.body, links, computeForwardKinematics=1,
                                  physicsClientId=sim.client)  # fmt: skip
        frames.append((np.array([s[4] for s in states]), np.array([s[5] for s in states])))
        return {}

    sim.signal_hooks = [capture]
    sim.start_recording()
    sim.run(2.0, DriveCommand.speeds(9.0, -2.0))
    return sim, sim.signals(), frames


@pytest.mark.parametrize("overrides", [None, {"effects.chassis_torsion.stiffness_nm_per_rad": 1e5}])
def test_replayed_link_frames_are_the_simulated_ones(overrides):
    sim, signals, frames = _drive_and_capture(overrides)
    track = Track(signals)
    client = pb.connect(pb.DIRECT)
    files = MeshFiles()
    try:
        visual = VehicleVisual(client, sim.vehicle_cfg, files)
        links = visual.arm_joints + visual.wheel_joints
        worst_p = worst_q = 0.0
        for t, (p_sim, q_sim) in zip(track.time, frames, strict=True):
            pose = track.pose(float(t))
            visual.set_pose(pose.position, pose.quaternion, pose.arm, pose.spin, pose.twist)
            p, q = visual.link_frames(links)
            worst_p = max(worst_p, float(np.abs(p - p_sim).max()))
            worst_q = max(worst_q, float(np.abs(np.abs(np.sum(q * q_sim, axis=1)) - 1.0).max()))
    finally:
        pb.disconnect(client)
        files.close()
        sim.close()
    assert len(frames) == len(track.time) == 100  # 2 s at the 50 Hz log rate
    assert worst_p < FRAME_TOL_M and worst_q < QUAT_TOL


def test_a_run_folder_replays_its_recorded_poses(tmp_path):
    """Through signals.csv (9 significant digits) the replayed poses are the recorded ones."""
    options = ScenarioOptions(params={"duration": 2.0})
    result = run_scenario("skid-turn", options)
    run = load_run(write_result(result, tmp_path / "skid"))
    memory = Track(result.signals)
    assert np.allclose(run.track.time, memory.time, rtol=0, atol=1e-9)
    for t_csv, t in zip(run.track.time[::10], memory.time[::10], strict=True):
        a, b = run.track.pose(float(t_csv)), memory.pose(float(t))
        assert np.allclose(a.position, b.position, atol=1e-6)
        assert np.allclose(a.quaternion, b.quaternion, atol=1e-8)
        assert np.allclose(a.arm, b.arm, atol=1e-9) and np.allclose(a.spin, b.spin, atol=1e-8)
    mid = 0.5 * (memory.time[3] + memory.time[4])  # between samples: between their positions
    p = memory.pose(float(mid)).position
    assert np.allclose(p, 0.5 * (memory.pose(memory.time[3]).position
                                 + memory.pose(memory.time[4]).position))  # fmt: skip


@pytest.mark.slow("renders and encodes hundreds of frames")
def test_a_ten_second_video_decodes_with_its_frames_and_size(tmp_path):
    imageio_ffmpeg = pytest.importorskip("imageio_ffmpeg")
    from skidsteer_env.view.video import render_video

    result = run_scenario("skid-turn", ScenarioOptions(params={"duration": 10.0}))
    run = load_run(write_result(result, tmp_path / "skid"))
    assert run.track.end - run.track.start == pytest.approx(10.0)
    out = tmp_path / "skid.mp4"
    fps, width, height = 5.0, 160, 120
    video = render_video(run, out, Camera("free", width, height), fps=fps, speed=1.0)
    frames, seconds = imageio_ffmpeg.count_frames_and_secs(str(out))
    assert frames == video.frames == round(10.0 * fps)  # duration x rate
    assert seconds == pytest.approx(10.0, abs=0.05)
    reader = imageio_ffmpeg.read_frames(str(out))
    assert tuple(next(reader)["size"]) == (width, height)
    reader.close()
    assert [p.name for p in tmp_path.iterdir() if p.name.startswith(".")] == []


def test_a_failed_video_leaves_no_file(tmp_path):
    pytest.importorskip("imageio_ffmpeg")
    from skidsteer_env.view.video import write_frames

    def frames():
        yield np.zeros((64, 64, 3), dtype=np.uint8)
        raise RuntimeError("renderer died")

    with pytest.raises(RuntimeError, match="renderer died"):
        write_frames(tmp_path / "v.mp4", frames(), 64, 64, 10.0)
    assert list(tmp_path.iterdir()) == []


def test_without_imageio_ffmpeg_the_error_says_what_to_install(monkeypatch, tmp_path):
    from skidsteer_env.view.video import ffmpeg_writer

    monkeypatch.setitem(sys.modules, "imageio_ffmpeg", None)
    with pytest.raises(SkidSteerError, match=r"pip install 'skidsteer-env\[video\]'"):
        ffmpeg_writer(tmp_path / "v.mp4", 64, 64, 10.0)


def test_view_without_a_display_names_xvfb_run(monkeypatch, tmp_path, capsys):
    from skidsteer_env.cli import main

    monkeypatch.delenv("DISPLAY", raising=False)
    assert main(["view", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert "DISPLAY is not set" in err and "xvfb-run" in err and "Traceback" not in err


def _projected_box(camera: Camera, view, corners: np.ndarray) -> tuple[float, ...]:
    """Pixel box (col0, col1, row0, row1) of world points seen by ``camera``."""
    rel = corners - view.eye
    depth = rel @ view.forward
    t = math.tan(math.radians(camera.fov_deg) / 2.0)
    u = (rel @ view.right) / depth / (t * camera.width / camera.height)
    v = (rel @ view.up) / depth / t
    cols, rows = (u + 1.0) * camera.width / 2.0, (1.0 - v) * camera.height / 2.0
    return cols.min(), cols.max(), rows.min(), rows.max()


@pytest.mark.slow("a course scene built and rendered")
def test_a_course_frame_shows_vehicle_terrain_and_sky_apart():
    """Chase camera on churchville-b: the vehicle's pixels lie where its body projects and are
    olive, not the lean clay's brown; the terrain is soil-coloured with no white or sky-blue
    patches (nothing of the collision ground is in the drawn world); the sky is above it."""
    from skidsteer_env.courses import load_course

    course = load_course("churchville-b")
    sim = Simulator("prototype", terrain=course.terrain)
    x, y, yaw = course.start_pose()
    sim.reset(x=x, y=y, yaw=yaw)
    pose = pose_of(sim)
    camera = Camera("chase", 320, 240)
    with Scene(sim.vehicle_cfg, course.terrain, course.path.points) as scene:
        image, seg = scene.render(pose, camera, segmentation=True)
        bodies = range(pb.getNumBodies(physicsClientId=scene.client))
        assert all(pb.getCollisionShapeData(b, -1, physicsClientId=scene.client) == ()
                   for b in bodies)  # fmt: skip
        vehicle = seg == scene.vehicle_body
        view = camera.view(pose.position, pose.heading, pose.time)
    sim.close()
    terrain, sky = (seg >= 0) & ~vehicle, seg < 0
    rgb = image.astype(float)
    # the body's box and wheels (4.6 x 2.35 x 1.4 m about the reference point) on the picture
    half = np.array([2.6, 1.2, 0.0])
    corners = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-0.75, 1.1)])
    rot = np.array(pb.getMatrixFromQuaternion(pose.quaternion.tolist())).reshape(3, 3)
    world = pose.position + (corners * (half + [0, 0, 1])) @ rot.T
    c0, c1, r0, r1 = _projected_box(camera, view, world)
    rows, cols = np.nonzero(vehicle)
    inside = (cols >= c0 - 2) & (cols <= c1 + 2) & (rows >= r0 - 2) & (rows <= r1 + 2)
    assert vehicle.mean() > 0.01 and inside.mean() > 0.98
    v_rgb, t_rgb, s_rgb = rgb[vehicle].mean(0), rgb[terrain].mean(0), rgb[sky].mean(0)
    assert v_rgb[1] > v_rgb[2] + 15 and v_rgb[1] > v_rgb[0]  # olive: green over red and blue
    assert t_rgb[0] > t_rgb[1] > t_rgb[2]  # clay: red over green over blue
    assert np.linalg.norm(v_rgb - t_rgb) > 40 and np.linalg.norm(t_rgb - s_rgb) > 60
    whitish = rgb[terrain].min(axis=1) > 200
    bluish = rgb[terrain][:, 2] > rgb[terrain][:, 0] + 10
    assert whitish.mean() < 0.002 and bluish.mean() < 0.002
    # a blue sky, and only above the horizon: the camera looks down 16 deg, so the horizon is
    # tan(16 deg) / tan(30 deg) of the half height above the middle row
    _, _, pitch = camera.settings()
    horizon = 0.5 * camera.height * (1 - math.tan(math.radians(-pitch)) / math.tan(math.pi / 6))
    assert sky.mean() > 0.01 and np.nonzero(sky)[0].max() <= horizon + 1
    assert s_rgb[2] > s_rgb[0] + 30


@pytest.mark.slow("two scenes built and rendered")
def test_a_rebuilt_scene_draws_what_a_new_scene_draws():
    """Far along the course the scene builds its world again: the picture is the one a scene
    made there draws (no texture of the first patch left on the second: PyBullet keeps loaded
    textures by file name)."""
    from skidsteer_env.courses import load_course

    course = load_course("churchville-b")
    points = course.path.points
    along = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(points, axis=0).T))])
    poses = []
    for s in (0.0, 60.0):
        x, y = (np.interp(s, along, points[:, k]) for k in (0, 1))
        z = float(course.terrain.surface.height(np.array([x]), np.array([y]))[0]) + 1.0
        poses.append(Pose(np.array([x, y, z]), np.array([0.0, 0.0, 0.0, 1.0]),
                          np.zeros(6), np.zeros(6)))  # fmt: skip
    camera = Camera("top", 160, 120)
    vehicle = load_vehicle("prototype")
    with Scene(vehicle, course.terrain, points) as scene:
        scene.render(poses[0], camera)
        rebuilt = scene.render(poses[1], camera)
        assert scene.rebuilds == 2
    with Scene(vehicle, course.terrain, points) as scene:
        fresh = scene.render(poses[1], camera)
    assert np.abs(rebuilt.astype(int) - fresh.astype(int)).max() <= 1
