"""The classical baselines beside the navigator: Stanley and the OSQP MPC (``control``), their
policy names and their tuned settings files."""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
import pytest

from agents.policies import (
    TRACKERS,
    TUNED_FILES,
    tracker_config,
    tracker_env_options,
    tuned_settings,
)
from skidsteer_env.config import load_vehicle
from skidsteer_env.config.trackers import MpcConfig
from skidsteer_env.control.mpc import LinearModelMPC
from skidsteer_env.control.path import Path
from skidsteer_env.control.stanley import Stanley
from skidsteer_env.errors import ConfigError
from skidsteer_env.sim import Simulator

SPEED = 5.0  # m/s
OFFSET = 2.0  # m to the left of the path at the start
RUN_S = 12.0


def _straight() -> Path:
    return Path(np.c_[np.linspace(-5.0, 200.0, 206), np.zeros(206)])


def _drive(cls, offset: float, cfg=None, seconds: float = RUN_S, path=None):
    """The tracker on flat asphalt from ``offset`` m off a straight path, at SPEED: its
    cross-track errors (m) per control step and the tracker."""
    path = path or _straight()
    with Simulator() as sim:
        tracker = cls(path, sim.cfg, cfg, speed=SPEED)
        sim.reset(y=offset, speed=SPEED)
        every = round(1.0 / (tracker.cfg.control_rate * sim.dt))
        errors = []

        def controller(s):
            cmd = tracker(s)
            errors.append(tracker.errors.cross_track)
            return cmd

        sim.run(seconds, controller, control_every=every)
    return np.array(errors), tracker


def _unicycle_overshoot(cls, offset: float) -> float:
    """The overshoot (m past the path) of the same steering law on a no-slip unicycle at SPEED
    whose yaw rate follows the target through a lag tau = 1 / yaw_rate_kp (the loop's gain
    alone; with its feed-forward the loop answers faster): a plant of another form than the
    simulator's."""
    tracker = cls(_straight(), load_vehicle("prototype"), speed=SPEED)
    cfg = tracker.cfg
    tau, dt, sub = 1.0 / cfg.yaw_rate_kp, 1.0 / cfg.control_rate, 20
    x, y, yaw, r, lowest = 0.0, offset, 0.0, 0.0, math.inf
    for _ in range(round(RUN_S / dt)):
        state = SimpleNamespace(position=np.array([x, y, 0.0]), rpy=np.array([0.0, 0.0, yaw]),
                                velocity_body=np.array([SPEED, 0.0, 0.0]),
                                omega_body=np.array([0.0, 0.0, r]))  # fmt: skip
        proj = tracker.path.project(x, y, tracker._s_hint)
        tracker._s_hint = proj.s
        target = tracker.yaw_rate_target(state, proj, SPEED, dt)
        target = min(max(target, -cfg.max_yaw_rate), cfg.max_yaw_rate)
        for _ in range(sub):
            h = dt / sub
            x, y = x + SPEED * math.cos(yaw) * h, y + SPEED * math.sin(yaw) * h
            yaw, r = yaw + r * h, r + (target - r) * h / tau
            lowest = min(lowest, y)
    return max(-lowest, 0.0)


@pytest.mark.parametrize("cls", [Stanley, LinearModelMPC])
def test_a_tracker_returns_to_the_path_from_2_m_without_overshoot_and_mirror_symmetric(cls):
    """From 2 m left of a straight path each tracker closes the offset (within 5 cm after
    12 s, 60 m) and overshoots it by no more than the same law does on a no-slip unicycle with
    the yaw loop's lag, plus 5 % of the offset for what that model leaves out (slip, the
    torque lag and filter). Started 2 m right instead, the track is the mirror image: to
    rounding, until a wheel of the inner side turns backwards under the yaw moment (a switch
    that lets rounding grow), then within 0.5 % of the offset; a sign error moves it by the
    offset."""
    left, tracker = _drive(cls, OFFSET)
    right, _ = _drive(cls, -OFFSET)
    bound = _unicycle_overshoot(cls, OFFSET) + 0.05 * OFFSET
    assert max(-left.min(), 0.0) <= bound
    assert np.abs(left[-20:]).max() < 0.05
    assert left[0] == pytest.approx(OFFSET, abs=0.05)
    # it closes the offset: half of it within 4 s (20 m)
    assert np.abs(left[: round(4.0 * tracker.cfg.control_rate)]).min() < 0.5 * OFFSET
    assert np.abs(left + right).max() < 0.005 * OFFSET


