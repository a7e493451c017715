"""Checkpoint selection on the composite (``skidsteer_env.bench.selection``, ``skidsteer
select``, the ``select_suite`` training setting): a checkpoint is driven with its run's
options, the better policy is ranked first and copied with its own statistics, and a training
run scores its checkpoints as it saves them."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest
import yaml

from tests.tiny_run import TINY

SHIPPED = Path(__file__).resolve().parents[1] / "assets" / "policies" / "ppo_pure"


def test_a_checkpoint_is_driven_with_its_runs_environment_options(tmp_path):
    from agents.policies import SB3Policy, model_config

    (tmp_path / "checkpoints").mkdir()
    config = yaml.safe_load((SHIPPED / "config.yaml").read_text())
    config["env"]["state_estimator"] = True
    (tmp_path / "config.yaml").write_text(yaml.safe_dump(config))
    checkpoint = tmp_path / "checkpoints" / "rl_model_100_steps.zip"
    shutil.copyfile(SHIPPED / "model.zip", checkpoint)
    assert model_config(checkpoint) == tmp_path / "config.yaml"
    assert SB3Policy(checkpoint).env_kwargs["state_estimator"] is True
    assert model_config(SHIPPED / "model.zip") == SHIPPED / "config.yaml"


def test_select_refuses_a_folder_without_models(tmp_path):
    from skidsteer_env.bench.selection import candidates
    from skidsteer_env.errors import ConfigError

    with pytest.raises(ConfigError, match="no saved model"):
        candidates(tmp_path)
    with pytest.raises(ConfigError, match="not a folder"):
        candidates(tmp_path / "absent")


def test_a_copy_of_a_checkpoint_is_not_scored_twice(tmp_path):
    from skidsteer_env.bench.selection import candidates

    (tmp_path / "checkpoints").mkdir()
    for steps in (200, 100):
        shutil.copyfile(SHIPPED / "model.zip", tmp_path / f"checkpoints/rl_model_{steps}_steps.zip")
    shutil.copyfile(SHIPPED / "vecnormalize.pkl",
                    tmp_path / "checkpoints/rl_model_vecnormalize_100_steps.pkl")  # fmt: skip
    shutil.copyfile(SHIPPED / "model.zip", tmp_path / "best_model.zip")
    shutil.copyfile(SHIPPED / "vecnormalize.pkl", tmp_path / "best_model_vecnormalize.pkl")
    shutil.copyfile(SHIPPED / "model.zip", tmp_path / "final_model.zip")  # no statistics
    names = [p.relative_to(tmp_path).as_posix() for p in candidates(tmp_path)]
    assert names == ["checkpoints/rl_model_100_steps.zip", "checkpoints/rl_model_200_steps.zip"]


def _tiny_suite(path: Path) -> Path:
    cases = [{"course": f"procedural:{4296015872 + k}:0.1:80", "conditions": "nominal"}
             for k in range(2)]  # fmt: skip
    path.write_text(yaml.safe_dump({"name": "tiny", "cases": cases}))
    return path


@pytest.mark.train("a run that scores its checkpoint, then the shipped policy beside it")
def test_the_shipped_policy_is_selected_over_an_untrained_checkpoint(tmp_path):
    from agents import train
    from skidsteer_env.bench.selection import SELECTED, TABLE, select

    suite = str(_tiny_suite(tmp_path / "tiny.yaml"))
    run = tmp_path / "run"
    args = ["--config", str(train.AGENTS / "ppo_pure.yaml"), "--out", str(run), *TINY,
            "--set", "checkpoint_freq=64", "--set", f"select_suite={suite}"]  # fmt: skip
    assert train.main(args) == 0
    untrained = run / "checkpoints" / "rl_model_64_steps.zip"
    first = (run / TABLE).read_text()
    assert "checkpoints/rl_model_64_steps.zip" in first
    assert (run / SELECTED).read_bytes() == untrained.read_bytes()

    shipped = run / "checkpoints" / "rl_model_999_steps.zip"
    shutil.copyfile(SHIPPED / "model.zip", shipped)
    shutil.copyfile(SHIPPED / "vecnormalize.pkl", run / "checkpoints"
                    / "rl_model_vecnormalize_999_steps.pkl")  # fmt: skip
    table = select(run, suite, models=[shipped])
    assert list(table.model) == [  # the earlier row kept
        "checkpoints/rl_model_999_steps.zip",
        "checkpoints/rl_model_64_steps.zip",
    ]
    assert table.iqm.iloc[0] > table.iqm.iloc[1]
    assert (run / SELECTED).read_bytes() == shipped.read_bytes()
    stats = run / "selected_model_vecnormalize.pkl"
    assert stats.read_bytes() == (SHIPPED / "vecnormalize.pkl").read_bytes()


@pytest.mark.parametrize("suite", ["no-such-suite", "heldout-courses-only"])
def test_train_refuses_a_select_suite_that_cannot_score(suite, tmp_path, capsys):
    from agents import train
    from tests.tiny_run import assert_refused

    if suite == "heldout-courses-only":
        suite = tmp_path / "named.yaml"
        suite.write_text(yaml.safe_dump({"name": "named", "courses": ["flat"]}))
    args = ["--config", str(train.AGENTS / "ppo_pure.yaml"), "--out", str(tmp_path / "o"),
            *TINY, "--set", f"select_suite={suite}"]  # fmt: skip
    assert_refused(args, tmp_path / "o", capsys, "select_suite" if "named" in str(suite)
                   else "no-such-suite")  # fmt: skip


def test_select_refuses_a_model_that_is_not_one(tmp_path, capsys):
    from skidsteer_env.cli import main

    (tmp_path / "checkpoints").mkdir()
    shutil.copyfile(SHIPPED / "model.zip", tmp_path / "checkpoints" / "rl_model_1_steps.zip")
    not_a_model = tmp_path / "notes.zip"
    not_a_model.write_text("not a zip")
    assert main(["select", str(tmp_path), "--model", str(not_a_model)]) == 2
    assert "--model" in capsys.readouterr().err
    assert not (tmp_path / "selection.csv").exists()
