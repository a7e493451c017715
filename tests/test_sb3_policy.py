"""``agents.SB3Policy``'s own path to a deterministic PPO action gives stable-baselines3's
``predict`` bit for bit, for the shipped models and for a model of another shape."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from agents import SB3Policy

ROOT = Path(__file__).parents[1]


def _same_actions(policy: SB3Policy, n: int = 300) -> None:
    rng = np.random.default_rng(0)
    size = policy.model.observation_space.shape[0]
    for _ in range(n):
        obs = policy._normalised(rng.normal(0.0, 3.0, size).astype(np.float32))  # some clip
        ours = policy._mean_action(obs)
        theirs, _ = policy.model.predict(obs, deterministic=True)
        assert ours.dtype == theirs.dtype and ours.shape == theirs.shape
        np.testing.assert_array_equal(ours, theirs)


@pytest.mark.parametrize("name", ["ppo_pure", "ppo_residual"])
def test_the_mean_action_is_stable_baselines3s_action_for_a_shipped_model(name):
    policy = SB3Policy(ROOT / "assets" / "policies" / name / "model.zip")
    assert policy._actor is not None
    _same_actions(policy)


def test_the_mean_action_is_stable_baselines3s_for_another_network_and_box(tmp_path):
    import gymnasium as gym
    from stable_baselines3 import PPO

    env = gym.make("Pendulum-v1")  # a 1-D action in [-2, 2], 3 observations
    PPO("MlpPolicy", env, policy_kwargs={"net_arch": [17, 9]}, seed=3).save(tmp_path / "m.zip")
    _same_actions(SB3Policy(tmp_path / "m.zip"))
