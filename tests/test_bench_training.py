"""Training tooling for the pure policy: the difficulty curriculum (schedule, the env's hook,
train.py's section) and the pure-PPO settings."""

from __future__ import annotations

import json

import gymnasium as gym
import pytest

import skidsteer_env  # noqa: F401  (registers the environment)
from agents.curriculum import CurriculumConfig, DifficultySchedule
from skidsteer_env.envs import ENV_ID
from skidsteer_env.errors import ConfigError


def test_success_schedule_rises_only_when_the_window_completes_often_enough():
    s = DifficultySchedule(CurriculumConfig(start=0.2, end=0.4, increment=0.1, window=4,
                                            threshold=0.75), 1000)  # fmt: skip
    assert not s.update(10, [True, True, False])  # window not full yet
    assert s.update(12, [True]) and s.high == pytest.approx(0.3)  # 3 of 4
    assert not s.update(20, [True, False, False, True])  # a fresh window, 2 of 4
    assert s.update(30, [True] * 4) and s.high == pytest.approx(0.4)
    assert not s.update(40, [True] * 8) and s.high == pytest.approx(0.4)  # capped at end
    assert [h for _, h in s.state()["raised_at"]] == pytest.approx([0.2, 0.3, 0.4])


def test_a_resumed_schedule_keeps_the_difficulty_it_had_reached():
    cfg = CurriculumConfig(start=0.1, end=1.0, increment=0.1, window=2, threshold=1.0)
    s = DifficultySchedule(cfg, 1000)
    s.update(5, [True, True])
    s.update(9, [True, True])
    state = json.loads(json.dumps(s.state()))  # as curriculum.json holds it
    resumed = DifficultySchedule(cfg, 2000)
    resumed.restore(state)
    assert resumed.high == pytest.approx(0.3)
    assert not resumed.update(9, [])  # no rise without a full window of successes
    assert resumed.update(20, [True, True]) and resumed.high == pytest.approx(0.4)
    assert [h for _, h in resumed.state()["raised_at"]] == pytest.approx([0.1, 0.2, 0.3, 0.4])


def test_linear_schedule_reaches_the_end_at_the_ramp_in_stages():
    s = DifficultySchedule(CurriculumConfig(schedule="linear", start=0.0, end=1.0, low=0.0,
                                            ramp=0.5), 1000)  # fmt: skip
    for t in range(0, 1001):
        s.update(t, [])
    steps = s.state()["raised_at"]
    assert steps[-1] == (500, 1.0) and len(steps) == 21


@pytest.mark.parametrize(("data", "fragment"), [
    ({"schedule": "random"}, "curriculum.schedule"),
    ({"start": 0.5, "end": 0.2}, "curriculum.end"),
    ({"threshold": 0}, "curriculum.threshold"),
    ({"pace": 1}, "curriculum.pace: unknown key"),
])  # fmt: skip
def test_bad_curriculum_settings_are_named(data, fragment):
    with pytest.raises(ConfigError, match=fragment.replace(".", r"\.")):
        CurriculumConfig.from_mapping(data)


def test_set_difficulty_sets_the_procedural_courses_drawn():
    env = gym.make(ENV_ID, course="random", random_length=60.0)
    env.unwrapped.set_difficulty(0.8, 0.8)
    env.reset(seed=0)
    assert env.unwrapped.course.id.endswith("-d0.800")
    env.unwrapped.set_difficulty(0.1, 0.1)
    env.reset(seed=0)
    assert env.unwrapped.course.id.endswith("-d0.100")
    with pytest.raises(ConfigError, match="set_difficulty.low"):
        env.unwrapped.set_difficulty(0.2, 0.5)
    env.close()


def test_default_difficulty_draw_is_unchanged():
    # without a curriculum the range is [0, random_difficulty], as before the hook existed
    env = gym.make(ENV_ID, course="random", random_length=60.0, random_difficulty=0.3)
    assert env.unwrapped.difficulty_range == (0.0, 0.3)
    env.close()


def test_train_with_the_pure_settings_runs_the_curriculum_and_records_it(tmp_path):
    from agents import train

    args = ["--algo", "ppo", "--config", str(train.AGENTS / "ppo_pure.yaml"),
            "--total-timesteps", "128", "--n-envs", "1", "--out", str(tmp_path), "--no-progress",
            "--set", "n_steps=64", "--set", "batch_size=32", "--set", "eval_freq=100000",
            "--set", "env.random_length=60.0", "--set", "curriculum.schedule=linear",
            "--set", "curriculum.ramp=0.5"]  # fmt: skip
    assert train.main(args) == 0
    state = json.loads((tmp_path / "curriculum.json").read_text())
    assert state["high"] == pytest.approx(1.0) and state["raised_at"][0] == [0, 0.1]


