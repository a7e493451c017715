"""PPO's left-right symmetry step (``agents/mirror_ppo.py``, ``train.py``'s ``mirror_passes``)."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from tiny_run import TINY, assert_refused

import skidsteer_env  # noqa: F401  (registers the environment)
from skidsteer_env.envs import ENV_ID

OPTIONS = {"course": "random", "random_length": 60.0, "random_difficulty": 1.0,
           "observation_extras": ["previous_action", "speed_ahead", "error_integrals"],
           "start_perturbation": {"lateral_m": 0.5, "heading_deg": 3.0}}  # fmt: skip


def _model(passes: int):
    import torch
    from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

    from agents.mirror_ppo import MirrorPPO

    venv = VecNormalize(DummyVecEnv([lambda: gym.make(ENV_ID, **OPTIONS)]))
    maps = venv.env_method("mirror_maps", indices=0)[0]
    model = MirrorPPO("MlpPolicy", venv, n_steps=64, batch_size=32, learning_rate=1e-3,
                      seed=0, device="cpu", mirror_maps=maps, mirror_passes=passes)  # fmt: skip
    with torch.no_grad():  # a policy with a preferred side: more torque on the left
        model.policy.action_net.bias.copy_(torch.tensor([0.3, -0.1]))
    return model, venv


def _states(venv, n: int = 256) -> np.ndarray:
    """Normalised observations of a drive with random actions (statistics updated on them)."""
    rng = np.random.default_rng(1)
    venv.seed(2)
    obs, rows = venv.reset(), []
    for _ in range(n):
        rows.append(obs[0])
        obs, *_ = venv.step(rng.uniform(-0.3, 0.6, (1, 2)).astype(np.float32))
    return np.array(rows)


def test_mirror_images_of_normalised_states_are_an_involution():
    model, venv = _model(1)
    obs = _states(venv)
    twice = model.mirrored(model.mirrored(obs))
    np.testing.assert_allclose(twice, obs, atol=1e-4)
    assert not np.allclose(model.mirrored(obs), obs)  # the image is another state


def test_symmetry_passes_remove_a_policy_s_preferred_side():
    import torch

    model, venv = _model(20)
    obs = _states(venv)
    x, xm = torch.as_tensor(obs), torch.as_tensor(model.mirrored(obs))
    before = model.symmetrise(obs)
    with torch.no_grad():
        after = float(model.mirror_loss(x, xm))
    assert before > 0.05  # (0.3 - -0.1)^2 / 2 from the bias alone
    assert after < 0.05 * before


def test_train_with_mirror_passes_logs_the_mirror_loss_and_saves_a_plain_ppo(tmp_path):
    from stable_baselines3 import PPO

    from agents import train

    args = ["--config", str(train.AGENTS / "ppo_pure.yaml"), "--out", str(tmp_path), *TINY,
            "--set", "mirror_passes=2", "--set", "checkpoint_freq=64"]  # fmt: skip
    assert train.main([*args, "--total-timesteps", "128"]) == 0
    model = PPO.load(tmp_path / "final_model.zip", device="cpu")  # loads as a plain PPO
    assert model.num_timesteps == 128
    checkpoint = tmp_path / "checkpoints" / "rl_model_128_steps.zip"
    assert train.main([*args, "--total-timesteps", "256", "--resume", str(checkpoint)]) == 0
    assert PPO.load(tmp_path / "final_model.zip", device="cpu").num_timesteps == 256


@pytest.mark.parametrize(("extra", "fragment"), [
    (["--set", "mirror_passes=-1"], "mirror_passes"),
    (["--set", "mirror_passes=yes"], "mirror_passes"),
    (["--algo", "sac", "--config", "agents/sac.yaml", "--set", "mirror_passes=1"], "ppo only"),
])  # fmt: skip
def test_bad_mirror_settings_are_refused_before_anything_is_written(tmp_path, capsys, extra,
                                                                    fragment):  # fmt: skip
    out = tmp_path / "o"
    assert_refused(["--out", str(out), *extra], out, capsys, fragment)
