"""The DAgger start of a pure policy (agents/imitation.py): the expert's labels are the
navigator's actions, returns are discounted per episode, and the clone comes close to the
navigator on the states it visits."""

from __future__ import annotations

import json

import gymnasium as gym
import numpy as np
import pytest
from tiny_run import assert_refused

import skidsteer_env  # noqa: F401  (registers the environment)
from agents.imitation import ExpertLabels, ImitationConfig, discounted_returns, mirrored
from agents.policies import NavigatorPolicy, SB3Policy, navigator_config
from skidsteer_env.config.navigator import NavigatorConfig
from skidsteer_env.envs import ENV_ID
from skidsteer_env.errors import ConfigError

PURE = {"course": "flat", "max_distance": 25.0, "control_rate": 20.0,
        "observation_extras": ["previous_action", "speed_ahead"]}  # fmt: skip


def test_discounted_returns_run_to_each_episode_end_and_leave_cut_episodes_unknown():
    rewards = np.array([[1.0, 2.0], [1.0, 2.0], [1.0, 2.0]])
    dones = np.array([[False, True], [True, False], [False, False]])
    out = discounted_returns(rewards, dones, 0.5)
    assert out[:, 0].tolist()[:2] == [1.5, 1.0] and np.isnan(out[2, 0])
    assert out[0, 1] == 2.0 and np.isnan(out[1:, 1]).all()


def _positions(env, actions) -> list[tuple[float, ...]]:
    """The vehicle's positions over 40 steps from seed 3, ``actions(observation)`` driving."""
    obs, _ = env.reset(seed=3)
    track = []
    for _ in range(40):
        obs, _, terminated, truncated, _ = env.step(actions(obs))
        track.append(tuple(env.unwrapped.sim.state.position))
        if terminated or truncated:
            break
    return track


def test_driving_by_the_expert_labels_is_driving_by_the_navigator():
    labelled = ExpertLabels(gym.make(ENV_ID, **PURE))
    plain = gym.make(ENV_ID, **PURE)
    navigator = NavigatorPolicy(plain)
    starts = iter([True] + [False] * 100)
    by_labels = _positions(labelled, lambda _: labelled.expert_action())
    by_navigator = _positions(
        plain, lambda _: navigator.predict(None, episode_start=np.array([next(starts)]))[0]
    )
    assert len(by_labels) > 10 and by_labels == by_navigator


def test_an_expert_named_with_settings_drives_with_them():
    """``navigator:KEY=VALUE`` labels come from a navigator with those settings: the same
    drive as that navigator, and another drive than the default's."""
    name = "navigator:slip_limit=0.3,slip_speed_floor=0.5,speed_kp=2"
    labelled = ExpertLabels(gym.make(ENV_ID, **PURE), name)
    assert labelled.expert.config == NavigatorConfig(slip_limit=0.3, slip_speed_floor=0.5,
                                                     speed_kp=2.0)  # fmt: skip
    plain = gym.make(ENV_ID, **PURE)
    navigator = NavigatorPolicy(plain, navigator_config(name))
    starts = iter([True] + [False] * 100)
    by_labels = _positions(labelled, lambda _: labelled.expert_action())
    by_navigator = _positions(
        plain, lambda _: navigator.predict(None, episode_start=np.array([next(starts)]))[0]
    )
    default = ExpertLabels(gym.make(ENV_ID, **PURE))
    by_default = _positions(default, lambda _: default.expert_action())
    assert by_labels == by_navigator and by_labels != by_default


def test_a_tracker_expert_labels_its_own_drive_from_the_true_state_under_noise():
    """``mpc:tuned`` labels drive as the tuned MPC drives; under observation noise the labels
    are the noise-free MPC's (a teacher past the sensors), while the MPC run as a policy in
    that environment reads the noisy sensed state and drives otherwise."""
    from agents.policies import tracker_config

    name = "mpc:tuned"
    labelled = ExpertLabels(gym.make(ENV_ID, **PURE), name)
    plain = gym.make(ENV_ID, **PURE)
    by_labels = _positions(labelled, lambda _: labelled.expert_action())
    assert len(by_labels) > 10 and by_labels == _driven_by(plain, tracker_config(name))
    noisy = ExpertLabels(gym.make(ENV_ID, **PURE, observation_noise=0.1), name)
    assert _positions(noisy, lambda _: noisy.expert_action()) == by_labels
    sensing = gym.make(ENV_ID, **PURE, observation_noise=0.1)
    assert _driven_by(sensing, tracker_config(name)) != by_labels


