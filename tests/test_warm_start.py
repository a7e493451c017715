"""train.py's ``init_from``: a new run from a saved model's weights and statistics, with the
run's own settings and steps (agents/warm_start.py)."""

from __future__ import annotations

import pickle

import numpy as np
import pytest
from tiny_run import TINY, assert_refused

pytest.importorskip("stable_baselines3")


@pytest.fixture(scope="module")
def saved(tmp_path_factory):
    """A 64-step PPO run of the pure settings: the model to start from."""
    from agents import train

    out = tmp_path_factory.mktemp("saved")
    args = ["--config", str(train.AGENTS / "ppo_pure.yaml"), "--out", str(out), *TINY]
    assert train.main(args) == 0
    return out / "final_model.zip"


def _params(path):
    from stable_baselines3 import PPO

    model = PPO.load(path, device="cpu")
    return model, {k: v.detach().numpy().copy() for k, v in model.policy.state_dict().items()}


def test_a_warm_start_has_the_saved_weights_and_statistics_and_its_own_settings(saved, tmp_path):
    """With a learning rate of 0 nothing moves in training, so the new run's final weights are
    the saved model's (but the log std, set to init_log_std); its steps count from 0, its
    learning rate is its own, and its observation statistics carry on from the saved ones."""
    from agents import train

    args = ["--config", str(train.AGENTS / "ppo_pure.yaml"), "--out", str(tmp_path), *TINY,
            "--set", f"init_from={saved}", "--set", "init_log_std=-3.0",
            "--set", "learning_rate=0.0"]  # fmt: skip
    assert train.main(args) == 0
    before, theirs = _params(saved)
    after, ours = _params(tmp_path / "final_model.zip")
    assert after.num_timesteps == 64 and after.learning_rate == 0.0
    assert before.learning_rate != 0.0
    for name, value in theirs.items():
        if name == "log_std":
            assert np.all(ours[name] == -3.0) and not np.allclose(value, -3.0)
        else:
            np.testing.assert_array_equal(ours[name], value, err_msg=name)
    with open(saved.with_name("vecnormalize.pkl"), "rb") as f:
        start = pickle.load(f).obs_rms.count
    with open(tmp_path / "vecnormalize.pkl", "rb") as f:
        end = pickle.load(f).obs_rms.count
    assert end == pytest.approx(start + 64, abs=1.0)


def test_a_warm_started_run_resumes_with_its_own_command(saved, tmp_path):
    """The same command with --resume continues from the checkpoint (not from init_from)."""
    from agents import train

    args = ["--config", str(train.AGENTS / "ppo_pure.yaml"), "--out", str(tmp_path), *TINY,
            "--set", f"init_from={saved}", "--set", "checkpoint_freq=64"]  # fmt: skip
    assert train.main(args) == 0
    checkpoint = tmp_path / "checkpoints" / "rl_model_64_steps.zip"
    assert train.main([*args, "--total-timesteps", "128", "--resume", str(checkpoint)]) == 0
    from stable_baselines3 import PPO

    assert PPO.load(tmp_path / "final_model.zip").num_timesteps == 128


