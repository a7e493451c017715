"""One config style: train.py's settings (agents/settings.py) and the environment's options
(envs/options.py) are checked sections; what they accept and how they refuse."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from pydantic import ValidationError

from agents.settings import TrainSettings
from skidsteer_env.config.base import load_yaml
from skidsteer_env.envs.options import CourseFollowingConfig, RewardWeights, StartPerturbation
from skidsteer_env.errors import ConfigError

ROOT = Path(__file__).resolve().parents[1]
SHIPPED = sorted((ROOT / "agents").glob("*.yaml")) + sorted(
    (ROOT / "assets" / "policies").rglob("config.yaml")
)


@pytest.mark.parametrize("path", SHIPPED, ids=[str(p.relative_to(ROOT)) for p in SHIPPED])
def test_the_shipped_settings_and_the_configs_training_wrote_are_valid(path):
    """Every agents/*.yaml, and every config.yaml a run wrote (read back by --config)."""
    cfg = TrainSettings.from_mapping(load_yaml(path))
    CourseFollowingConfig.from_kwargs(cfg.env)


def _ppo(**changes):
    return load_yaml(ROOT / "agents" / "ppo.yaml") | changes


@pytest.mark.parametrize(("data", "fragment"), [
    (_ppo(learning_rate=-1), "learning_rate: got -1 (int) (allowed: a finite number >= 0"),
    (_ppo(n_steps=2.5), "n_steps: got 2.5 (float) (allowed: a whole number in [1,"),
    (_ppo(normalize="yes"), "normalize: got 'yes' (str) (allowed: true or false"),
    (_ppo(net_arch=[128, 0]), "net_arch: got [128, 0]"),
    (_ppo(algo="a2c"), "algo: 'a2c' (allowed: ppo, sac)"),
    (_ppo(lr=1e-3), "lr: unknown key (allowed: keys algo, env"),
    ({k: v for k, v in _ppo().items() if k != "n_epochs"}, "n_epochs: required key is missing"),
    (_ppo(algo="sac", buffer_size=10, tau=0.1, learning_starts=0, anchor={}),
     "anchor: set for sac (allowed: ppo only)"),
    (_ppo(algo="sac"), "buffer_size: required key is missing for sac"),
    (_ppo(eval_course="flat"), "eval_suite: give eval_course or eval_suite"),
    ({k: v for k, v in _ppo().items() if k != "eval_suite"}, "give eval_course or eval_suite"),
])  # fmt: skip
def test_a_bad_setting_is_named_with_what_is_allowed(data, fragment):
    with pytest.raises(ConfigError) as err:
        TrainSettings.from_mapping(data)
    assert str(err.value).startswith("train.py: ") and fragment in str(err.value), err.value


def test_options_take_numpy_numbers_and_sections_as_dicts_or_objects_and_stay_frozen():
    a = CourseFollowingConfig.from_kwargs(
        {"target_speed": np.float32(2.5), "render_width": np.int64(64), "reward": {"heading": 1}}
    )
    b = CourseFollowingConfig(target_speed=2.5, render_width=64, reward=RewardWeights(heading=1.0))
    assert a.target_speed == 2.5 and type(a.target_speed) is float
    assert a.render_width == 64 and type(a.render_width) is int
    assert a == b and hash(a.reward) == hash(b.reward)
    with pytest.raises(ValidationError):
        a.reward.heading = 2.0  # type: ignore[misc]
    with pytest.raises(ConfigError, match=r"start_perturbation.heading_deg: got 45 .* <= 30 deg"):
        StartPerturbation(heading_deg=45)
    with pytest.raises(ConfigError, match="render_height: got True"):
        CourseFollowingConfig(render_height=True)


def test_suite_evaluation_drives_each_case_in_turn_and_repeats_its_episode(tmp_path):
    from agents.suite_eval import SuiteEvalEnv
    from skidsteer_env.config import load_vehicle

    base_mass = load_vehicle("prototype").chassis.mass
    suite = tmp_path / "two.yaml"
    suite.write_text("name: two\ncases:\n  - {course: 'procedural:4294967296:0.2:60'}\n"
                     "  - {course: 'procedural:4294967297:0.6:60', options: "
                     "{observation_noise: 0.05}}\n")  # fmt: skip
    env = SuiteEvalEnv({"course": "random", "randomise": {"mass": 0.1}}, str(suite), seed=5)
    try:
        first = [env.reset()[0] for _ in range(4)]  # cases 0, 1, 0, 1
        assert env.n_cases == 2 and env.observation_space.contains(first[0])
        assert np.array_equal(first[0], first[2]) and np.array_equal(first[1], first[3])
        assert not np.array_equal(first[0], first[1])
        courses = []
        for _ in range(2):
            _, info = env.reset()
            courses.append(env._course)
            assert info["conditions"]["mass_kg"] == base_mass  # training's randomisation is off
        assert courses == ["procedural:4294967296:0.2:60", "procedural:4294967297:0.6:60"]
    finally:
        env.close()