@pytest.mark.parametrize(("max_yaw_rate", "max_lateral_accel"), [(0.2, 4.0), (1.0, 0.9)])
def test_the_mpc_plans_within_its_yaw_rate_yaw_acceleration_and_lateral_bounds(
    monkeypatch, max_yaw_rate, max_lateral_accel
):
    """Through a 20 m radius turn at 5 m/s (path yaw rate 0.25 rad/s) every plan keeps its
    yaw rates within the bound (0.2 rad/s, or 0.9 m/s^2 / 5 m/s = 0.18 rad/s of lateral
    acceleration; the turn asks for more, so the bound is reached), its steps within
    max_yaw_accel h; and OSQP solves every step."""
    th = np.linspace(0.0, math.pi / 2, 60)
    path = Path(np.vstack([np.c_[np.linspace(-5, 20, 26), np.zeros(26)],
                           np.c_[20 + 20 * np.sin(th[1:]), 20 - 20 * np.cos(th[1:])]]))  # fmt: skip
    cfg = MpcConfig(max_yaw_rate=max_yaw_rate, max_yaw_accel=1.0,
                    max_lateral_accel=max_lateral_accel)  # fmt: skip
    plans = []
    original = LinearModelMPC.yaw_rate_target

    def recording(self, *args):
        out = original(self, *args)
        plans.append(self.plan.copy())
        return out

    monkeypatch.setattr(LinearModelMPC, "yaw_rate_target", recording)
    _, mpc = _drive(LinearModelMPC, 0.0, cfg, seconds=8.0, path=path)
    plans = np.array(plans)
    bound = min(max_yaw_rate, max_lateral_accel / SPEED)
    tol = 5e-3  # OSQP's tolerances (1e-4) on the residuals, and the speed near, not at, 5 m/s
    assert mpc.failures == 0
    assert bound * 0.95 < np.abs(plans).max() <= bound + tol
    assert np.abs(np.diff(plans, axis=1)).max() <= cfg.max_yaw_accel * cfg.horizon_step + tol


def test_a_failed_solve_keeps_the_previous_plan_and_is_counted():
    """An iteration limit too small to converge: the solves fail, each is counted, the plan
    shifts and the vehicle still gets finite commands."""
    errors, mpc = _drive(LinearModelMPC, OFFSET, MpcConfig(solver_max_iter=10), seconds=2.0)
    assert mpc.failures > 0
    assert np.all(np.isfinite(errors)) and np.all(np.isfinite(mpc.plan))


@pytest.mark.parametrize(("name", "key"), [
    ("stanley:gain=2", "gain"), ("stanley:control_point=0", "control_point"),
    ("mpc:horizon_steps=1", "horizon_steps"), ("mpc:weight_lateral=-1", "weight_lateral"),
    ("mpc:slip_scale", "slip_scale"),
    ("mpc:env.slip_limit=2", "slip_limit"),  # the environment's own range check
    ("mpc:env.observation_noise=0.1", "env.observation_noise"),  # not between action and wheel
    ("mpc:env.action_type=six", "env.action_type"),
])  # fmt: skip
def test_a_bad_tracker_setting_is_refused_naming_the_key(name, key):
    with pytest.raises(ConfigError) as info:
        tracker_config(name)
        tracker_env_options(name)
    assert key in str(info.value)


def test_tracker_names_give_their_settings():
    cfg = tracker_config("stanley:stanley_gain=2.5,control_point=4")
    assert (cfg.stanley_gain, cfg.control_point) == (2.5, 4.0)
    assert type(tracker_config("mpc")) is MpcConfig
    assert tracker_config("mpc:tuned,slip_scale=0").slip_scale == 0.0


