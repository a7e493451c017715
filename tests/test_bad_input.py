"""Every bad value is refused where it enters, with a message naming the option and what is
allowed: the CLI exits 2 with no traceback and no output folder, the environment raises at
construction (not at a reset, mid-training)."""

from __future__ import annotations

import gymnasium as gym
import pytest

import skidsteer_env  # noqa: F401  (registers the environment)
from skidsteer_env.cli import main
from skidsteer_env.envs import ENV_ID

BIG_COURSE = """id: big
name: a 1000 km course
closed: false
waypoints: [[0, 0], [1000000, 0]]
default_speed_m_s: 5
soils: [{from_m: 0, soil: asphalt}]
"""

# (arguments, a fragment the message must contain: the option and what is allowed)
CLI_CASES = [
    (
        ["scenario", "settle", "--set", "chassis.mass=.inf"],
        "chassis.mass: Input should be a finite",
    ),
    (["scenario", "settle", "--set", "tire.radius=.inf"], "tire.radius: Input should be a finite"),
    (["run", "--course", "flat", "--set", "tire.radius=.nan"], "tire.radius"),
    (["scenario", "accel", "--speed", "-10"], "speed: Input should be greater than 0"),
    (["scenario", "accel", "--speed", "nan"], "speed: Input should be a finite number"),
    (["scenario", "accel", "--param", "speed=abc"], "speed: Input should be a valid number"),
    (["scenario", "brake", "--speed", "1000"], "speed: Input should be less than or equal to 25"),
    (["scenario", "settle", "--param", "drop=-1"], "drop: Input should be greater than or equal"),
    (["scenario", "settle", "--param", "nosuch=1"], "nosuch: unknown key (allowed: keys duration"),
    (["scenario", "settle", "--speed", "5"], "speed: unknown key (allowed: keys duration, drop"),
    (["scenario", "settle", "--duration", "-1"], "duration: Input should be greater than"),
    (["scenario", "settle", "--duration", "0"], "duration: Input should be greater than"),
    (["scenario", "accel", "--param", "throttle=-1"], "throttle: Input should be greater than 0"),
    (["scenario", "wheel-rig", "--load", "-1"], "load: Input should be greater than or equal to 0"),
    (["scenario", "skid-turn", "--param", "spin_up=20"], "spin_up: 20.0 s (allowed: < duration"),
    (["scenario", "lane-change", "--param", "shift=0"], "shift"),
    (["scenario", "settle", "--terrain", "moon-dust"], "moon-dust: unknown soil name"),
    (["scenario", "settle", "--time-step", "0.02"], "time_step"),
    (["scenario", "settle", "--time-step", "-0.004"], "time_step"),
    (["scenario", "settle", "--log-rate", "nan"], "log_rate"),
    (["scenario", "settle", "--param", "drop"], "--param: drop: has no '='"),
    (["run", "--course", "churchville-b", "--time-step", "0.018"], "time_step"),
    (["run", "--course", "flat", "--speed", "nan"], "--speed: nan is not allowed"),
    (["run", "--course", "flat", "--max-distance", "-10"], "--max-distance: -10 is not allowed"),
    (["run", "--course", "flat", "--max-distance", "0.1"], "--max-distance: 0.1 is not allowed"),
    (["run", "--course", "no-such-course"], "no such course"),
    (["run", "--course", "{big}"], "waypoints: a path 1000 km long (allowed: at most 100 km)"),
    (["perf", "--duration", "-1"], "--duration: -1 is not allowed"),
    (["perf", "--time-step", "0.5"], "time_step"),
    (["perf", "--vector", "4"], "--vector"),
    (["perf", "--env", "--processes", "2"], "--processes"),
    (["perf", "--env", "--vector", "0"], "--vector: 0 is not allowed"),
    (["bench", "--episodes", "0"], "--episodes: 0 is not allowed"),
    (["bench", "--courses", "flat,nowhere"], "no such course"),
    (["bench", "--max-distance", "inf"], "--max-distance: inf is not allowed"),
    (["bench", "--policy", "nosuch.zip"], "no such policy"),
]


