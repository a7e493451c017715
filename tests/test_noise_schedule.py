"""A saved policy that schedules two networks by the sensors' noise (``noise_free_policy`` in
its ``config.yaml``, :class:`agents.policies.SB3Policy`): the teacher where the ``noise_std``
entry is 0, its own network elsewhere."""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
import pytest
import yaml
from tiny_run import TINY

pytest.importorskip("stable_baselines3")

SHIPPED = Path(__file__).parents[1] / "assets/policies/ppo_pure"


@pytest.fixture(scope="module")
def folders(tmp_path_factory):
    """A copy of the shipped pure policy (the teacher, ``teacher/``) and a 64-step network of
    its observation plus ``noise_std`` (``student/``, its config the teacher's with that extra),
    whose config names no teacher yet."""
    from agents import train

    root = tmp_path_factory.mktemp("schedule")
    teacher = root / "teacher"
    shutil.copytree(SHIPPED, teacher)
    config = yaml.safe_load((SHIPPED / "config.yaml").read_text())
    extras = [*config["env"]["observation_extras"], "noise_std"]
    run = root / "run"
    args = ["--config", str(train.AGENTS / "ppo_pure.yaml"), "--out", str(run), *TINY,
            "--set", f"env.observation_extras=[{','.join(extras)}]"]  # fmt: skip
    assert train.main(args) == 0
    student = root / "student"
    student.mkdir()
    shutil.copy(run / "final_model.zip", student / "model.zip")
    shutil.copy(run / "vecnormalize.pkl", student / "vecnormalize.pkl")
    config["env"]["observation_extras"] = extras
    (student / "config.yaml").write_text(yaml.safe_dump(config))
    return teacher, student, config


def _scheduled(student: Path, config: dict, teacher: object = "../teacher/model.zip"):
    from agents import SB3Policy

    (student / "config.yaml").write_text(yaml.safe_dump(config | {"noise_free_policy": teacher}))
    return SB3Policy(student / "model.zip")


def test_the_teacher_acts_without_noise_and_the_student_with_it(folders):
    from agents import SB3Policy

    teacher_dir, student_dir, config = folders
    alone = SB3Policy(student_dir / "model.zip")  # (its config names no teacher yet)
    teacher = SB3Policy(teacher_dir / "model.zip")
    scheduled = _scheduled(student_dir, config)
    rng = np.random.default_rng(0)
    n = teacher.model.observation_space.shape[0]
    obs = rng.normal(0.0, 0.5, size=(6, n + 1)).astype(np.float32)
    obs[:3, -1] = 0.0  # noise-free rows
    obs[3:, -1] = [0.2, 0.5, 1.0]
    expected_clean = teacher.predict(obs[:3, :-1])[0]
    expected_noisy = alone.predict(obs[3:])[0]
    assert np.abs(expected_clean - alone.predict(obs[:3])[0]).max() > 1e-3  # they differ
    for row in range(6):
        want = expected_clean[row] if row < 3 else expected_noisy[row - 3]
        np.testing.assert_allclose(scheduled.predict(obs[row])[0], want, rtol=0, atol=1e-6)
    batch = scheduled.predict(obs)[0]
    np.testing.assert_allclose(batch, np.concatenate([expected_clean, expected_noisy]), atol=1e-6)


def test_the_teacher_s_files_are_among_the_policy_s_so_the_bench_keys_them(folders):
    from agents.policies import policy_files
    from skidsteer_env.bench.store import policy_digest

    teacher_dir, student_dir, config = folders
    (student_dir / "config.yaml").write_text(yaml.safe_dump(config))
    plain = policy_digest(str(student_dir / "model.zip"))
    _scheduled(student_dir, config)
    files = {p.resolve() for p in policy_files(student_dir / "model.zip")}
    assert (teacher_dir / "model.zip").resolve() in files
    assert (teacher_dir / "vecnormalize.pkl").resolve() in files
    assert policy_digest(str(student_dir / "model.zip")) != plain


@pytest.mark.parametrize(
    ("change", "teacher", "fragment"),
    [
        ({}, "../missing/model.zip", "noise_free_policy"),
        ({}, 3, "noise_free_policy"),
        ({"observation_extras": ["previous_action", "noise_std"]}, None, "observation_extras"),
        ({"slip_limit": 0.5}, None, "env.slip_limit"),
    ],
)
def test_a_teacher_that_does_not_fit_is_refused_naming_the_key(folders, change, teacher,
                                                               fragment):  # fmt: skip
    from skidsteer_env.errors import ConfigError

    _, student_dir, config = folders
    changed = config | {"env": config["env"] | change}
    with pytest.raises(ConfigError, match=fragment):
        _scheduled(student_dir, changed, teacher or "../teacher/model.zip")
