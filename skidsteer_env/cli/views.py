"""``skidsteer view`` and ``skidsteer video``: a recorded run in the PyBullet GUI, or as a video,
one frame or a rerun recording; the video of ``skidsteer run --video`` too."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

from skidsteer_env.cli.common import count_arg, number
from skidsteer_env.errors import SkidSteerError


def speed_arg(text: str) -> float:
    """An argparse type: a playback speed (``4`` or ``4x``)."""
    from skidsteer_env.view.video import parse_speed

    return parse_speed(text)


def camera_arg(text: str) -> str:
    """An argparse type: a camera name (chase, side, top or free)."""
    from skidsteer_env.view.cameras import parse_camera

    return parse_camera(text)


def add(sub: argparse._SubParsersAction) -> None:
    """Register ``view`` and ``video``."""
    for name, text in (
        ("view", "play a recorded run in the PyBullet GUI (needs a display)"),
        ("video", "a video of a recorded run (headless), a frame (X.png), a rerun file (X.rrd)"),
    ):
        p = sub.add_parser(name, help=text)
        p.add_argument("run_dir", help="a run folder (test.yaml and signals.csv)")
        p.add_argument(
            "--camera", type=camera_arg, default="chase", help="chase, side, top or free"
        )
        p.add_argument("--speed", type=speed_arg, default=1.0, help="playback speed, e.g. 4x")
        for flag, unit in (("distance", "m"), ("yaw", "deg"), ("pitch", "deg")):
            p.add_argument(f"--{flag}", type=float, default=None, help=f"camera {flag}, {unit}")
        if name == "video":
            p.add_argument(
                "--out",
                required=True,
                help="run.mp4, frame.png (one picture) or run.rrd (rerun recording)",
            )
            p.add_argument("--at", type=float, default=None, help="frame.png: run time, s")
            p.add_argument("--fps", type=number(1.0, 120.0), default=30.0)
            p.add_argument("--width", type=count_arg, default=640, help="pixels (even)")
            p.add_argument("--height", type=count_arg, default=480, help="pixels (even)")
            p.add_argument("--no-overlay", action="store_true", help="no time/speed/SOC/power")
        p.set_defaults(handler=_view if name == "view" else _video)


def _view_camera(args: argparse.Namespace, width: int = 640, height: int = 480):
    from skidsteer_env.view.cameras import Camera

    return Camera(
        args.camera,
        width,
        height,
        distance=getattr(args, "distance", None),
        yaw_deg=getattr(args, "yaw", None),
        pitch_deg=getattr(args, "pitch", None),
    )


def _view(args: argparse.Namespace) -> int:
    import os

    from skidsteer_env.measured.run_folder import load_run
    from skidsteer_env.view.gui import play
    from skidsteer_env.view.scene import NO_DISPLAY

    if not os.environ.get("DISPLAY"):  # before the run's world is built
        raise SkidSteerError(NO_DISPLAY)
    play(load_run(args.run_dir), _view_camera(args), args.speed)
    return 0


def _video(args: argparse.Namespace) -> int:
    from skidsteer_env.measured.run_folder import load_run

    camera = _view_camera(args, args.width, args.height)
    if Path(args.out).suffix.lower() == ".rrd":
        from skidsteer_env.view.rerun_export import write_rrd

        out = write_rrd(load_run(args.run_dir), args.out)
        print(f"rerun recording in {out} (open it with: rerun {out})")
        return 0
    if Path(args.out).suffix.lower() == ".png":
        from skidsteer_env.view.video import write_frame

        run = load_run(args.run_dir)
        out = write_frame(run, args.out, camera, args.at, not args.no_overlay)
        print(f"frame in {out}")
        return 0
    return make_video(args.run_dir, args.out, camera, args.fps, args.speed, not args.no_overlay)


def make_video(run_dir, out, camera, fps: float, speed: float, overlay: bool = True) -> int:
    """The video of the run in ``run_dir`` at ``out`` (fps frames a second of video, ``speed``
    times the run's pace), a progress bar of frames on a terminal."""
    from skidsteer_env.measured.run_folder import load_run
    from skidsteer_env.view.video import frame_times, render_video

    check_video()
    run = load_run(run_dir)
    frame_times(run.track.start, run.track.end, fps, speed)  # the frame count's limit
    bar = _frame_bar()
    result = render_video(run, out, camera, fps, speed, overlay, bar)
    print(f"{result.frames} frames ({result.seconds:.1f} s at {fps:g} fps, {speed:g}x), "
          f"{result.wall_per_frame_s:.3f} s a frame; video in {result.path}")  # fmt: skip
    return 0


def _frame_bar():
    """A progress callback drawing a tqdm bar of frames on stderr (when it is a terminal)."""
    from tqdm import tqdm

    state: dict[str, Any] = {}

    def update(done: int, total: int) -> None:
        if "bar" not in state:
            state["bar"] = tqdm(total=total, unit="frame", leave=False,
                                disable=not sys.stderr.isatty())  # fmt: skip
        state["bar"].update(1)
        if done == total:
            state["bar"].close()

    return update


def check_video() -> None:
    """Before a run that will make a video: imageio-ffmpeg is there (else the install line)."""
    from skidsteer_env.view.video import INSTALL_VIDEO

    try:
        import imageio_ffmpeg  # noqa: F401
    except ImportError:
        raise SkidSteerError(f"a video needs imageio-ffmpeg: {INSTALL_VIDEO}") from None
