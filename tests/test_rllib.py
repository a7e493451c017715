"""agents.rllib: PPO with Ray RLlib over the batched environment (N vehicles per env runner).

The option checks need no RLlib (fast tier); the training smoke test runs where ray[rllib] is
installed (``pip install -e '.[rllib]'``, a venv of its own: it pins gymnasium 1.2.x)."""

from __future__ import annotations

import json
import re
from pathlib import Path

import numpy as np
import pytest

from agents import rllib

TINY = [  # a few hundred steps: 100 per vehicle per update, 5 s episodes on 100 m courses
    "--config", "agents/ppo.yaml", "--set", "n_steps=100", "--set", "batch_size=100",
    "--set", "n_epochs=2", "--set", "env.max_episode_time=5", "--set", "env.random_length=100",
    "--set", "checkpoint_freq=200", "--num-env-runners", "2", "--envs-per-runner", "1",
]  # fmt: skip


@pytest.mark.parametrize(
    "extra, fragment",
    [
        (["--config", "agents/sac.yaml"], "algo"),
        (["--set", "imitation={rounds: 2}"], "imitation"),
        (["--set", "mirror_passes=2"], "mirror_passes"),
        (["--set", "env.control_rate=-5"], "control_rate"),
        (["--set", "env.no_such_option=1"], "no_such_option"),
        (["--course", "no-such-course"], "no-such-course"),
        (["--num-env-runners", "-1"], "--num-env-runners"),
        (["--set", "net_arch={pi: [64], vf: [32]}"], "net_arch"),
    ],
)
def test_a_bad_option_is_named_exit_2_nothing_written(tmp_path, capsys, extra, fragment):
    out = tmp_path / "run"
    code = rllib.main(["--config", "agents/ppo.yaml", *extra, "--out", str(out)])
    err = capsys.readouterr().err
    assert code == 2
    assert fragment in err and "Traceback" not in err
    assert not out.exists()


def test_a_resume_from_a_folder_that_is_no_checkpoint_is_refused(tmp_path, capsys):
    code = rllib.main(["--config", "agents/ppo.yaml", "--resume", str(tmp_path),
                       "--out", str(tmp_path / "run")])  # fmt: skip
    assert code == 2
    assert "is not a checkpoint of agents.rllib" in capsys.readouterr().err


def test_without_rllib_the_command_says_how_to_install_it(tmp_path, capsys, monkeypatch):
    monkeypatch.setattr(rllib.importlib.util, "find_spec", lambda name: None)
    code = rllib.main(["--config", "agents/ppo.yaml", "--out", str(tmp_path / "run")])
    err = capsys.readouterr().err
    assert code == 2
    assert "ray[rllib] is not installed" in err and ".[train,rllib]" in err
    assert "Traceback" not in err


def test_vehicle_k_over_all_runners_is_seeded_seed_plus_1000_k():
    # RLlib resets runner r's vector environment with seed + r (r = 1, 2, ...)
    envs = [rllib.SeededVectorEnv.__new__(rllib.SeededVectorEnv) for _ in range(2)]
    for r, env in enumerate(envs, start=1):
        env.runner, env.num_envs = r, 3
    assert [s for r, env in enumerate(envs, 1) for s in env.seeds(7 + r)] == [
        7, 1007, 2007, 3007, 4007, 5007]  # fmt: skip


def _steps(run) -> list[int]:
    return [json.loads(line)["steps"] for line in (run / "progress.jsonl").read_text().splitlines()]


@pytest.mark.slow("starts a local Ray with 2 env runners and trains PPO twice (~1-2 min)")
def test_ppo_trains_checkpoints_resumes_and_the_policy_drives(tmp_path):
    pytest.importorskip("ray.rllib.algorithms.ppo")
    import gymnasium as gym

    import skidsteer_env  # noqa: F401  (registers the environment)

    run = tmp_path / "run"
    assert rllib.main([*TINY, "--total-timesteps", "200", "--out", str(run)]) == 0
    first = _steps(run)
    assert first[-1] >= 200
    saved = run / "checkpoints" / f"step_{first[-1]}"
    assert (saved / "rllib_checkpoint.json").is_file()
    before = rllib.RLlibPolicy(saved)

    # resumed with the runner's vehicles sampled in the driver: no second start of runners
    more = [*TINY, "--num-env-runners", "0", "--total-timesteps", "400"]
    assert rllib.main([*more, "--resume", str(saved), "--out", str(run)]) == 0
    steps = _steps(run)
    assert steps[-1] >= 400 and steps[len(first)] > first[-1]  # went on from the checkpoint
    after = rllib.RLlibPolicy(run / "final")
    # the observation statistics went on from the checkpoint's (a fresh filter would hold the
    # resumed run's ~200 observations only)
    pushes = [p.filter.running_stats.num_pushes for p in (before, after)]
    assert pushes[1] >= pushes[0] + 100

    env = gym.make("SkidSteer/CourseFollowing-v0", course="random", random_length=100.0,
                   max_episode_time=5.0, random_difficulty=0.5)  # fmt: skip
    obs, _ = env.reset(seed=3)
    changed = False
    for _ in range(40):
        action = after.act(obs)
        assert action.shape == env.action_space.shape and np.all(np.abs(action) <= 1.0)
        changed |= not np.allclose(action, before.act(obs))  # the resumed run trained on
        obs, _, terminated, truncated, _ = env.step(action)
        assert np.all(np.isfinite(obs))
        if terminated or truncated:
            break
    env.close()
    assert changed


def test_every_flag_docs_training_shows_for_agents_rllib_exists(capsys):
    doc = (Path(__file__).parents[1] / "docs" / "TRAINING.md").read_text()
    lines = [
        line.split("agents.rllib", 1)[1] for line in doc.splitlines() if "-m agents.rllib" in line
    ]
    shown = {flag for line in lines for flag in re.findall(r"--[a-z][a-z0-9-]*", line)}
    with pytest.raises(SystemExit):
        rllib.parse_args(["--help"])
    text = capsys.readouterr().out
    assert {"--num-env-runners", "--address"} <= shown
    assert not sorted(f for f in shown if not re.search(rf"{f}\b", text))