def _driven_by(env, config) -> list[tuple[float, ...]]:
    """The positions of :func:`_positions` with the tracker of ``config`` as the policy."""
    tracker = NavigatorPolicy(env, config)
    starts = iter([True] + [False] * 100)
    return _positions(
        env, lambda _: tracker.predict(None, episode_start=np.array([next(starts)]))[0]
    )


def test_a_residual_expert_labels_what_the_residual_policy_drives():
    """Labels from the shipped residual policy in a pure environment drive as that policy
    drives its own residual environment, and not as the navigator alone."""
    residual = "assets/policies/ppo_residual/model.zip"
    labelled = ExpertLabels(gym.make(ENV_ID, **PURE), residual)
    policy = SB3Policy(residual)
    options = {k: v for k, v in PURE.items() if k != "observation_extras"}
    own = gym.make(ENV_ID, **(options | policy.env_kwargs))
    by_labels = np.array(_positions(labelled, lambda _: labelled.expert_action()))
    by_residual = _positions(own, lambda obs: policy.predict(obs[None], deterministic=True)[0][0])
    # the same to float32 rounding: the residual environment adds the correction in float64
    np.testing.assert_allclose(by_labels, by_residual, rtol=0, atol=1e-6)
    navigator = ExpertLabels(gym.make(ENV_ID, **PURE))
    by_navigator = np.array(_positions(navigator, lambda _: navigator.expert_action()))
    assert len(by_labels) == 40 and np.abs(by_labels - by_navigator).max() > 1e-3


def test_a_pure_expert_labels_its_own_drive_from_the_true_state_under_noise():
    """Labels from the shipped pure policy drive as that policy drives without noise, in a
    learner's environment with noise and an observation of its own (error_integrals added):
    the teacher reads its own observation of the true state. The same policy run on that
    noisy observation drives otherwise."""
    teacher = "assets/policies/ppo_pure/model.zip"
    policy = SB3Policy(teacher)
    clean = gym.make(ENV_ID, **(PURE | policy.env_kwargs))
    by_teacher = _positions(clean, lambda obs: policy.predict(obs[None], deterministic=True)[0][0])
    extras = [*policy.env_kwargs["observation_extras"], "error_integrals"]
    noisy = PURE | policy.env_kwargs | {"observation_noise": 0.1, "observation_extras": extras}
    labelled = ExpertLabels(gym.make(ENV_ID, **noisy), teacher)
    by_labels = _positions(labelled, lambda _: labelled.expert_action())
    assert len(by_labels) == 40
    np.testing.assert_allclose(by_labels, by_teacher, rtol=0, atol=1e-9)
    sensing = gym.make(ENV_ID, **(PURE | policy.env_kwargs | {"observation_noise": 0.1}))
    by_sensing = _positions(sensing, lambda o: policy.predict(o[None], deterministic=True)[0][0])
    assert np.abs(np.array(by_sensing) - np.array(by_teacher)).max() > 1e-3


def test_a_saved_model_whose_observation_is_not_its_config_s_is_refused_as_the_expert(tmp_path):
    import shutil

    shutil.copy("assets/policies/ppo_residual/model.zip", tmp_path / "model.zip")
    (tmp_path / "config.yaml").write_text("env: {action_type: sides}\n")
    with pytest.raises(ConfigError, match="its config.yaml describes"):
        ImitationConfig(expert=str(tmp_path / "model.zip"))


@pytest.mark.parametrize(("data", "fragment"), [
    ({"rounds": 0}, "imitation.rounds"), ({"beta": 1.5}, "imitation.beta"),
    ({"epoch": 3}, "imitation.epoch"), ([1], "imitation"), ({"mirror": "yes"}, "imitation.mirror"),
    ({"expert": 3}, "imitation.expert"), ({"expert": "navigator:slip_limt=0.5"}, "slip_limt"),
    ({"expert": "navigator:slip_limit=1.5"}, "slip_limit"), ({"expert": "pilot"}, "no model"),
    ({"expert": "mpc:horizon_steps=0"}, "mpc:horizon_steps=0"),
    ({"expert": "assets/policies/ppo_course_following/model.zip"}, "no model with a config"),
    ({"expert": "mpc:tuned,env.slip_limit=0.5"}, "env section"),  # the run's env, not the expert's
])  # fmt: skip
def test_bad_imitation_settings_are_named(data, fragment):
    with pytest.raises(ConfigError, match=fragment):
        ImitationConfig.from_mapping(data)