def test_env_items_of_a_tracker_name_are_environment_options_not_tracker_settings():
    name = "mpc:tuned,env.slip_limit=0.5,slip_scale=0,env.slip_gain=0.3"
    assert tracker_env_options(name) == {"slip_limit": 0.5, "slip_gain": 0.3}
    cfg = tracker_config(name)
    assert cfg.slip_scale == 0.0 and cfg.slip_limit is None  # the navigator's own TC stays off
    assert tracker_env_options("mpc:tuned") == {} == tracker_env_options("runs/x/model.zip")


def test_a_tracker_with_env_options_is_stored_apart_and_drives_behind_them():
    """The store keys an episode by the policy's digest: a tracker behind per-wheel traction
    control is another policy; its episode's environment has the option."""
    from skidsteer_env.bench import Settings
    from skidsteer_env.bench.protocol import Task, make_env
    from skidsteer_env.bench.store import policy_digest

    plain, behind = "mpc:tuned", "mpc:tuned,env.slip_limit=0.5"
    assert policy_digest(plain) != policy_digest(behind)
    assert policy_digest(behind) == policy_digest("mpc:tuned,env.slip_limit=0.50")
    course = "procedural:7:0.5:300"
    for name, slip in ((plain, None), (behind, 0.5)):
        env, _ = make_env(Task(name, course, 0, 1), Settings((name,), (course,), 1))
        try:
            assert env.unwrapped.config.slip_limit == slip
        finally:
            env.close()


@pytest.mark.parametrize("name", list(TRACKERS))
def test_the_tuned_files_load_as_policies(name):
    """``NAME:tuned`` is the file's settings; navigator:tuned has traction control on."""
    settings = tuned_settings(name)
    cfg = tracker_config(f"{name}:tuned")
    assert isinstance(cfg, TRACKERS[name][0]) and TUNED_FILES[name].endswith(".yaml")
    assert {k: getattr(cfg, k) for k in settings} == pytest.approx(settings)
    if name == "navigator":
        assert cfg.slip_limit is not None


@pytest.mark.slow("a whole 300 m procedural course per baseline through the benchmark's episode")
@pytest.mark.parametrize("policy", ["stanley:tuned", "mpc:tuned", "navigator:tuned"])
def test_each_tuned_baseline_completes_a_procedural_course(policy):
    from skidsteer_env.bench import Settings
    from skidsteer_env.bench.protocol import Task, run_task

    course = "procedural:7:0.5:300"  # a training-range seed, not one the tuning drove
    result = run_task(Task(policy, course, 0, 11), Settings((policy,), (course,), 1))
    assert result["row"]["outcome"] == "completed"
    assert result["row"]["cross_track_rms_m"] < 0.5


def _faster_than_the_navigator(scales: dict[str, float]):
    """A comparison of policies ``scales`` times the navigator's time on every episode (weight
    0.4 on time: 10 % faster is +0.04), whatever else the comparison holds."""
    import pandas as pd

    from skidsteer_env.bench import analysis

    rows = []
    for k in range(8):
        for policy, scale in ({"navigator": 1.0} | scales).items():
            rows.append({"policy": policy, "course": "c", "episode": k, "success": 1.0,
                         "outcome": "completed", "time_s": 100.0 * scale * (1 + 0.01 * k),
                         "target_time_s": 10.0, "cross_track_rms_m": 0.05,
                         "source_energy_kwh_per_km": 2.0})  # fmt: skip
    episodes = pd.DataFrame(rows)
    for m in analysis.METRICS:
        if m not in episodes:
            episodes[m] = 1.0
    episodes = analysis.add_composite(episodes.drop(columns="composite"))
    return SimpleNamespace(comparison=analysis.comparison(episodes, seed=0))


def test_tuning_scores_each_setting_against_the_navigator_not_against_another_setting():
    from skidsteer_env.bench.tuning import _overall

    scores = _overall(_faster_than_the_navigator({"mpc:a=1": 0.9, "mpc:a=2": 0.8}))
    assert scores["mpc:a=1"]["delta"] == pytest.approx(0.04, abs=2e-3)
    assert scores["mpc:a=2"]["delta"] == pytest.approx(0.08, abs=2e-3)


