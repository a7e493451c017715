"""Benchmark suites (held-out procedural cases beside the named courses) and rliable's
aggregate estimates: optimality gap, performance profiles, pooled intervals."""

from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pytest
import yaml

from skidsteer_env.bench import Settings, stats
from skidsteer_env.bench.analysis import strata
from skidsteer_env.bench.protocol import check_options
from skidsteer_env.bench.suite import SHIPPED, suite_settings
from skidsteer_env.cli import main
from skidsteer_env.courses import procedural
from skidsteer_env.courses.procedural import parse_procedural_id
from skidsteer_env.courses.suites import load_suite, suite_path
from skidsteer_env.errors import ConfigError


@pytest.mark.parametrize("name", sorted(SHIPPED))
def test_shipped_suite_files_are_what_their_generators_write(name):
    stored = yaml.safe_load(suite_path(name).read_text())
    assert stored == json.loads(json.dumps(SHIPPED[name]()))  # the YAML's types


def test_held_out_cases_are_outside_training_and_validation_and_span_the_conditions():
    heldout, validation = load_suite("heldout"), load_suite("validation")
    seeds = {parse_procedural_id(c.course)[0] for c in heldout.cases}
    checks = {parse_procedural_id(c.course)[0] for c in validation.cases}
    assert len(seeds) == len(heldout.cases) >= 50
    assert min(seeds) >= procedural.HELDOUT_SEED_BASE > procedural.TRAINING_SEED_END
    assert max(seeds) < procedural.VALIDATION_SEED_BASE <= min(checks)
    cells = {(parse_procedural_id(c.course)[1], c.conditions) for c in heldout.cases}
    difficulties = {d for d, _ in cells}
    assert len(cells) == len(difficulties) * 4 and min(difficulties) <= 0.1 <= 0.9 <= max(
        difficulties
    )
    assert len(heldout.courses) == 7


def test_a_case_s_options_go_over_the_protocol_s_key_by_key():
    suite = load_suite("heldout")
    settings = suite_settings(suite, ("navigator",), seed=3)
    slippery = next(c.course for c in suite.cases if c.conditions == "slippery")
    heavy = next(c.course for c in suite.cases if c.conditions == "heavy")
    opts = settings.env_options(slippery)
    assert opts["randomise"]["friction"] == 0.35 and opts["randomise"]["mass"] == 0.1
    assert "overrides" in settings.env_options(heavy)
    assert settings.env_options("flat") == Settings(("navigator",), ("flat",)).env_options()
    assert settings.episodes_of("flat") == 10 and settings.episodes_of(heavy) == 1


def test_procedural_courses_pool_into_one_stratum_and_overall_weighs_it_as_one_course():
    rows = strata(["flat", "procedural:1:0.5", "munson", "procedural:2:0.5"])
    assert rows["procedural"] == [["procedural:1:0.5", "procedural:2:0.5"]]
    assert rows["overall"] == [["flat"], ["procedural:1:0.5", "procedural:2:0.5"], ["munson"]]


def test_optimality_gap_is_the_mean_shortfall_below_the_navigator():
    assert stats.optimality_gap(np.array([0.2, 0.5, 0.0])) == 0.0
    assert stats.optimality_gap(np.array([-1.0, 1.0])) == pytest.approx(0.5)
    assert stats.optimality_gap(np.array([-0.2, -0.4, 0.3, 0.1])) == pytest.approx(0.15)


def test_performance_profile_falls_with_tau_and_a_better_policy_lies_above():
    rng = np.random.default_rng(0)
    base = [rng.normal(0.0, 0.2, 30), rng.normal(-0.1, 0.2, 30)]
    better = [s + 0.3 for s in base]
    f, lo, hi = stats.performance_profile(base, np.random.default_rng(1))
    g, _, _ = stats.performance_profile(better, np.random.default_rng(1))
    assert np.all(np.diff(f) <= 0) and np.all(lo <= f + 1e-12) and np.all(f <= hi + 1e-12)
    assert np.all(g >= f) and g.sum() > f.sum()


def test_aggregate_intervals_cover_their_point_and_the_known_iqm():
    rng = np.random.default_rng(2)
    hits = 0
    for _ in range(40):
        samples = [rng.normal(0.1, 0.3, 25), rng.normal(0.1, 0.3, 25)]
        est = stats.aggregate_intervals(samples, rng)
        for e in est.values():
            assert e["ci_low"] <= e["value"] + 1e-9 <= e["ci_high"] + 2e-9
        hits += est["iqm"]["ci_low"] <= 0.1 <= est["iqm"]["ci_high"]
    assert hits >= 33  # ~95 % coverage of the symmetric distribution's IQM (its mean)


