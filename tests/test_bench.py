"""``skidsteer bench``: the statistics cover known means (and are not too narrow), the protocol's
seeds are paired and draw the conditions, any job count gives the same results, bad input exits
2 with a message, and the outputs are written."""

from __future__ import annotations

import json
from pathlib import Path

import gymnasium as gym
import numpy as np
import pandas as pd
import pytest

import skidsteer_env  # noqa: F401  (registers the environment)
from skidsteer_env.bench import Settings, analysis, bench, episode_seed, stats
from skidsteer_env.cli import main
from skidsteer_env.envs import ENV_ID

TRIALS = 300


def _coverage(draw, truth: float, aggregate: str = "mean") -> float:
    """Fraction of ``TRIALS`` intervals (fresh data each) that cover ``truth``."""
    hits = 0
    for t in range(TRIALS):
        rng = np.random.default_rng(1000 + t)
        est = stats.mean_interval(draw(rng), stats.rng_for(t, "coverage"), aggregate)
        hits += est["ci_low"] <= truth <= est["ci_high"]
    return hits / TRIALS


def test_stratified_interval_covers_the_known_mean_of_course_means_95_percent_of_the_time():
    # three "courses" with different means and spreads, 15 episodes each: the estimand is the
    # mean over courses of each course's mean (every course weighs the same)
    means, sds = np.array([100.0, 10.0, -3.0]), np.array([8.0, 1.0, 0.5])

    def draw(rng):
        return [rng.normal(m, s, 15) for m, s in zip(means, sds, strict=True)]

    cover = _coverage(draw, float(means.mean()))
    # binomial sd at 95 % over 300 trials is 1.3 %; the percentile bootstrap runs a little
    # narrow at n = 15. A 90 % interval (or an unstratified, pooled one) would sit near 0.90
    # or below; a 99 % one near 0.99: both fail.
    assert 0.915 <= cover <= 0.975, cover


def test_interval_width_is_that_of_the_mean_not_of_the_data():
    # one deterministic instance: 40 normal episodes, sd 2: the 95 % interval of the mean is
    # about +-1.96 * 2 / sqrt(40) = +-0.62 wide, around the sample mean; an interval of the
    # data (+-3.9) or a degenerate one fails
    rng = np.random.default_rng(5)
    x = rng.normal(7.0, 2.0, 40)
    est = stats.mean_interval([x], stats.rng_for(0, "width"))
    half = (est["ci_high"] - est["ci_low"]) / 2
    assert est["value"] == pytest.approx(x.mean())
    assert est["ci_low"] + 0.7 * half <= x.mean() <= est["ci_high"] - 0.7 * half
    assert half == pytest.approx(1.96 * x.std(ddof=1) / np.sqrt(40), rel=0.15)


def test_iqm_interval_covers_the_known_interquartile_mean():
    # for a normal distribution the IQM is its mean (symmetry); outliers do not move it
    def draw(rng):
        x = rng.normal(3.0, 1.0, 20)
        x[0] = 1e6  # a wild episode: the mean's interval would miss 3, the IQM's must not
        return [x]

    assert 0.9 <= _coverage(draw, 3.0, "iqm") <= 0.995


def _fake_episodes(rng: np.random.Generator, gain: float, n: int = 12) -> pd.DataFrame:
    """A synthetic benchmark: the navigator and a policy on two courses, the policy's time
    lower by ``gain`` x the navigator's (paired: the same seed, the same conditions)."""
    rows = []
    for course, (t0, x0, e0) in {"a": (100.0, 0.05, 2.0), "b": (300.0, 0.02, 1.5)}.items():
        for k in range(n):
            base = t0 * (1 + 0.05 * rng.normal())  # the episode's conditions, shared
            for policy, t in (("navigator", base), ("policy", base * (1 - gain))):
                t = t * (1 + 0.01 * rng.normal())
                rows.append({"policy": policy, "course": course, "episode": k, "success": 1.0,
                             "time_s": t, "target_time_s": 0.5 * t0,
                             "cross_track_rms_m": x0, "max_roll_deg": 1.0,
                             "source_energy_kwh_per_km": e0, "outcome": "completed"})  # fmt: skip
    df = pd.DataFrame(rows)
    for m in analysis.METRICS:
        if m not in df:
            df[m] = 1.0
    return analysis.add_composite(df.drop(columns="composite"))


