"""SkidSteer/CourseFollowing-v0: API checkers, determinism, rendering, the navigator policy,
robustness to random actions, vector envs, resets without growth, and a training smoke run."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pybullet as pb
import pytest

import skidsteer_env  # noqa: F401  (registers the environment)
from agents import NavigatorPolicy, load_policy
from skidsteer_env.envs import ENV_ID
from skidsteer_env.wheels import WHEELS

SHORT = {"course": "flat", "max_distance": 40.0}


def test_passes_the_gymnasium_and_sb3_checkers():
    from gymnasium.utils.env_checker import check_env
    from stable_baselines3.common.env_checker import check_env as sb3_check_env

    env = gym.make(ENV_ID, **SHORT)
    check_env(env.unwrapped, skip_render_check=True)
    sb3_check_env(env.unwrapped)
    env.close()


def _rollout(seed: int, n: int = 30) -> np.ndarray:
    env = gym.make(ENV_ID, course="random", random_length=120.0)
    obs, _ = env.reset(seed=seed)
    rng = np.random.default_rng(7)
    out = [obs]
    for _ in range(n):
        obs, reward, *_ = env.step(rng.uniform(-1, 1, 2).astype(np.float32))
        out.append(np.append(obs, reward))
    env.close()
    return np.concatenate([np.ravel(o) for o in out])


def test_same_seed_same_episode_different_seed_different_course():
    a, b, c = _rollout(3), _rollout(3), _rollout(4)
    np.testing.assert_array_equal(a, b)
    assert not np.array_equal(a, c)


def test_rgb_render_is_a_real_image_of_the_configured_size():
    env = gym.make(ENV_ID, render_mode="rgb_array", render_width=160, render_height=120, **SHORT)
    env.reset(seed=0)
    env.step(np.array([0.2, 0.2], dtype=np.float32))
    img = env.render()
    env.close()
    assert img.shape == (120, 160, 3) and img.dtype == np.uint8
    assert img.std() > 10  # not blank
    r, g, b = (img[..., k].astype(int) for k in range(3))
    body = (g > b + 20) & (g >= r)  # the olive body, seen by the chase camera
    assert body[30:90, 40:120].mean() > 0.02
    sky = b > r + 30  # a blue sky above the horizon (not white: tests/test_views.py)
    assert sky[:20].mean() > 0.5 and sky[90:].mean() < 0.01


def test_navigator_policy_completes_a_short_course_through_the_env():
    env = gym.make(ENV_ID, course="perryman-a", max_distance=80.0)
    policy = load_policy("navigator", env)
    assert isinstance(policy, NavigatorPolicy)
    obs, info = env.reset(seed=0)
    done, terms = False, None
    while not done:
        action, _ = policy.predict(obs)
        obs, reward, terminated, truncated, info = env.step(action)
        assert env.action_space.contains(action)
        done = terminated or truncated
        terms = info["reward_terms"]
    env.close()
    assert info["outcome"] == "completed" and terminated
    assert terms["terminal"] > 0
    assert set(terms) == {"progress", "cross_track", "cross_track_per_metre", "heading",
                          "energy", "attitude", "action_rate", "overspeed", "underspeed",
                          "terminal"}  # fmt: skip


@pytest.mark.slow("thousands of environment steps")
def test_random_actions_for_thousands_of_steps_give_no_nan():
    env = gym.make(ENV_ID, course="random", random_length=100.0, max_episode_time=30.0,
                   action_type="six", randomise={"friction": 0.2, "speed": 0.3})  # fmt: skip
    rng = np.random.default_rng(0)
    env.reset(seed=1)
    for _ in range(2000):
        obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
        assert np.all(np.isfinite(obs)) and np.isfinite(reward)
        assert env.observation_space.contains(obs)
        if terminated or truncated:
            env.reset(seed=int(rng.integers(1 << 30)))
    env.close()


def test_resets_reuse_the_pybullet_world():
    env = gym.make(ENV_ID, course="random", random_length=80.0)
    env.reset(seed=0)
    sim = env.unwrapped.sim
    bodies = pb.getNumBodies(physicsClientId=sim.client)
    for k in range(30):
        env.reset(seed=k)
        env.step(env.action_space.sample())
    assert env.unwrapped.sim is sim  # same simulator, same vehicle
    assert pb.getNumBodies(physicsClientId=sim.client) == bodies  # old grounds removed
    env.close()


@pytest.mark.slow("subprocess vector envs of both libraries")
def test_works_under_gymnasium_and_sb3_vector_envs():
    from stable_baselines3.common.vec_env import SubprocVecEnv

    vec = gym.vector.SyncVectorEnv([lambda: gym.make(ENV_ID, **SHORT)] * 2)
    obs, _ = vec.reset(seed=0)
    obs, reward, *_ = vec.step(np.zeros((2, 2), dtype=np.float32))
    assert obs.shape == (2, 27) and reward.shape == (2,)
    vec.close()
    # workers are fresh processes: the "module:id" form imports the package that registers it
    sub = SubprocVecEnv([lambda: gym.make(f"skidsteer_env:{ENV_ID}", **SHORT)] * 2)
    obs = sub.reset()
    obs, reward, done, info = sub.step(np.zeros((2, 2), dtype=np.float32))
    assert obs.shape == (2, 27)
    sub.close()


def test_bad_options_are_refused():
    with pytest.raises(TypeError, match="unknown options"):
        gym.make(ENV_ID, course="flat", speed_limit=3)
    with pytest.raises(ValueError, match="action_type"):
        gym.make(ENV_ID, course="flat", action_type="joystick")


@pytest.mark.train("a short SB3 training per shipped config")
@pytest.mark.parametrize("config", ["ppo.yaml", "ppo_residual.yaml"])
def test_training_smoke_run_saves_a_model_that_loads_and_predicts(tmp_path, config):
    from agents import train

    code = train.main([
        "--algo", "ppo", "--config", str(train.AGENTS / config), "--total-timesteps", "256",
        "--n-envs", "1", "--out", str(tmp_path), "--set", "n_steps=128", "--set", "batch_size=64",
        "--set", "eval_freq=128", "--set", "eval_max_distance=30", "--set", "eval_episodes=2",
        "--set", "env.random_length=60",
        "--no-progress",
    ])  # fmt: skip
    assert code == 0
    policy = load_policy(tmp_path / "final_model.zip", None)
    # the options that give actions and observations their meaning travel with the model
    residual = config == "ppo_residual.yaml"
    assert (policy.env_kwargs.get("action_type") == "residual") == residual
    env = gym.make(ENV_ID, **SHORT, **policy.env_kwargs)
    obs, _ = env.reset(seed=0)
    assert obs.shape == (29 if residual else 27,)
    action, _ = policy.predict(obs, deterministic=True)
    assert env.action_space.contains(np.asarray(action, dtype=np.float32))
    env.close()


def _drive(env, policy, steps: int) -> tuple[np.ndarray, list[dict]]:
    obs, _ = env.reset(seed=5)
    path, infos = [], []
    for _ in range(steps):
        action, _ = policy.predict(obs)
        obs, _, terminated, truncated, info = env.step(action)
        path.append(env.unwrapped.sim.state.position[:2].copy())
        infos.append(info)
        if terminated or truncated:
            break
    return np.array(path), infos


def test_a_zero_residual_drives_as_the_navigator_does():
    kwargs = {"course": "perryman-a", "max_distance": 60.0}
    nav_env = gym.make(ENV_ID, **kwargs)
    res_env = gym.make(ENV_ID, action_type="residual", **kwargs)
    assert res_env.observation_space.shape == (29,)
    nav_path, _ = _drive(nav_env, NavigatorPolicy(nav_env), 200)

    class Zero:
        def predict(self, obs):
            # the observation carries the navigator's torques this step, within the torque range
            assert np.all(np.abs(obs[27:]) <= 1.0)
            return np.zeros(2, dtype=np.float32), None

    res_path, infos = _drive(res_env, Zero(), 200)
    nav_env.close()
    res_env.close()
    assert len(res_path) == len(nav_path) and infos[-1]["outcome"] == "completed"
    # the only difference: the sides action is rounded to float32 on its way in
    assert np.max(np.linalg.norm(res_path - nav_path, axis=1)) < 0.01


def test_residual_actions_change_the_drive_within_their_scale():
    env = gym.make(ENV_ID, action_type="residual", residual_scale=0.1, **SHORT)
    env.reset(seed=0)
    sim = env.unwrapped.sim
    base = env.unwrapped.action_type.base_torque.copy()
    env.step(np.array([1.0, -1.0], dtype=np.float32))
    max_torque = sim.cfg.drive.max_wheel_torque
    requested = WHEELS.side_values(sim.command.wheel_torque)
    np.testing.assert_allclose(requested, np.clip(base + [0.1 * max_torque, -0.1 * max_torque],
                                                  -max_torque, max_torque))  # fmt: skip
    env.close()
    with pytest.raises(ValueError, match="residual_scale"):
        gym.make(ENV_ID, action_type="residual", residual_scale=0.0, **SHORT)


def test_torque_time_constant_lags_the_torques_asked_as_a_first_order_step_response():
    asked = np.array([0.6, -0.2], dtype=np.float32)
    applied = {}
    for tau in (0.0, 0.15):
        env = gym.make(ENV_ID, torque_time_constant=tau, **SHORT).unwrapped
        env.reset(seed=0)
        rows = []
        for _ in range(8):
            env.step(asked)
            rows.append(WHEELS.side_values(env.sim.command.wheel_torque))
        applied[tau] = np.array(rows) / env.sim.cfg.drive.max_wheel_torque
        dt = env.step_time
        env.close()
    np.testing.assert_allclose(applied[0.0], np.tile(asked, (8, 1)), rtol=1e-6)
    k = np.arange(1, 9)[:, None]  # a lag from rest, the action held: 1 - exp(-t / tau)
    np.testing.assert_allclose(applied[0.15], asked * (1 - np.exp(-k * dt / 0.15)), rtol=1e-6)
    with pytest.raises(ValueError, match="torque_time_constant"):
        gym.make(ENV_ID, torque_time_constant=-0.1, **SHORT)


def test_progress_reward_is_capped_at_the_speed_target():
    """Full throttle earns no more progress per step than driving at the target speed."""
    env = gym.make(ENV_ID, course="flat", target_speed=3.0, max_distance=200.0)
    env.reset(seed=0)
    progress, speeds = [], []
    for _ in range(120):
        _, _, terminated, truncated, info = env.step(np.ones(2, dtype=np.float32))
        progress.append(info["reward_terms"]["progress"])
        speeds.append(info["speed_m_s"])
        if terminated or truncated:
            break
    env.close()
    assert max(speeds) > 6.0  # well beyond the target
    assert max(progress) == pytest.approx(1.0) and min(progress[-10:]) == pytest.approx(1.0)


def test_overspeed_costs_in_proportion_to_the_excess_and_nothing_at_the_target():
    """With the overspeed weight on, full throttle past a 3 m/s target costs w (v - 3) / 3 per
    step (v the speed gained along the path); under the target the term is zero."""
    env = gym.make(ENV_ID, course="flat", target_speed=3.0, max_distance=200.0,
                   reward={"overspeed": 2.0})  # fmt: skip
    env.reset(seed=0)
    rows = []
    for _ in range(120):
        _, _, terminated, truncated, info = env.step(np.ones(2, dtype=np.float32))
        rows.append((info["reward_terms"]["overspeed"], info["speed_m_s"]))
        if terminated or truncated:
            break
    env.close()
    cost, speed = np.array(rows).T
    slow, fast = speed < 2.5, speed > 6.0
    assert slow.any() and fast.any()
    assert np.all(cost[slow] == 0.0)
    np.testing.assert_allclose(cost[fast], -2.0 * (speed[fast] - 3.0) / 3.0, rtol=0.05)
    default = gym.make(ENV_ID, course="flat", target_speed=3.0, max_distance=50.0)
    default.reset(seed=0)
    assert default.step(np.ones(2, dtype=np.float32))[4]["reward_terms"]["overspeed"] == 0.0
    default.close()


def test_speed_profile_option_sets_the_target_the_navigator_drives_at():
    profile = ((0.0, 3.0), (40.0, 3.0), (60.0, 6.0))
    env = gym.make(ENV_ID, course="flat", max_distance=120.0, speed_profile=profile)
    policy = NavigatorPolicy(env)
    obs, info = env.reset(seed=0)
    seen = []
    done = False
    while not done:
        action, _ = policy.predict(obs)
        obs, _, terminated, truncated, info = env.step(action)
        seen.append((info["progress_m"], info["target_speed_m_s"], info["speed_m_s"], obs[19]))
        done = terminated or truncated
    env.close()
    s, target, speed, observed = np.array(seen).T
    np.testing.assert_allclose(target, np.interp(s, [0, 40, 60], [3, 3, 6]), atol=1e-9)
    np.testing.assert_allclose(observed * 25.0, target, rtol=1e-5)
    cruise = (s > 25) & (s < 40)
    assert abs(np.mean(speed[cruise]) - 3.0) < 0.3
    assert abs(np.mean(speed[s > 90]) - 6.0) < 0.3


def test_courses_keep_their_own_speed_profiles_unless_a_speed_is_given():
    env = gym.make(ENV_ID, course="munson")
    env.reset(seed=0)
    u = env.unwrapped
    assert u.path.speeds is not None and u.path.speeds.min() < u.path.speeds.max()
    env = gym.make(ENV_ID, course="munson", target_speed=4.0)
    env.reset(seed=0)
    assert env.unwrapped.path.speeds is None and env.unwrapped.speed_target == 4.0
    for bad in (((0.0, 3.0), (0.0, 4.0)), ((0.0, 0.0),), "fast"):
        with pytest.raises(ValueError, match="speed_profile"):
            gym.make(ENV_ID, course="flat", speed_profile=bad)
    with pytest.raises(ValueError, match="target_speed"):
        gym.make(ENV_ID, course="flat", target_speed=40.0)


def test_soil_and_friction_randomisation_draw_fresh_values_each_reset():
    env = gym.make(ENV_ID, course="flat", terrain="dry-sand", max_distance=40.0,
                   randomise={"soil": 0.5, "friction": 0.2})  # fmt: skip
    strengths, frictions = set(), []
    for seed in range(12):
        env.reset(seed=seed)
        ground = env.unwrapped.sim.ground_model
        strengths.add(ground.soil_strength)
        frictions.append(ground.friction_k / ground.friction_k0)
    env.close()
    assert strengths <= {0.5, 0.75, 1.0, 1.25, 1.5} and len(strengths) >= 3
    # drawn afresh from the library value, never compounded over resets
    assert np.all((np.array(frictions) >= 0.8 - 1e-12) & (np.array(frictions) <= 1.2 + 1e-12))
    with pytest.raises(ValueError, match="randomise.mass"):
        gym.make(ENV_ID, course="flat", randomise={"mass": 1.5})


def test_randomised_observation_noise_draws_its_std_each_reset_and_perturbs_only_the_sensed():
    """``randomise.observation_noise``: a std drawn in [0, ceiling] at each reset, the episode
    otherwise the noise-free one (the draw comes last); the sensed entries' deviation from the
    noise-free observation has the drawn std, the others none."""
    from skidsteer_env.envs.observations import SENSED_SIZE

    options = dict(SHORT, observation_extras=["previous_action", "speed_ahead"])
    noisy = gym.make(ENV_ID, **options, randomise={"observation_noise": 0.3})
    clean = gym.make(ENV_ID, **options)
    stds = []
    for seed in range(6):
        obs, info = noisy.reset(seed=seed)
        ref, ref_info = clean.reset(seed=seed)
        std = info["conditions"]["observation_noise"]
        assert 0.0 <= std <= 0.3 and ref_info["conditions"]["observation_noise"] == 0.0
        deviations = [obs - ref]
        for _ in range(40):
            action = np.array([0.3, 0.3], dtype=np.float32)
            deviations.append(noisy.step(action)[0] - clean.step(action)[0])
        d = np.array(deviations)
        assert np.all(d[:, SENSED_SIZE:] == 0.0)
        # 41 x 27 draws: the sample std is within 10 % of the drawn std (many sigmas)
        assert np.std(d[:, :SENSED_SIZE]) == pytest.approx(std, rel=0.1)
        stds.append(std)
    again, info = noisy.reset(seed=3)
    assert info["conditions"]["observation_noise"] == stds[3]
    assert len(set(stds)) == len(stds)
    noisy.close()
    clean.close()


def test_noise_free_fraction_leaves_that_share_of_episodes_clean_and_the_rest_as_drawn():
    """``randomise.noise_free_fraction``: in about that share of resets the randomised std is 0;
    the others draw in [0, ceiling]; 0 keeps the draws of an env without the key."""
    ceiling = {"observation_noise": 0.2}
    mixed = gym.make(ENV_ID, **SHORT, randomise=ceiling | {"noise_free_fraction": 0.5})
    plain = gym.make(ENV_ID, **SHORT, randomise=ceiling)
    explicit_zero = gym.make(ENV_ID, **SHORT, randomise=ceiling | {"noise_free_fraction": 0.0})
    stds = np.array([mixed.reset(seed=s)[1]["conditions"]["observation_noise"] for s in range(80)])
    # 80 fair coins: 40 +- 4.5 clean; 20..60 is over 4 sigma either way
    assert 20 <= np.sum(stds == 0.0) <= 60
    assert np.all((stds >= 0.0) & (stds <= 0.2)) and len(set(stds[stds > 0])) == np.sum(stds > 0)
    for seed in range(5):
        a, b = plain.reset(seed=seed), explicit_zero.reset(seed=seed)
        assert a[1]["conditions"] == b[1]["conditions"] and np.array_equal(a[0], b[0])
    always = gym.make(ENV_ID, **SHORT, randomise=ceiling | {"noise_free_fraction": 1.0})
    assert all(always.reset(seed=s)[1]["conditions"]["observation_noise"] == 0.0 for s in range(5))
    with pytest.raises(ValueError, match="randomise.noise_free_fraction"):
        gym.make(ENV_ID, **SHORT, randomise={"noise_free_fraction": 1.5})
    for env in (mixed, plain, explicit_zero, always):
        env.close()


def test_observation_noise_reaches_the_trackers_through_a_sensed_state_of_its_size():
    """Without noise the sensed state is the simulator's own; with it, each sensed quantity
    deviates by the noise std times its observation block's scale (position at the cross-track
    scale, yaw at the heading error's), the roadarms not at all, one draw per step; the
    navigator's drive and the residual's base torques then differ from the noise-free ones."""
    from skidsteer_env.envs.observations import rotation_from_rpy

    clean = gym.make(ENV_ID, **SHORT).unwrapped
    clean.reset(seed=2)
    assert clean.sensed_state is clean.sim.state
    std = 0.2
    env = gym.make(ENV_ID, **SHORT, observation_noise=std).unwrapped
    env.reset(seed=2)
    assert env.sensed_state is env.sensed_state  # one draw per step
    deviations = {"position": [], "rpy": [], "velocity_body": [], "wheel_speed": []}
    for _ in range(200):
        truth, sensed = env.sim.state, env.sensed_state
        assert np.array_equal(sensed.arm_angle, truth.arm_angle)
        np.testing.assert_allclose(sensed.rotation, rotation_from_rpy(sensed.rpy), atol=1e-12)
        for name, values in deviations.items():
            values.append(getattr(sensed, name) - getattr(truth, name))
        env.step(np.array([0.2, 0.2], dtype=np.float32))
    d = {name: np.array(v) for name, v in deviations.items()}
    assert np.all(d["position"][:, 2] == 0.0)
    # 200 draws each: sample stds within 25 % of std x scale
    expected = {"position": [5.0, 5.0], "rpy": [0.5, 0.5, np.pi], "velocity_body": [25.0, 5.0],
                "wheel_speed": [60.0] * 6}  # fmt: skip
    for name, scales in expected.items():
        got = np.std(d[name][:, : len(scales)], axis=0)
        np.testing.assert_allclose(got, std * np.array(scales), rtol=0.25, err_msg=name)
    env.reset(seed=2)
    policy = NavigatorPolicy(env)
    clean_policy = NavigatorPolicy(clean)
    action, recurrent = policy.predict(None, state="given")
    assert np.any(action != clean_policy.predict(None)[0]) and recurrent == "given"
    residual = gym.make(ENV_ID, **SHORT, action_type="residual", observation_noise=std).unwrapped
    residual_clean = gym.make(ENV_ID, **SHORT, action_type="residual").unwrapped
    residual.reset(seed=2)
    residual_clean.reset(seed=2)
    assert np.any(residual.action_type.base_torque != residual_clean.action_type.base_torque)
    for e in (env, clean, residual, residual_clean):
        e.close()


def test_weaker_soil_sinks_the_vehicle_deeper():
    from skidsteer_env.sim import Simulator

    sinkage = {}
    for strength in (0.5, 1.5):
        sim = Simulator("prototype", terrain="dry-sand")
        sim.set_soil_strength(strength)
        sim.reset()
        sim.run(2.0)
        sinkage[strength] = float(np.mean(sim.tire_out.sinkage))
        sim.close()
    assert sinkage[0.5] > 1.2 * sinkage[1.5] > 0.0


def _flat_episode(speed: float, reward: dict) -> tuple[float, float, int]:
    """A navigator cruising at ``speed`` on 60 m of the flat course (target 6 m/s): the
    progress and underspeed sums and the steps taken."""
    from skidsteer_env.control.navigator import Navigator
    from skidsteer_env.wheels import WHEELS

    env = gym.make(ENV_ID, course="flat", target_speed=6.0, max_distance=60.0, reward=reward)
    env.reset(seed=0)
    base = env.unwrapped
    nav = Navigator(base.path, base.sim.cfg, speed=speed)
    sums, steps = {"progress": 0.0, "underspeed": 0.0}, 0
    while True:
        torque = nav.command(base.sim.state, base.step_time).wheel_torque
        action = WHEELS.side_values(np.asarray(torque) / base.sim.cfg.drive.max_wheel_torque)
        _, _, terminated, truncated, info = env.step(np.clip(action, -1, 1))
        steps += 1
        for k in sums:
            sums[k] += info["reward_terms"][k]
        if terminated or truncated:
            break
    env.close()
    return sums["progress"], sums["underspeed"], steps


def test_underspeed_makes_a_slow_course_cost_what_the_capped_progress_does_not():
    """Under the target the capped progress sums to about the same over a course whatever the
    speed; the underspeed term (w (target - v) / target per step) makes the slow run cost."""
    fast = _flat_episode(6.0, {"underspeed": 1.0})
    slow = _flat_episode(3.0, {"underspeed": 1.0})
    assert slow[2] > 1.6 * fast[2]  # about twice the steps
    assert slow[0] == pytest.approx(fast[0], rel=0.1)  # progress: the same sum
    per_step = slow[1] / slow[2]
    assert -0.6 < per_step < -0.4  # about -(6 - 3) / 6 on average (with the start from rest)
    assert slow[1] < 3 * fast[1]


def _straight_offset_run(torque: float) -> dict[str, float]:
    """Equal torque on both sides from 0.4 m (at most) left or right of the flat course's
    straight path, with a 10 m/s target the run stays under: the sums of the two tracking
    terms over 40 m, the steps taken and the mean |lateral error| (m)."""
    env = gym.make(ENV_ID, course="flat", target_speed=10.0, max_distance=40.0,
                   start_perturbation={"lateral_m": 0.4}, max_episode_time=60.0,
                   reward={"cross_track": 1.0, "cross_track_per_metre": 1.0})  # fmt: skip
    _, info = env.reset(seed=0)
    target_step_m = 10.0 * env.unwrapped.step_time
    sums = {"cross_track": 0.0, "cross_track_per_metre": 0.0, "steps": 0, "abs_e": 0.0}
    done = False
    while not done:
        _, _, terminated, truncated, info = env.step(np.full(2, torque, dtype=np.float32))
        done = terminated or truncated
        sums["steps"] += 1
        sums["abs_e"] += abs(info["cross_track_m"])
        for k in ("cross_track", "cross_track_per_metre"):
            sums[k] += info["reward_terms"][k]
    env.close()
    assert info["outcome"] == "completed"
    sums["abs_e"] /= sums["steps"]
    sums["target_step_m"] = target_step_m
    return sums


def test_cross_track_per_metre_costs_the_same_at_any_speed_where_the_per_step_term_does_not():
    """Driving straight, off the path by a steady offset, at two speeds under the target: the
    per-step term sums to -|e| x steps, so the slower run pays in proportion to its time; the
    per-metre term sums to -|e| x distance / (target x step time) at either speed."""
    fast, slow = _straight_offset_run(0.25), _straight_offset_run(0.05)
    assert slow["steps"] > 2 * fast["steps"]
    assert fast["abs_e"] > 0.05 and slow["abs_e"] == pytest.approx(fast["abs_e"], rel=0.1)
    for run in (fast, slow):
        assert run["cross_track"] == pytest.approx(-run["abs_e"] * run["steps"], rel=1e-6)
        per_metre = -run["abs_e"] * 40.0 / run["target_step_m"]
        assert run["cross_track_per_metre"] == pytest.approx(per_metre, rel=0.1)
    assert slow["cross_track"] < 2 * fast["cross_track"]
    assert slow["cross_track_per_metre"] == pytest.approx(fast["cross_track_per_metre"], rel=0.1)


def test_error_integrals_sum_the_speed_and_lateral_errors_until_their_limits():
    """Standing still 0.4 m left of a straight path with a 4 m/s target: the speed error is the
    target and the lateral error the offset, so the integrals grow by (4, 0.4) x step time per
    step; the speed integral stops at its 10 m limit (2.5 s), and a reset starts them at 0."""
    env = gym.make(ENV_ID, course="flat", target_speed=4.0, max_distance=200.0,
                   start_perturbation={"lateral_m": 0.4}, observation_extras=["error_integrals"],
                   max_episode_time=60.0)  # fmt: skip
    obs, info = env.reset(seed=0)
    offset = info["conditions"]["start_lateral_m"]
    assert abs(offset) > 0.05 and np.all(obs[-2:] == 0.0)
    dt = env.unwrapped.step_time
    for k in range(1, 81):
        obs, _, terminated, truncated, info = env.step(np.zeros(2, dtype=np.float32))
        assert not (terminated or truncated)
        speed_int = min(4.0 * k * dt, 10.0)
        assert obs[-2] * 10.0 == pytest.approx(speed_int, abs=0.02 * k * dt + 1e-6)
        assert obs[-1] * 5.0 == pytest.approx(offset * k * dt, rel=0.02)
    assert obs[-2] == pytest.approx(1.0)  # clamped at the limit
    obs, _ = env.reset(seed=1)
    assert np.all(obs[-2:] == 0.0)
    env.close()


def test_the_noise_std_extra_is_each_episode_s_drawn_std_and_carries_no_noise():
    """With the std drawn at each reset, the ``noise_std`` entry is that episode's std over 0.1
    at every step (it is a data sheet's figure, not a sensed quantity), 0 in a noise-free
    episode; the sensed entries do carry the noise."""
    env = gym.make(ENV_ID, course="flat", target_speed=4.0, max_distance=100.0,
                   observation_extras=["noise_std"],
                   randomise={"observation_noise": 0.1, "noise_free_fraction": 0.3})  # fmt: skip
    seen = []
    for seed in range(8):
        obs, info = env.reset(seed=seed)
        std = info["conditions"]["observation_noise"]
        seen.append(std)
        for _ in range(5):
            assert obs[-1] == pytest.approx(std / 0.1, abs=1e-6)
            obs, *_ = env.step(np.zeros(2, dtype=np.float32))
    assert min(seen) == 0.0 and max(seen) > 0.01 and len(set(seen)) > 3
    env.close()


def _mirrored_starts(**kwargs):
    """Two environments on the flat straight, the second started as the mirror image of the
    first (0.4 m left and 3 deg to the left, and the same to the right), at 3 m/s."""
    import math

    envs = [gym.make(ENV_ID, course="flat", target_speed=5.0, max_distance=200.0, **kwargs)
            for _ in range(2)]  # fmt: skip
    for env, side in zip(envs, (1.0, -1.0), strict=True):
        env.reset(seed=0)
        u = env.unwrapped
        x, y, yaw = u.course.start_pose()
        lateral, turn = 0.4 * side, math.radians(3.0) * side
        u.sim.reset(seed=1, x=x - math.sin(yaw) * lateral, y=y + math.cos(yaw) * lateral,
                    yaw=yaw + turn, speed=3.0)  # fmt: skip
        u.task.start(u.sim.state)
    return envs


def test_the_mirror_of_a_drive_is_the_drive_from_the_mirrored_start():
    """The navigator steering back to the path from a start 0.4 m and 3 deg to the left and
    from its mirror image to the right: at every step its actions and the observations are
    each other's mirror images (``mirror_maps``; the simulator is symmetric to rounding)."""
    extras = ["previous_action", "speed_ahead", "error_integrals"]
    left, right = _mirrored_starts(observation_extras=extras)
    perm, sign, action_perm = left.unwrapped.mirror_maps()
    drivers = NavigatorPolicy(left), NavigatorPolicy(right)
    obs = [left.unwrapped._observation(), right.unwrapped._observation()]
    seen = []
    for k in range(80):
        start = np.array([k == 0])
        a_left = drivers[0].predict(obs[0], episode_start=start)[0]
        a_right = drivers[1].predict(obs[1], episode_start=start)[0]
        seen.append((obs[0][perm] * sign, obs[1], a_left[action_perm], a_right))
        obs = [left.step(a_left)[0], right.step(a_right)[0]]
    mirrored, actual, a_mirrored, a_actual = (np.array(x) for x in zip(*seen, strict=True))
    span = np.ptp(actual, axis=0) + 1e-3
    assert np.max(np.abs(mirrored - actual) / span) < 1e-3
    assert np.max(np.abs(a_mirrored - a_actual)) < 1e-3 * np.ptp(a_actual)
    assert np.ptp(actual[:, 7]) > 0.05  # the lateral error did change: a real manoeuvre
    left.close()
    right.close()