def test_train_refuses_a_curriculum_on_a_fixed_course(tmp_path, capsys):
    from agents import train

    args = ["--config", str(train.AGENTS / "ppo_pure.yaml"), "--course", "flat",
            "--out", str(tmp_path / "o")]  # fmt: skip
    assert train.main(args) == 2
    assert "curriculum" in capsys.readouterr().err
    assert not (tmp_path / "o").exists()


@pytest.mark.train("a training stopped and resumed")
def test_a_resumed_run_reaches_its_total_and_keeps_its_evaluations(tmp_path):
    """Stopped at 128 of 256 steps and resumed from the checkpoint: the run ends at 256 steps
    in all (not 128 more than asked), with the statistics saved beside the checkpoint and the
    evaluations from before the stop."""
    import numpy as np

    from agents import train

    common = ["--algo", "ppo", "--config", str(train.AGENTS / "ppo_pure.yaml"), "--n-envs", "1",
              "--out", str(tmp_path), "--no-progress", "--set", "n_steps=64",
              "--set", "batch_size=32", "--set", "eval_freq=64", "--set", "eval_episodes=1",
              "--set", "eval_max_distance=15.0", "--set", "checkpoint_freq=128",
              "--set", "env.random_length=60.0"]  # fmt: skip
    assert train.main(common + ["--total-timesteps", "128"]) == 0
    checkpoint = tmp_path / "checkpoints" / "rl_model_128_steps.zip"
    before = np.load(tmp_path / "evaluations.npz")["timesteps"].tolist()
    assert before == [64, 128]
    assert train.normalisation_stats(checkpoint).name == "rl_model_vecnormalize_128_steps.pkl"
    best = tmp_path / "best_model.zip"
    assert train.normalisation_stats(best).name == "best_model_vecnormalize.pkl"
    assert train.main(common + ["--total-timesteps", "256", "--resume", str(checkpoint)]) == 0
    from stable_baselines3 import PPO

    assert PPO.load(tmp_path / "final_model.zip").num_timesteps == 256
    evaluations = np.load(tmp_path / "evaluations.npz")
    assert evaluations["timesteps"].tolist() == [64, 128, 192, 256]


def test_a_resume_that_cannot_continue_is_refused_before_anything_is_written(tmp_path, capsys):
    import zipfile

    from agents import train

    checkpoint = tmp_path / "rl_model_100_steps.zip"
    args = ["--config", str(train.AGENTS / "ppo_pure.yaml"), "--resume", str(checkpoint),
            "--out", str(tmp_path / "o"), "--total-timesteps", "1000"]  # fmt: skip
    checkpoint.write_bytes(b"not a zip")
    assert train.main(args) == 2 and "not a saved SB3 model" in capsys.readouterr().err
    with zipfile.ZipFile(checkpoint, "w") as z:
        z.writestr("data", json.dumps({"num_timesteps": 100}))
    assert train.main(args) == 2 and "normalisation statistics" in capsys.readouterr().err
    (tmp_path / "rl_model_vecnormalize_100_steps.pkl").write_bytes(b"")
    assert train.main(args[:-1] + ["100"]) == 2
    assert "has 100 steps, --total-timesteps 100 are done" in capsys.readouterr().err
    assert not (tmp_path / "o").exists()


def test_a_resumed_evaluation_replaces_the_best_model_only_with_a_better_one(tmp_path):
    import numpy as np

    from agents import train

    path = tmp_path / "evaluations.npz"
    np.savez(path, timesteps=[10, 20], results=[[5.0, 7.0], [1.0, 2.0]], ep_lengths=[[3, 3]] * 2)

    class Callback:
        best_mean_reward = -np.inf

    cb = Callback()
    train.restore_evaluations(cb, path)
    assert cb.best_mean_reward == 6.0  # the mean of the best evaluation, not the last
    assert cb.evaluations_timesteps == [10, 20] and cb.evaluations_results[1] == [1.0, 2.0]


def test_a_model_is_loaded_with_the_statistics_it_was_evaluated_with(tmp_path):
    """best_model.zip with its own statistics, a checkpoint with its pair, final_model.zip with
    vecnormalize.pkl: a policy loaded from any of them normalises as it did in training."""
    from agents.policies import normalisation_stats

    for name in ("vecnormalize.pkl", "best_model_vecnormalize.pkl",
                 "rl_model_vecnormalize_300_steps.pkl"):  # fmt: skip
        (tmp_path / name).write_bytes(b"")
    assert normalisation_stats(tmp_path / "best_model.zip").name == "best_model_vecnormalize.pkl"
    assert normalisation_stats(tmp_path / "rl_model_300_steps.zip").name.endswith("_300_steps.pkl")
    assert normalisation_stats(tmp_path / "final_model.zip").name == "vecnormalize.pkl"
    assert normalisation_stats(tmp_path / "rl_model_400_steps.zip").name == "vecnormalize.pkl"