def test_composite_gain_of_a_synthetic_policy_is_found_with_an_interval_excluding_zero():
    # time 10 % lower with weight 0.4: the composite is higher by 0.04 on every course
    episodes = _fake_episodes(np.random.default_rng(0), 0.10)
    table = analysis.comparison(episodes, seed=0).set_index("course")
    for course in ("a", "b", "overall"):
        row = table.loc[course]
        assert row.delta_ci_low <= 0.04 <= row.delta_ci_high, row
        assert row.beats and row.delta_ci_low > 0.0
        assert row.p_improvement > 0.8 and row.p_ci_low > 0.5  # unpaired: all pairs


def test_driving_faster_than_the_speed_targets_earns_nothing():
    # the same synthetic policy, 10 % faster, but both drive faster than the targets ask:
    # the composite counts the targets' own time for both, so no gain
    episodes = _fake_episodes(np.random.default_rng(0), 0.10)
    episodes["target_time_s"] = episodes.groupby("course").time_s.transform("max") * 1.1
    episodes = analysis.add_composite(episodes.drop(columns="composite"))
    row = analysis.comparison(episodes, seed=0).set_index("course").loc["overall"]
    assert row.delta == pytest.approx(0.0, abs=1e-12) and not row.beats


@pytest.mark.slow("a benchmark of two policies over several seeds")
def test_no_gain_is_not_called_a_gain():
    # the same policy as the navigator in distribution: the paired difference's interval
    # covers 0 in about 95 % of repeated benchmarks, and beats is rare
    beats, covers = 0, 0
    for t in range(60):
        episodes = _fake_episodes(np.random.default_rng(t), 0.0)
        row = analysis.comparison(episodes, seed=t).set_index("course").loc["overall"]
        beats += bool(row.beats)
        covers += row.delta_ci_low <= 0.0 <= row.delta_ci_high
    assert covers >= 52 and beats <= 5


def test_composite_scores_failures_as_the_worst_and_the_navigator_median_as_zero():
    ref = {"time_s": 100.0, "cross_track_rms_m": 0.05, "source_energy_kwh_per_km": 2.0}
    s = stats.composite(np.array([100.0, 90.0, 100.0, np.nan, 500.0]),
                        np.array([0.05, 0.05, 0.025, np.nan, 5.0]),
                        np.array([2.0, 2.0, 2.0, np.nan, 9.0]),
                        np.array([1, 1, 1, 0, 1]), ref)  # fmt: skip
    assert s[0] == pytest.approx(0.0)
    assert s[1] == pytest.approx(0.04)  # 10 % faster, weight 0.4
    assert s[2] == pytest.approx(0.15)  # half the cross-track, weight 0.3
    assert s[3] == stats.FAIL_SCORE and s[4] == stats.FAIL_SCORE


def test_seeds_are_paired_across_policies_and_draw_the_conditions():
    assert episode_seed(0, "flat", 3) == episode_seed(0, "flat", 3)
    assert len({episode_seed(0, "flat", k) for k in range(20)}) == 20
    assert episode_seed(0, "flat", 0) != episode_seed(0, "munson", 0)
    options = Settings(("navigator",), ("flat",)).env_options()
    seen = []
    for action_type in ("sides", "residual"):  # the navigator's and the residual's envs
        env = gym.make(ENV_ID, course="flat", max_distance=20.0, action_type=action_type,
                       **options)  # fmt: skip
        seen.append([env.reset(seed=episode_seed(0, "flat", k))[1]["conditions"]
                     for k in range(4)])  # fmt: skip
        env.close()
    assert seen[0] == seen[1]
    soc = [c["start_soc"] for c in seen[0]]
    lateral = [c["start_lateral_m"] for c in seen[0]]
    assert len(set(soc)) == 4 and all(0.3 - 1e-9 <= v <= 0.9 + 1e-9 for v in soc)
    assert len(set(lateral)) == 4 and all(abs(v) <= 0.5 for v in lateral)