def test_a_warm_start_with_appended_extras_first_acts_as_the_saved_model(saved, tmp_path):
    """A run whose observation_extras add error_integrals after the saved model's: the saved
    weights with zero weights on the two appended entries (the learning rate 0 keeps them), so
    its actions do not depend on them; the saved entries' statistics carry on, the appended
    ones start at mean 0, variance 1 and are counted from there."""
    from agents import train

    args = ["--config", str(train.AGENTS / "ppo_pure.yaml"), "--out", str(tmp_path), *TINY,
            "--set", f"init_from={saved}", "--set", "learning_rate=0.0", "--set",
            "env.observation_extras=[previous_action,speed_ahead,error_integrals]"]  # fmt: skip
    assert train.main(args) == 0
    before, theirs = _params(saved)
    after, ours = _params(tmp_path / "final_model.zip")
    n = before.observation_space.shape[0]
    assert after.observation_space.shape == (n + 2,)
    for name, value in theirs.items():
        if ours[name].shape != value.shape:  # the first layers take the observation
            np.testing.assert_array_equal(ours[name][:, :n], value, err_msg=name)
            assert np.all(ours[name][:, n:] == 0.0), name
        else:
            np.testing.assert_array_equal(ours[name], value, err_msg=name)
    widened = sorted(k for k in theirs if ours[k].shape != theirs[k].shape)
    assert widened == [f"mlp_extractor.{net}.0.weight" for net in ("policy_net", "value_net")]
    obs = np.random.default_rng(0).normal(size=(5, n + 2)).astype(np.float32)
    other = obs.copy()
    other[:, n:] = 7.0
    act = after.predict(obs, deterministic=True)[0]
    np.testing.assert_array_equal(act, after.predict(other, deterministic=True)[0])
    np.testing.assert_allclose(act, before.predict(obs[:, :n], deterministic=True)[0], atol=1e-6)
    with open(saved.with_name("vecnormalize.pkl"), "rb") as f:
        start = pickle.load(f).obs_rms
    with open(tmp_path / "vecnormalize.pkl", "rb") as f:
        end = pickle.load(f).obs_rms
    assert end.mean.shape == (n + 2,) and end.count == pytest.approx(start.count + 64, abs=1.0)
    # 64 more samples move the saved entries' means a little; the appended ones from 0
    assert np.allclose(end.mean[:n], start.mean, atol=0.5)
    assert np.all(end.var[n:] > 0.0) and np.all(np.isfinite(end.mean[n:]))


@pytest.mark.parametrize(
    ("extra", "fragment"),
    [
        (["--set", "env.observation_extras=[previous_action]"], "observations of shape"),
        (["--set", "env.action_type=six"], "actions of shape"),
        (["--set", "net_arch=[32]"], "net_arch"),
        (["--set", "init_log_std=nan"], "init_log_std"),
    ],
)
def test_a_warm_start_that_cannot_fit_is_refused_before_anything_is_written(
    saved, tmp_path, capsys, extra, fragment
):
    from agents import train

    out = tmp_path / "o"
    args = ["--config", str(train.AGENTS / "ppo_pure.yaml"), "--out", str(out),
            "--total-timesteps", "1000", "--set", f"init_from={saved}",
            *extra]  # fmt: skip
    assert_refused(args, out, capsys, fragment)


def test_init_log_std_needs_init_from_and_no_imitation(saved, tmp_path, capsys):
    from agents import train

    out = tmp_path / "o"
    base = ["--out", str(out), "--total-timesteps", "1000"]
    pure = ["--config", str(train.AGENTS / "ppo_pure.yaml"), *base]
    assert train.main([*pure, "--set", "init_log_std=-3.0"]) == 2
    assert "init_log_std" in capsys.readouterr().err
    dagger = ["--config", str(train.AGENTS / "ppo_pure_dagger.yaml"), *base]
    assert train.main([*dagger, "--set", f"init_from={saved}", "--set", "init_log_std=-3"]) == 2
    assert "imitation.log_std" in capsys.readouterr().err
    assert train.main([*pure, "--set", f"init_from={saved.with_name('missing.zip')}"]) == 2
    assert "no model" in capsys.readouterr().err
    assert not out.exists()


def test_dagger_rounds_start_from_the_init_from_model(saved, tmp_path):
    """With init_from and an imitation section the rounds fit the saved model, not a fresh
    network: a fit with learning rate ~0 leaves the saved weights (the log std aside, which
    imitation.log_std sets)."""
    from agents import train

    args = ["--config", str(train.AGENTS / "ppo_pure_dagger.yaml"), "--out", str(tmp_path),
            *TINY, "--set", f"init_from={saved}", "--set", "imitation.rounds=1",
            "--set", "imitation.steps_per_round=64", "--set", "imitation.learning_rate=1.0e-12",
            "--set", "imitation.critic_epochs=0", "--set", "learning_rate=0.0"]  # fmt: skip
    assert train.main(args) == 0
    _, theirs = _params(saved)
    _, ours = _params(tmp_path / "imitation_model.zip")
    for name in ("mlp_extractor.policy_net.0.weight", "action_net.weight", "value_net.weight"):
        np.testing.assert_allclose(ours[name], theirs[name], rtol=0, atol=1e-6, err_msg=name)
