"""A saved policy acting as the mirror average of its network (``mirror_average: true`` in its
``config.yaml``, :class:`agents.policies.SB3Policy`)."""

from __future__ import annotations

import shutil
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

import skidsteer_env  # noqa: F401  (registers the environment)
from skidsteer_env.envs import ENV_ID
from skidsteer_env.errors import ConfigError

SHIPPED = Path(__file__).parents[1] / "assets/policies/ppo_pure"


def _policy(folder: Path, mirror_average: object = False):
    """The shipped pure policy's files in ``folder``, its config's ``mirror_average`` set."""
    import yaml

    from agents import SB3Policy

    folder.mkdir(parents=True, exist_ok=True)
    for name in ("model.zip", "vecnormalize.pkl"):
        shutil.copy(SHIPPED / name, folder / name)
    config = yaml.safe_load((SHIPPED / "config.yaml").read_text())
    (folder / "config.yaml").write_text(yaml.safe_dump(config | {"mirror_average": mirror_average}))
    return SB3Policy(folder / "model.zip")


def _straight_drive(policy) -> tuple[str, np.ndarray]:
    """80 m of the flat course's straight from its start, on the path at rest: the outcome and
    the lateral error at every step (m)."""
    env = gym.make(ENV_ID, course="flat", max_distance=80.0, **policy.env_kwargs)
    obs, _ = env.reset(seed=0)
    errors, done = [], False
    while not done:
        obs, _, terminated, truncated, info = env.step(policy.predict(obs)[0])
        errors.append(info["cross_track_m"])
        done = terminated or truncated
    env.close()
    return info["outcome"], np.array(errors)


def test_a_mirror_averaged_policy_drives_a_symmetric_straight_exactly_on_the_path(tmp_path):
    """A straight on flat ground, started on the path: the state is its own mirror image, so a
    symmetric policy's two torques are equal and the vehicle cannot leave the line (to
    rounding). The network alone has a preferred side and drifts centimetres off it."""
    plain_outcome, plain = _straight_drive(_policy(tmp_path / "plain"))
    outcome, averaged = _straight_drive(_policy(tmp_path / "avg", True))
    assert plain_outcome == outcome == "completed"
    assert np.max(np.abs(plain)) > 5e-3
    assert np.max(np.abs(averaged)) < 1e-9


def test_its_action_in_a_mirrored_state_is_the_mirror_of_its_action(tmp_path):
    """Equivariance on states of a real drive (procedural course, random actions), which the
    network alone does not have."""
    from skidsteer_env.envs.course_following import mirror_maps

    averaged, plain = _policy(tmp_path / "avg", True), _policy(tmp_path / "plain")
    env = gym.make(ENV_ID, course="random", random_length=60.0, random_difficulty=1.0,
                   start_perturbation={"lateral_m": 0.5, "heading_deg": 3.0},
                   **averaged.env_kwargs)  # fmt: skip
    obs, _ = env.reset(seed=3)
    rng = np.random.default_rng(0)
    states = []
    for _ in range(120):
        states.append(obs)
        obs, *_ = env.step(rng.uniform(-0.2, 0.6, 2).astype(np.float32))
    env.close()
    states = np.array(states)
    perm, sign, action_perm = mirror_maps("sides", averaged.env_kwargs["observation_extras"])
    images = (states[:, perm] * sign).astype(np.float32)
    for policy, symmetric in ((averaged, True), (plain, False)):
        act, act_image = policy.predict(states)[0], policy.predict(images)[0]
        gap = np.max(np.abs(act_image - act[:, action_perm]))
        assert (gap < 1e-6) == symmetric, gap


def test_bad_mirror_average_settings_are_refused(tmp_path):
    with pytest.raises(ConfigError, match="mirror_average.*true or false"):
        _policy(tmp_path / "bad", "yes")
    policy = _policy(tmp_path / "ok", True)
    with pytest.raises(ValueError, match="deterministically"):
        policy.predict(
            np.zeros(policy.model.observation_space.shape, np.float32), deterministic=False
        )