def test_new_env_options_leave_the_earlier_draws_as_they_were():
    def conditions(**kw):
        env = gym.make(ENV_ID, course="flat", max_distance=20.0,
                       randomise={"mass": 0.1, "soil": 0.3, "friction": 0.1}, **kw)  # fmt: skip
        obs, info = env.reset(seed=11)
        env.close()
        return obs, info["conditions"]

    obs0, plain = conditions()
    obs1, perturbed = conditions(start_perturbation={"lateral_m": 0.5, "heading_deg": 3.0},
                                 observation_noise=0.1)  # fmt: skip
    for key in ("mass_kg", "soil_strength", "friction_scale"):
        assert plain[key] == perturbed[key]
    assert plain["start_lateral_m"] == 0.0 and perturbed["start_lateral_m"] != 0.0
    # the lateral error seen at the start is the drawn offset (obs[7] is lateral / 5 m)
    assert float(obs0[7]) == 0.0
    assert abs(float(obs1[7]) * 5.0 - perturbed["start_lateral_m"]) < 0.5  # plus the noise


def test_observation_extras_append_the_last_action_and_the_speeds_ahead():
    env = gym.make(ENV_ID, course="flat", max_distance=20.0,
                   observation_extras=["previous_action", "speed_ahead"])  # fmt: skip
    obs, _ = env.reset(seed=0)
    assert obs.shape == (27 + 2 + 5,)
    assert np.all(obs[27:29] == 0.0)
    action = np.array([0.3, -0.2], dtype=np.float32)
    obs, *_ = env.step(action)
    np.testing.assert_array_equal(obs[27:29], action)
    assert np.allclose(obs[29:], obs[19])  # one speed everywhere on the flat course
    env.close()


@pytest.mark.slow("the same benchmark run at two job counts")
def test_any_job_count_gives_the_same_results():
    residual = str(Path(__file__).parents[1] / "assets/policies/ppo_residual/model.zip")
    settings = Settings((residual, "navigator"), ("flat",), episodes=2, max_distance=20.0, seed=4)
    one = bench(settings, jobs=1)
    two = bench(settings, jobs=2)
    pd.testing.assert_frame_equal(one.episodes, two.episodes)
    pd.testing.assert_frame_equal(one.summary, two.summary)
    pd.testing.assert_frame_equal(one.comparison, two.comparison)
    assert one.episodes.seed.nunique() == 2 and len(one.episodes) == 4


@pytest.mark.slow("a benchmark of several policies over several seeds")
def test_bench_writes_its_tables_and_figures(tmp_path):
    out = tmp_path / "b"
    residual = str(Path(__file__).parents[1] / "assets/policies/ppo_residual/model.zip")
    argv = ["bench", "--policy", residual, "--courses", "flat", "--max-distance", "60",
            "--episodes", "2", "--jobs", "2", "--out", str(out)]  # fmt: skip
    assert main(argv) == 0
    for name in (
        "bench.json",
        "bench.csv",
        "summary.csv",
        "comparison.csv",
        "weakness.csv",
        "segments.csv",
        "bench.md",
        "metrics.png",
        "outcomes.png",
        "weakness.png",
    ):
        assert (out / name).stat().st_size > 1000 or name.endswith("csv"), name
    b = json.loads((out / "bench.json").read_text())
    assert len(b["episodes"]) == 4 and b["command_line"] == ["skidsteer", *argv]
    assert b["protocol"]["weights"] == {"time": 0.4, "cross_track": 0.3, "energy": 0.3}
    rows = pd.read_csv(out / "bench.csv")
    assert len(rows) == 4 and set(rows.outcome) == {"completed"}
    assert set(rows.policy) == {residual, "navigator"}  # the reference is always there
    summary = pd.read_csv(out / "summary.csv")
    assert {"overall", "flat"} == set(summary.course)
    assert (summary.ci_low <= summary["mean"] + 1e-12).all()
    assert len(pd.read_csv(out / "comparison.csv")) == 2  # flat and overall
    segments = pd.read_csv(out / "segments.csv")
    assert len(segments) == 4 and segments.time_s.gt(0).all()  # one 50 m segment each
    weak = pd.read_csv(out / "weakness.csv")
    assert {"episode", "segment"} == set(weak.level)
    md = (out / "bench.md").read_text()
    assert "better than the navigator" in md and "source energy per km" in md