@pytest.mark.parametrize(("argv", "fragment"), CLI_CASES, ids=[" ".join(c[0]) for c in CLI_CASES])
def test_the_cli_refuses_bad_values_with_a_message_and_writes_nothing(
    tmp_path, capsys, argv, fragment
):
    big = tmp_path / "big.yaml"
    big.write_text(BIG_COURSE)
    argv = [a.replace("{big}", str(big)) for a in argv]
    out = tmp_path / "out"
    if argv[0] in ("scenario", "run", "bench"):
        argv = [*argv, "--out", str(out)]
    assert main(argv) == 2
    captured = capsys.readouterr()
    assert fragment in captured.err, captured.err
    assert "Traceback" not in captured.err + captured.out
    assert not out.exists()


# (options, a fragment the error must contain)
ENV_CASES = [
    ({"course": 123}, "course: got 123 (int) (allowed: a course id"),
    ({"course": "no-such-course"}, "no such course"),
    ({"vehicle": 42}, "vehicle: got 42 (int)"),
    ({"target_speed": "fast"}, "target_speed: got 'fast'"),
    ({"target_speed": -3.0}, "target_speed: got -3.0"),
    ({"terrain": 5}, "terrain: got 5 (int)"),
    ({"terrain": "moon-dust"}, "moon-dust: unknown soil name"),
    ({"random_difficulty": -1}, "random_difficulty: got -1"),
    ({"random_difficulty": 1.05}, "random_difficulty: got 1.05 (float) (allowed: a finite number"),
    ({"random_length": 1e6}, "random_length: got 1000000.0"),
    ({"random_length": float("nan")}, "random_length: got nan"),
    ({"max_distance": -10}, "max_distance: got -10"),
    ({"max_distance": 0.1}, "max_distance: got 0.1"),
    ({"max_episode_time": float("nan")}, "max_episode_time: got nan"),
    ({"max_episode_time": 0}, "max_episode_time: got 0"),
    ({"reward": {"progress": float("nan")}}, "reward.progress: got nan"),
    ({"reward": {"speed": 1.0}}, "reward.speed: unknown key (allowed: keys progress"),
    ({"reward": [1, 2]}, "reward: got [1, 2]"),
    ({"randomise": {"mass": 1.5}}, "randomise.mass: got 1.5"),
    ({"randomise": {"mass": float("inf")}}, "randomise.mass: got inf"),
    ({"render_width": -5}, "render_width: got -5 (int) (allowed: a whole number in [16, 4096])"),
    ({"render_width": 0}, "render_width: got 0"),
    ({"render_height": 2.5}, "render_height: got 2.5"),
    ({"overrides": {"chassis.mass": float("inf")}}, "chassis.mass: Input should be a finite"),
    ({"overrides": "chassis.mass=1"}, "overrides: got 'chassis.mass=1'"),
    ({"control_rate": 0}, "control_rate: got 0"),
    ({"residual_scale": float("inf")}, "residual_scale: got inf"),
    ({"action_type": "joystick"}, "action_type: 'joystick' (allowed: sides, six, residual)"),
    ({"speed_profile": ((0.0, 3.0), (0.0, 4.0))}, "speed_profile: arc lengths s do not increase"),
]


@pytest.mark.parametrize(("options", "fragment"), ENV_CASES, ids=[str(c[0]) for c in ENV_CASES])
def test_the_env_refuses_bad_options_at_construction(options, fragment):
    with pytest.raises(ValueError) as err:
        gym.make(ENV_ID, **options)
    assert fragment in str(err.value)


def test_unknown_env_options_are_a_type_error_naming_them():
    with pytest.raises(TypeError, match=r"unknown options \['speed_limit'\]"):
        gym.make(ENV_ID, course="flat", speed_limit=3)


def test_a_bad_render_mode_is_refused():
    with pytest.raises(ValueError, match="render_mode: 'video'"):
        gym.make(ENV_ID, course="flat", render_mode="video")
