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
    import train

    args = ["--algo", "ppo", "--config", str(train.AGENTS / "ppo_pure.yaml"),
            "--total-timesteps", "128", "--n-envs", "1", "--out", str(tmp_path), "--no-progress",
            "--set", "n_steps=64", "--set", "batch_size=32", "--set", "eval_freq=100000",
            "--set", "env.random_length=60.0", "--set", "curriculum.schedule=linear",
            "--set", "curriculum.ramp=0.5"]  # fmt: skip
    assert train.main(args) == 0
    state = json.loads((tmp_path / "curriculum.json").read_text())
    assert state["high"] == pytest.approx(1.0) and state["raised_at"][0] == [0, 0.1]


def test_train_refuses_a_curriculum_on_a_fixed_course(tmp_path, capsys):
    import train

    args = ["--config", str(train.AGENTS / "ppo_pure.yaml"), "--course", "flat",
            "--out", str(tmp_path / "o")]  # fmt: skip
    assert train.main(args) == 2
    assert "curriculum" in capsys.readouterr().err
    assert not (tmp_path / "o").exists()