def test_bad_suite_input_exits_2_naming_it(tmp_path, capsys):
    assert main(["bench", "--suite", "nosuch", "--out", str(tmp_path / "o")]) == 2
    assert main(["bench", "--suite", "validation", "--episodes", "2"]) == 2
    bad = tmp_path / "bad.yaml"
    bad.write_text("name: bad\ncases:\n  - {course: 'procedural:1:7'}\n")
    assert main(["bench", "--suite", str(bad), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert "no such suite" in err and "the suite decides it" in err
    assert "difficulty" in err and "Traceback" not in err
    assert not (tmp_path / "o").exists()


@pytest.mark.slow("three policies drive a suite of two procedural cases")
def test_a_suite_benchmark_writes_pooled_tables_and_rliable_figures(tmp_path):
    suite = tmp_path / "tiny.yaml"
    suite.write_text(
        "name: tiny\ncases:\n"
        "  - {course: 'procedural:4294967296:0.2:60'}\n"
        "  - {course: 'procedural:4294967297:0.6:60', conditions: noisy,"
        " options: {observation_noise: 0.05}}\ncase_episodes: 2\n"
    )
    out = tmp_path / "b"
    argv = ["bench", "--suite", str(suite), "--vs", "navigator:slip_limit=0.3",
            "--vs", "navigator:lookahead_min=8", "--out", str(out)]  # fmt: skip
    assert main(argv) == 0
    for name in ("aggregates.csv", "profiles.csv", "intervals.png", "profiles.png"):
        assert (out / name).stat().st_size > 1000, name
    episodes = pd.read_csv(out / "bench.csv")
    assert len(episodes) == 3 * 2 * 2
    summary = pd.read_csv(out / "summary.csv")
    assert set(summary.course) == {"procedural", "overall"}
    comparison = pd.read_csv(out / "comparison.csv")
    pairs = set(zip(comparison.policy, comparison.versus, strict=True))
    assert ("navigator:slip_limit=0.3", "navigator:lookahead_min=8") in pairs
    assert ("navigator:lookahead_min=8", "navigator") in pairs
    agg = pd.read_csv(out / "aggregates.csv")
    nav = agg[(agg.policy == "navigator") & (agg.course == "procedural")].set_index("estimator")
    # the navigator is the normaliser: its median episode on each case scores 0
    assert abs(nav.loc["median", "value"]) < 0.05
    sets = pd.read_csv(out / "conditions.csv")
    assert set(sets.conditions) == {"nominal", "noisy"} and (sets.n == 2).all()


def test_a_part_of_a_suite_stores_its_episodes_under_the_whole_suite_s_keys(tmp_path):
    from skidsteer_env.bench.protocol import tasks
    from skidsteer_env.bench.store import EpisodeStore

    suite = load_suite("heldout")
    whole = suite_settings(suite, ("navigator",), seed=2)
    cases = suite_settings(suite, ("navigator",), seed=2, parts=("cases",))
    assert set(cases.courses) == {c.course for c in suite.cases}
    mine = {t.course: t for t in tasks(whole)}
    for task in tasks(cases)[:5]:
        assert mine[task.course] == task
        assert EpisodeStore(tmp_path, cases).key(task) == EpisodeStore(tmp_path, whole).key(task)
    assert cases.course_conditions[suite.cases[3].course] == suite.cases[3].conditions


def test_only_needs_a_suite(tmp_path, capsys):
    assert main(["bench", "--only", "cases", "--out", str(tmp_path / "o")]) == 2
    assert "given without --suite" in capsys.readouterr().err


def test_a_suite_option_a_policy_s_config_sets_otherwise_is_refused_before_anything_runs(
    tmp_path, capsys
):
    policy = "assets/policies/candidates/ppo_pure_filtered_mpc_wide_tc/model.zip"  # slip 0.5
    suite = yaml.safe_load(suite_path("validation").read_text())
    suite["courses"], suite["cases"] = [], suite["cases"][:1]
    for slip, refused in ((0.3, True), (0.5, False)):
        suite["cases"][0]["options"] = {"slip_limit": slip}
        path = tmp_path / f"slip{slip}.yaml"
        path.write_text(yaml.safe_dump(suite))
        if refused:
            out = tmp_path / "o"
            assert main(["bench", "--suite", str(path), "--policy", policy, "--out", str(out)]) == 2
            err = capsys.readouterr().err
            assert "slip_limit" in err and "Traceback" not in err and not out.exists()
        else:
            check_options(suite_settings(load_suite(path), (policy,)))  # agreeing: no error
    tracker = "mpc:tuned,env.slip_limit=0.5"  # a tracker's env items are checked the same way
    with pytest.raises(ConfigError, match="slip_limit"):
        check_options(suite_settings(load_suite(tmp_path / "slip0.3.yaml"), (tracker,)))