@pytest.mark.parametrize(("extra", "fragment"), [
    (["--algo", "sac"], "imitation: set for sac"),
    (["--set", "env.action_type=six", "--set",
      "imitation.expert=assets/policies/ppo_residual/model.zip"], "a residual expert for six"),
    (["--set", "imitation.expert=navigator:slip_limit=2"], "slip_limit"),
    (["--set", "env.control_rate=10.0", "--set",
      "imitation.expert=assets/policies/ppo_pure/model.zip"], "control_rate 20.0, the run 10.0"),
    (["--set", "env.action_type=six", "--set",
      "imitation.expert=assets/policies/ppo_pure/model.zip"], "action_type 'sides', the run 'six'"),
])  # fmt: skip
def test_imitation_that_cannot_run_is_refused_before_anything_is_written(
    tmp_path, capsys, extra, fragment
):
    from agents import train

    out = tmp_path / "o"
    args = ["--config", str(train.AGENTS / "ppo_pure_dagger.yaml"), "--out", str(out), *extra]
    assert_refused(args, out, capsys, fragment)


def _navigator_states(env_kwargs: dict, steps: int) -> tuple[np.ndarray, np.ndarray]:
    """Observations and the navigator's actions while it drives (a course not trained on)."""
    env = gym.make(ENV_ID, **env_kwargs)
    navigator = NavigatorPolicy(env)
    obs, _ = env.reset(seed=5)
    seen, labels = [], []
    for k in range(steps):
        action, _ = navigator.predict(obs, episode_start=np.array([k == 0]))
        seen.append(obs)
        labels.append(action)
        obs, _, terminated, truncated, _ = env.step(action)
        if terminated or truncated:
            break
    return np.array(seen), np.array(labels)


def test_mirrored_labels_are_the_mirror_images_of_the_states_and_actions():
    env = gym.make(ENV_ID, **PURE)
    maps = env.unwrapped.mirror_maps()
    obs, _ = env.reset(seed=2)
    for _ in range(15):
        obs = env.step(np.array([0.6, 0.2], dtype=np.float32))[0]  # turning right: asymmetric
    env.close()
    batch = (obs[None, :], np.array([[0.6, 0.2]], dtype=np.float32), np.array([3.0]))
    (states, labels, returns), (perm, sign, _) = mirrored(batch, maps), maps
    assert states.shape == (2, obs.size) and returns.tolist() == [3.0, 3.0]
    assert labels[1].tolist() == pytest.approx([0.2, 0.6])
    assert not np.allclose(states[0], states[1])
    np.testing.assert_allclose(states[1][perm] * sign, states[0], rtol=1e-6)  # an involution


@pytest.mark.train("DAgger rounds of navigator labels and training")
@pytest.mark.parametrize("mirror", [False, True])
def test_dagger_clones_the_navigator_on_a_course_it_never_saw(tmp_path, mirror):
    from agents import train
    from agents.policies import SB3Policy

    args = ["--config", str(train.AGENTS / "ppo_pure_dagger.yaml"), "--n-envs", "1",
            "--total-timesteps", "64", "--out", str(tmp_path), "--no-progress",
            "--set", "n_steps=64", "--set", "batch_size=32", "--set", "eval_freq=100000",
            "--set", "env.random_length=60.0", "--set", "imitation.rounds=2",
            "--set", "imitation.steps_per_round=800", "--set", "imitation.epochs=20",
            "--set", f"imitation.mirror={str(mirror).lower()}"]  # fmt: skip
    assert train.main(args) == 0
    record = json.loads((tmp_path / "imitation.json").read_text())
    assert [r["expert_share"] for r in record["rounds"]] == [1.0, 0.5]
    assert record["returns_known"] > 0 and np.isfinite(record["critic_rmse"])
    clone = SB3Policy(tmp_path / "imitation_model.zip")
    assert clone.obs_rms is not None  # its own statistics, saved beside it
    log_std = clone.model.policy.log_std.detach().numpy()
    assert np.allclose(log_std, record["settings"]["log_std"])
    obs, labels = _navigator_states(clone.env_kwargs | {"course": "perryman-a",
                                                        "max_distance": 40.0}, 80)  # fmt: skip
    action, _ = clone.predict(obs)
    # an untrained policy's mean action is ~0 (SB3's action head starts at gain 0.01)
    assert np.sqrt(np.mean((action - labels) ** 2)) < 0.5 * np.sqrt(np.mean(labels**2))
