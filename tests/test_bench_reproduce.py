"""A policy saved by ``train.py`` (model zip, VecNormalize statistics, config.yaml with its env
options), loaded by the benchmark in a fresh process, reproduces the episode recorded with it at
training's end bit for bit: observations, actions, rewards and scores."""

from __future__ import annotations

import pickle
import subprocess
import sys
import textwrap
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
import yaml

import skidsteer_env  # noqa: F401  (registers the environment)
from skidsteer_env.bench.protocol import Settings, Task, course_length, episode_seed, time_limit
from skidsteer_env.envs import ENV_ID

COURSE, DISTANCE = "flat", 30.0
# options that change what the model's observations, actions and rewards mean: the replay goes
# wrong if the loader drops any of them (shape, scale, rate or reward)
TRAINED_WITH = ["env.action_type=residual", "env.residual_scale=0.35", "env.control_rate=10",
                "env.observation_extras=[previous_action,speed_ahead]",
                "env.reward.energy=3.0"]  # fmt: skip

REPLAY = textwrap.dedent(
    """
    import sys, pickle
    from skidsteer_env.bench.protocol import Settings, Task, drive, make_env
    from skidsteer_env.bench.protocol import episode_seed

    model, out = sys.argv[1], sys.argv[2]
    settings = Settings((model,), ("flat",), 1, 30.0)
    task = Task(model, "flat", 0, episode_seed(0, "flat", 0))
    env, policy = make_env(task, settings)
    obs_log, act_log, rew_log = [], [], []
    step = env.step

    def logged(action):
        act_log.append(action.copy())
        result = step(action)
        obs_log.append(result[0]); rew_log.append(result[1])
        return result

    env.step = logged
    trace, info, conditions = drive(env, policy, task.seed)
    with open(out, "wb") as f:
        pickle.dump({"obs": obs_log, "actions": act_log, "rewards": rew_log, "trace": trace,
                     "conditions": conditions}, f)
    """
)


@pytest.fixture(scope="module")
def trained(tmp_path_factory) -> Path:
    from agents import train

    out = tmp_path_factory.mktemp("tiny")
    args = ["--algo", "ppo", "--config", str(train.AGENTS / "ppo_residual.yaml"),
            "--total-timesteps", "128", "--n-envs", "1", "--out", str(out), "--no-progress",
            "--set", "n_steps=64", "--set", "batch_size=32", "--set", "eval_freq=100000",
            "--set", "env.random_length=60.0"]  # fmt: skip
    for item in TRAINED_WITH:
        args += ["--set", item]
    assert train.main(args) == 0
    return out


def _record_as_trained(out: Path) -> dict:
    """The episode as the training code saw the model: SB3's own loaders and the env options of
    config.yaml, on the benchmark's course, seed and conditions."""
    from stable_baselines3 import PPO
    from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

    cfg = yaml.safe_load((out / "config.yaml").read_text())
    settings = Settings((str(out / "final_model.zip"),), (COURSE,), 1, DISTANCE)
    task = Task(settings.policies[0], COURSE, 0, episode_seed(0, COURSE, 0))
    trained_env = {k: v for k, v in cfg["env"].items()
                   if k not in ("course", "random_difficulty", "random_length", "randomise",
                                "max_episode_time")}  # fmt: skip
    length = course_length(COURSE, DISTANCE)
    env = gym.make(ENV_ID, course=COURSE, max_distance=DISTANCE,
                   max_episode_time=time_limit(COURSE, length),
                   **trained_env | settings.env_options())  # fmt: skip
    norm = VecNormalize.load(str(out / "vecnormalize.pkl"), DummyVecEnv([lambda: env]))
    model = PPO.load(out / "final_model.zip", device="cpu")
    obs, _ = env.reset(seed=task.seed)
    log: dict[str, list] = {"obs": [], "actions": [], "rewards": []}
    done = False
    while not done:
        action, _ = model.predict(norm.normalize_obs(obs), deterministic=True)
        obs, reward, terminated, truncated, _ = env.step(action)
        done = terminated or truncated
        for key, value in zip(log, (obs, action, reward), strict=True):
            log[key].append(value)
    env.close()
    return log


@pytest.mark.train("trains a policy, then replays it in a fresh process")
def test_a_saved_policy_reproduces_its_recorded_episode_bit_for_bit(trained, tmp_path):
    recorded = _record_as_trained(trained)
    assert len(recorded["actions"]) > 20
    assert recorded["obs"][0].shape == (27 + 2 + 2 + 5,)  # residual + both extras
    out = tmp_path / "replay.pkl"
    done = subprocess.run([sys.executable, "-c", REPLAY, str(trained / "final_model.zip"),
                           str(out)], capture_output=True, text=True)  # fmt: skip
    assert done.returncode == 0, done.stderr
    with out.open("rb") as f:
        replay = pickle.load(f)
    assert len(replay["actions"]) == len(recorded["actions"])
    for key in ("obs", "actions", "rewards"):
        a, b = np.array(recorded[key]), np.array(replay[key])
        assert a.dtype == b.dtype and a.tobytes() == b.tobytes(), key  # every bit
    assert replay["conditions"]["start_lateral_m"] != 0.0  # under the protocol's conditions
