"""A benchmark stopped part way resumes from its output folder: finished episodes are read back
(not driven again) and give the tables an uninterrupted run gives; an episode whose conditions
or policy files differ, or whose file is not whole, is driven again."""

from __future__ import annotations

import shutil
from dataclasses import replace
from pathlib import Path

import pandas as pd
import pytest

from skidsteer_env.bench import Settings, bench, runner
from skidsteer_env.bench.protocol import tasks
from skidsteer_env.bench.store import PACK, EpisodeStore, policy_digest

RESIDUAL = Path(__file__).parents[1] / "assets/policies/ppo_residual"


def _counting(monkeypatch) -> list:
    driven: list = []
    real = runner.run_task

    def run_task(task, settings, report=None):
        driven.append((task.policy, task.course, task.episode))
        return real(task, settings, report)

    monkeypatch.setattr(runner, "run_task", run_task)
    return driven


@pytest.mark.slow("a benchmark stopped and resumed against an uninterrupted one")
def test_a_stopped_benchmark_resumes_with_the_results_of_an_uninterrupted_one(
    tmp_path, monkeypatch
):
    full = Settings(("navigator",), ("flat",), episodes=3, max_distance=20.0, seed=2)
    uninterrupted = bench(full)
    driven = _counting(monkeypatch)
    bench(replace(full, episodes=2), out_dir=tmp_path)  # stopped after two episodes
    assert len(driven) == 2 and len(list((tmp_path / "episodes").glob("*.json"))) == 2
    driven.clear()
    resumed = bench(full, out_dir=tmp_path)
    assert driven == [("navigator", "flat", 2)]  # only the episode not finished
    pd.testing.assert_frame_equal(resumed.episodes, uninterrupted.episodes)
    pd.testing.assert_frame_equal(resumed.summary, uninterrupted.summary)
    pd.testing.assert_frame_equal(resumed.segments, uninterrupted.segments)


@pytest.mark.slow("benchmarks driven three times")
def test_other_conditions_or_a_broken_file_are_driven_again(tmp_path, monkeypatch):
    settings = Settings(("navigator",), ("flat",), episodes=1, max_distance=20.0, seed=2)
    bench(settings, out_dir=tmp_path)
    driven = _counting(monkeypatch)
    bench(replace(settings, max_distance=25.0), out_dir=tmp_path)
    bench(replace(settings, observation_noise=0.01), out_dir=tmp_path)
    assert len(driven) == 2
    store = EpisodeStore(tmp_path, settings)
    path = store.folder / f"{store.key(tasks(settings)[0])}.json"
    whole = path.read_text()
    path.write_text(whole[:100])  # a file cut short
    bench(settings, out_dir=tmp_path)
    path.write_text('{"rows": []}')  # a whole file, but not an episode
    bench(settings, out_dir=tmp_path)
    assert len(driven) == 4


def test_a_policy_is_known_by_its_files_not_its_path(tmp_path):
    a, b = tmp_path / "a", tmp_path / "b"
    for folder in (a, b):
        shutil.copytree(RESIDUAL, folder)
    assert policy_digest(str(a / "model.zip")) == policy_digest(str(b / "model.zip"))
    with (b / "config.yaml").open("a") as f:
        f.write("\n# retrained\n")
    assert policy_digest(str(a / "model.zip")) != policy_digest(str(b / "model.zip"))
    assert policy_digest("navigator") == "navigator"
    # a navigator with settings is known by its settings, however they are written
    tc = policy_digest("navigator:slip_limit=0.5")
    assert tc == policy_digest("navigator: slip_limit=0.50,") != policy_digest("navigator")
    assert tc != policy_digest("navigator:slip_limit=0.4")
    # the other trackers are known by name and settings too: no two share a stored episode
    trackers = ["stanley", "mpc", "stanley:stanley_gain=2", "mpc:slip_scale=0", "navigator"]
    assert len({policy_digest(p) for p in [*trackers, "navigator:slip_limit=0.5"]}) == 6


def test_a_policy_linking_another_model_beside_its_own_config_is_another_policy(tmp_path):
    """A folder whose model.zip links another folder's, beside a config.yaml of its own (one
    that changes what the observations mean), is keyed apart: the links are not followed to
    the other folder's config."""
    from skidsteer_env.bench.store import policy_digest

    base = tmp_path / "base"
    base.mkdir()
    (base / "model.zip").write_bytes(b"weights")
    (base / "config.yaml").write_text("env: {}\n")
    linked = tmp_path / "linked"
    linked.mkdir()
    (linked / "model.zip").symlink_to(base / "model.zip")
    (linked / "config.yaml").write_text("env: {state_estimator: true}\n")
    assert policy_digest(str(linked / "model.zip")) != policy_digest(str(base / "model.zip"))


@pytest.mark.slow("a benchmark rebuilt from its pack, and given a second policy")
def test_a_report_kept_without_its_episode_files_is_rebuilt_from_its_pack(tmp_path, monkeypatch):
    settings = Settings(("navigator",), ("flat",), episodes=2, max_distance=20.0, seed=2)
    first = bench(settings, out_dir=tmp_path)
    shutil.rmtree(tmp_path / "episodes")  # the folder as kept in git: the pack only
    driven = _counting(monkeypatch)
    rebuilt = bench(settings, out_dir=tmp_path)
    assert driven == []
    pd.testing.assert_frame_equal(rebuilt.episodes, first.episodes)
    pd.testing.assert_frame_equal(rebuilt.segments, first.segments)
    # another policy beside it: only its episodes are driven, and the pack holds both
    both = replace(settings, policies=("navigator", "navigator:slip_limit=0.5"))
    bench(both, out_dir=tmp_path)
    assert sorted(driven) == [("navigator:slip_limit=0.5", "flat", k) for k in range(2)]
    shutil.rmtree(tmp_path / "episodes")
    store = EpisodeStore(tmp_path, both)
    assert len(store.packed()) == 4
    # a pack cut short is not read (the episodes are driven again)
    (tmp_path / PACK).write_bytes((tmp_path / PACK).read_bytes()[:200])
    assert EpisodeStore(tmp_path, both).packed() == {}
    driven.clear()
    bench(settings, out_dir=tmp_path)
    assert len(driven) == 2


def test_a_tracker_setting_added_later_changes_the_key_only_when_it_is_used():
    """Episodes stored before a setting existed match while it holds the value they were
    driven with (the setting is left out of the key); any other value is a new policy."""
    for tracker in ("navigator:tuned", "mpc:tuned", "stanley"):
        assert "turning_adaptation" not in policy_digest(tracker)
    for plain, adapted in [("mpc", "mpc:turning_adaptation=0.2"),
                           ("navigator:slip_limit=0.5",
                            "navigator:slip_limit=0.5,turning_adaptation=0.2")]:  # fmt: skip
        assert policy_digest(adapted) != policy_digest(plain)
        assert "turning_adaptation" in policy_digest(adapted)