def test_the_best_tuning_point_is_shipped_only_if_it_beats_the_defaults_on_fresh_seeds():
    from skidsteer_env.bench.tuning import kept

    worse = _faster_than_the_navigator({"mpc": 0.8, "mpc:a=1": 0.9})
    name, gain = kept(worse, "mpc:a=1", "mpc")
    assert name == "mpc" and gain["delta"] == pytest.approx(-0.04, abs=2e-3)
    better = _faster_than_the_navigator({"mpc": 0.9, "mpc:a=1": 0.8})
    assert kept(better, "mpc:a=1", "mpc")[0] == "mpc:a=1"
    assert kept(better, "mpc", "mpc") == ("mpc", None)


def test_the_smooth_heading_follows_an_arc_where_the_segment_heading_steps():
    radius, spacing = 25.0, 1.0
    angles = np.arange(0.0, 1.5, spacing / radius)
    path = Path(radius * np.c_[np.sin(angles), 1.0 - np.cos(angles)])
    s = np.linspace(2.0, path.length - 2.0, 400)
    tangent = s / radius  # an arc from heading 0: the tangent turns 1/R per metre
    stepped = np.array([path.heading_at(x) for x in s])
    smooth = np.array([path.smooth_heading_at(x) for x in s])
    assert np.max(np.abs(stepped - tangent)) > 0.3 * spacing / radius  # off by up to half a step
    assert np.max(np.abs(smooth - tangent)) < 0.05 * spacing / radius
    at = path.s[5]  # across a waypoint: the segment heading jumps, the smooth one does not
    jump = abs(path.smooth_heading_at(at + 1e-6) - path.smooth_heading_at(at - 1e-6))
    assert jump < 1e-5 and abs(path.heading_at(at + 1e-6) - path.heading_at(at - 1e-6)) > 0.03


def _torque_steps_and_tracking(policy: str, course: str, metres: float) -> tuple[float, float]:
    """Step-to-step std of the side torques (of the maximum) and cross-track RMS (m) of
    ``policy`` over the first ``metres`` of ``course``, through the benchmark's episode."""
    import dataclasses

    from skidsteer_env.bench import Settings
    from skidsteer_env.bench.protocol import Task, episode_seed, make_env

    settings = dataclasses.replace(Settings((policy,), (course,), 1), max_distance=metres)
    env, tracker = make_env(Task(policy, course, 0, episode_seed(0, course, 0)), settings)
    try:
        obs, _ = env.reset(seed=episode_seed(0, course, 0))
        actions, errors, done, start = [], [], False, True
        while not done:
            action, _ = tracker.predict(obs, None, np.array([start]), True)
            obs, _, terminated, truncated, info = env.step(action)
            actions.append(action)
            errors.append(info["cross_track_m"])
            done, start = terminated or truncated, False
        assert info["outcome"] == "completed"
    finally:
        env.close()
    return float(np.diff(np.array(actions), axis=0).std()), float(
        np.sqrt(np.mean(np.square(errors)))
    )


@pytest.mark.slow("drives each steering tracker twice over 200 m of a procedural training course")
@pytest.mark.parametrize(
    ("smooth", "stepped"),
    [("mpc:yaw_time_constant=0.2,smooth_heading=true",  # the loop's own lag, measured
      "mpc:yaw_time_constant=null,smooth_heading=false"),  # tau = 1/kp and the steps
     ("stanley:smooth_heading=true", "stanley:smooth_heading=false")],
)  # fmt: skip
def test_a_tracker_on_the_smooth_path_heading_does_not_chatter_and_tracks_no_worse(smooth, stepped):
    """The segment heading steps at every waypoint; so does a law that reads it, and the MPC
    whose yaw-rate model is slower than its loop (1/kp) swings on top of that."""
    course = "procedural:12345:0.6:400"  # a training-range seed
    before = _torque_steps_and_tracking(stepped, course, 200.0)
    after = _torque_steps_and_tracking(smooth, course, 200.0)
    assert after[0] < 0.5 * before[0]  # the torque no longer swings from step to step
    assert after[1] <= 1.1 * before[1]  # and the tracking is no worse