BAD = [
    (["--episodes", "0"], "--episodes: 0 is not allowed"),
    (["--jobs", "0"], "--jobs: 0 is not allowed"),
    (["--randomise", "mass=5"], "randomise.mass: got 5.0"),
    (["--randomise", "grip=0.1"], "randomise.grip: unknown key"),
    (["--perturb", "lateral_m=wide"], "not KEY=NUMBER"),
    (["--perturb", "heading_deg=90"], "start_perturbation.heading_deg: got 90.0"),
    (["--observation-noise", "-1"], "--observation-noise: -1 is not allowed"),
    (["--policy", "missing.zip"], "no such policy"),
    (["--policy", "navigator:slip_limit=1.5"], "slip_limit: Input should be less than 1"),
    (["--policy", "navigator:grip=2"], "grip: Extra inputs are not permitted"),
    (["--policy", "navigator:slip_limit"], "not KEY=VALUE"),
    (["--policy", "stanley:gain=2"], "gain: Extra inputs are not permitted"),
    (["--policy", "mpc:horizon_steps=1"], "horizon_steps: Input should be greater than or equal"),
    (["--policy", "navigator", "--vs", "mpc:max_yaw_accel=-1"], "max_yaw_accel"),
]


@pytest.mark.parametrize(("extra", "fragment"), BAD, ids=[" ".join(b[0]) for b in BAD])
def test_bad_bench_input_exits_2_with_a_message_and_writes_nothing(
    tmp_path, capsys, extra, fragment
):
    out = tmp_path / "out"
    assert main(["bench", "--courses", "flat", *extra, "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert fragment in err, err
    assert "Traceback" not in err
    assert not out.exists()


def test_a_file_that_is_no_model_exits_2(tmp_path, capsys):
    fake = tmp_path / "model.zip"
    fake.write_text("not a model")
    assert main(["bench", "--policy", str(fake), "--out", str(tmp_path / "o")]) == 2
    assert "not a PPO or SAC model" in capsys.readouterr().err


def test_segments_and_episodes_count_energy_on_one_basis():
    """The segments' source energy adds up to the episode's (the composite's basis, fuel and
    battery chemical energy), and their bus energy to the episode's bus energy (one 50 m
    segment: the whole stretch)."""
    from skidsteer_env.bench.protocol import SEGMENT_M, run_task, tasks

    settings = Settings(("navigator",), ("flat",), episodes=1, max_distance=SEGMENT_M, seed=1)
    result = run_task(tasks(settings)[0], settings)
    row, segs = result["row"], result["segments"]
    assert row["outcome"] == "completed" and segs
    source = sum(s["source_energy_kwh"] for s in segs)
    assert source == pytest.approx(row["source_energy_kwh"], rel=1e-6)
    assert source > sum(s["bus_energy_kwh"] for s in segs) > 0.0  # the battery's losses
    assert sum(s["bus_energy_kwh"] for s in segs) == pytest.approx(row["bus_energy_kwh"], rel=1e-6)


def test_every_model_of_a_run_has_a_name_of_its_own_in_the_reports():
    from skidsteer_env.bench.plots import label

    models = ["assets/policies/ppo_pure/model.zip", "runs/v9/final_model.zip",
              "runs/v9/selected_model.zip", "runs/v9/checkpoints/rl_model_100000_steps.zip",
              "runs/v9/checkpoints/rl_model_200000_steps.zip",
              "mpc:tuned,env.slip_limit=0.5"]  # fmt: skip
    names = [label(m) for m in models]
    assert len(set(names)) == len(models)
    assert names[0] == "ppo_pure" and names[-1] == models[-1]  # the shipped tables' names


def test_the_weakness_headline_reads_as_words():
    """Where a policy beats or trails the navigator, with the condition in words and its unit;
    "nowhere" said as such."""
    from skidsteer_env.bench.output import _extremes

    table = pd.DataFrame([
        {"policy": "p", "level": "episode", "condition": "mass_kg", "bin": "[6710, 7190]",
         "gain": 0.084, "ci_low": 0.012, "ci_high": 0.21},
        {"policy": "p", "level": "segment", "condition": "entry_soc", "bin": "SOC > 0.6",
         "gain": -0.09, "ci_low": -0.11, "ci_high": -0.05},
        {"policy": "q", "level": "episode", "condition": "mass_kg", "bin": "[6710, 7190]",
         "gain": 0.01, "ci_low": -0.02, "ci_high": 0.03},
    ])  # fmt: skip
    p, q = _extremes(table).splitlines()
    assert "better than the navigator most in episodes with chassis mass, kg in [6710, 7190]" in p
    assert "worse most in segments with state of charge at the segment's entry: SOC > 0.6" in p
    assert "clearly better than the navigator nowhere; clearly worse nowhere" in q


def _two_policy_episodes(course: str) -> pd.DataFrame:
    """Two policies, three episodes of ``course``: episode 0 both complete, episode 1 only
    ``a`` completes, episode 2 neither (``a`` stops at 140 m, ``b`` at 160 m and 200 m)."""
    rows = []
    for policy, done, reached in (("a", (1, 1, 0), (400, 400, 140)),
                                  ("navigator", (1, 0, 0), (400, 160, 200))):  # fmt: skip
        for k in range(3):
            rows.append({"policy": policy, "course": course, "episode": k, "success": done[k],
                         "outcome": "completed" if done[k] else "stuck",
                         "distance_m": reached[k], "soil_strength": 0.7,
                         "friction_scale": 1.0, "mass_kg": 7000.0, "start_soc": 0.5,
                         "end_soc": 0.45})  # fmt: skip
    return pd.DataFrame(rows)


def test_episodes_no_policy_completes_are_listed_with_the_course_where_they_ended():
    from skidsteer_env.courses import load_course

    course = "procedural:4294967344:0.9:400"
    episodes = _two_policy_episodes(course)
    table = analysis.unsolved(episodes)
    assert list(table.episode) == [2]  # only the episode neither completes
    row = table.iloc[0]
    assert row.median_distance_m == pytest.approx(170.0) and row.outcomes == "2 stuck"
    c = load_course(course)
    xy = c.points_at(np.array([170.0]))
    assert row.soil_there == c.soil_map.soil_names[int(c.soil_map.dominant(xy[:, 0], xy[:, 1])[0])]
    rise = c.elevation_at(np.array([175.0])) - c.elevation_at(np.array([165.0]))
    assert row.grade_there == pytest.approx(float(rise[0]) / 10.0)
    solved = analysis.completion_where_solved(episodes).set_index("policy")
    assert solved.loc["a"].tolist()[:2] == [2, 2] and solved.loc["navigator"].tolist()[:2] == [2, 1]
    assert analysis.unsolved(episodes[episodes.policy == "a"]).empty  # one policy: no claim


def test_completion_leaves_out_only_the_episodes_the_climb_event_shows_infeasible():
    # four episodes of two policies; "a" completes 0 and 1, the navigator 0; nobody 2 and 3:
    # the climb event says NO-GO where they stopped in 2, GO in 3 (a policy failure)
    episodes = pd.concat([_two_policy_episodes("c"), _two_policy_episodes("c").query("episode == 2")
                          .assign(episode=3)])  # fmt: skip
    unsolved = pd.DataFrame({"course": ["c", "c"], "episode": [2, 3], "climb_go": [False, True]})
    table = analysis.completion_where_solved(episodes, unsolved).set_index("policy")
    assert table.loc["a", "solved"] == 2 and table.loc["a", "feasible"] == 3
    assert table.loc["a", "feasible_rate"] == pytest.approx(2 / 3)
    assert table.loc["navigator", "completed"] == 1 and table.loc["navigator", "feasible"] == 3
    # no climb answered (a level stop: None) leaves the episode in
    unsolved["climb_go"] = [None, True]
    assert analysis.completion_where_solved(episodes, unsolved).feasible.tolist() == [4, 4]
    assert "feasible" not in analysis.completion_where_solved(episodes)


@pytest.mark.slow("the climb event three times, 30 s of simulation each")
def test_the_climb_where_policies_stopped_goes_up_a_gentle_grade_and_not_up_a_wall_of_clay():
    from types import SimpleNamespace

    from skidsteer_env.bench.feasibility import climb_where_stopped

    def stop(soil: str, grade: float, strength: float = 1.0, soc: float = 0.6):
        return SimpleNamespace(
            soil_there=soil,
            grade_there=grade,
            mass_kg=7000.0,
            soil_strength=strength,
            friction_scale=1.0,
            median_end_soc=soc,
        )

    gentle = climb_where_stopped(stop("asphalt", 0.05))
    assert gentle["climb_go"] and gentle["climb_speed_m_s"] == pytest.approx(1.0, rel=0.1)
    wall = climb_where_stopped(stop("clay", 0.4, strength=0.7))
    assert wall["climb_go"] is False and wall["climb_limit"] == "traction"
    below_floor = climb_where_stopped(stop("asphalt", 0.05, soc=0.3))  # the genset alone
    assert below_floor["climb_go"]
    assert climb_where_stopped(stop("clay", -0.1))["climb_go"] is None  # downhill: no climb
