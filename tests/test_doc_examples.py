"""The worked examples in the docs are the output of their commands, run here (slow tier), so
their numbers cannot go stale: each example's output block in the docs (after a marker
``<!-- example output: NAME -->``) must be what the commands print today, lines that carry a
wall time left out, figures to :data:`PRINTED_REL` (another machine rounds its last bits
differently). ``UPDATE_DOC_EXAMPLES=1 pytest tests/test_doc_examples.py -m slow`` writes
today's output into the docs instead."""

from __future__ import annotations

import functools
import os
import re
from collections.abc import Callable
from pathlib import Path

import pytest
import yaml

from skidsteer_env.bench.output import UNSOLVED_HEADER, unsolved_cells
from skidsteer_env.cli import main
from skidsteer_env.courses import COURSE_IDS
from skidsteer_env.courses.suites import load_suite

ROOT = Path(__file__).parents[1]
TIMED = re.compile(r"\b\d+(\.\d+)? s\b|\bruntime\b")  # a line that reports wall time
NUMBER = re.compile(r"[-+]?\d+(?:\.\d+)?(?:e[-+]?\d+)?")
# Another CPU (its SIMD and BLAS paths) rounds the last bits differently, and a closed loop or a
# fit amplifies that: a printed figure may move in its last digit between machines. The words,
# and every figure to this relative tolerance (or 1e-3 absolute about zero), must hold.
PRINTED_REL = 0.02


def _discover_payload(folder: Path, capsys) -> str:
    """docs/MEASURED.md: a field test with 1.5 t the model is not told of, discovered."""
    field = folder / "field"
    assert main(["scenario", "accel", "--terrain", "sandy-loam", "--param", "speed=8",
                 "--param", "throttle=0.4", "--set", "effects.payload.mass_kg=1500",
                 "--out", str(field)]) == 0  # fmt: skip
    spec = field / "test.yaml"
    data = yaml.safe_load(spec.read_text())
    data["overrides"] = {}
    spec.write_text(yaml.safe_dump(data))
    capsys.readouterr()
    assert main(["discover", "--measured", str(field), "--out", str(folder / "found")]) == 0
    return capsys.readouterr().out.replace(str(folder) + "/", "runs/")


EXAMPLES: dict[str, tuple[str, Callable[[Path, object], str]]] = {
    "discover-payload": ("docs/MEASURED.md", _discover_payload),
}


def _untimed(text: str) -> list[str]:
    return [line.rstrip() for line in text.strip().splitlines() if not TIMED.search(line)]


def _block(doc: str, name: str) -> tuple[int, int]:
    """Start and end offsets of the fenced block after the example's marker in ``doc``."""
    marker = f"<!-- example output: {name} -->"
    at = doc.index(marker)
    start = doc.index("```text\n", at) + len("```text\n")
    return start, doc.index("```", start)


@pytest.mark.slow("runs each worked example's commands (a discover over the whole library)")
@pytest.mark.parametrize("name", sorted(EXAMPLES))
def test_a_worked_example_shows_what_its_commands_print(name, tmp_path, capsys):
    path, run = EXAMPLES[name]
    doc_path = ROOT / path
    doc = doc_path.read_text()
    start, end = _block(doc, name)
    printed = run(tmp_path, capsys)
    if os.environ.get("UPDATE_DOC_EXAMPLES"):
        doc_path.write_text(doc[:start] + "\n".join(_untimed(printed)) + "\n" + doc[end:])
        return
    shown, today = _untimed(doc[start:end]), _untimed(printed)
    assert len(shown) == len(today), f"{path}: {name} prints {len(today)} lines, not {len(shown)}"
    for a, b in zip(shown, today, strict=True):
        assert _same_line(a, b), f"{path}: {name}: {a!r} in the docs, {b!r} today"


def _same_line(shown: str, today: str) -> bool:
    """The same words, and the same figures to :data:`PRINTED_REL`."""
    if NUMBER.sub("#", shown) != NUMBER.sub("#", today):
        return False
    pairs = zip(NUMBER.findall(shown), NUMBER.findall(today), strict=True)
    return all(float(b) == pytest.approx(float(a), rel=PRINTED_REL, abs=1e-3) for a, b in pairs)


def test_a_printed_line_matches_to_its_last_digit_but_not_beyond():
    assert _same_line("gap train: 2.23 -> 0.000 (-100%)", "gap train: 2.25 -> 0.000 (-100%)")
    assert not _same_line("gap train: 2.23 -> 0.000", "gap train: 2.53 -> 0.000")
    assert not _same_line("named: payload: mass 1500 kg", "named: torsion: mass 1500 kg")


def test_the_timed_lines_are_left_out_and_the_rest_kept():
    text = "named: payload 1481 kg\n83 model evaluations, 86 s; report in runs/found/\ngap 2.7"
    assert _untimed(text) == ["named: payload 1481 kg", "gap 2.7"]


# --------------------------------------------------------------------------------------------
# result tables: the rows of a markdown table after ``<!-- table: NAME -->`` are what their
# command gives today. A table whose every row takes minutes (whole courses) is checked on the
# rows of its cheapest entries; UPDATE_DOC_EXAMPLES=1 rewrites every row.

COURSE_COLUMNS = (
    "course", "completed", "time s", "distance m", "mean speed m/s", "cross-track RMS / max m",
    "heading RMS deg", "source energy kWh", "fuel l", "SOC end", "max roll / pitch deg",
    "peak bus kW",
)  # fmt: skip


def _course_row(course_id: str) -> str:
    """One row of docs/VALIDATION.md's whole-course table: the navigator on the whole course at
    its default speed profile (what ``skidsteer run --course ID`` prints in summary.json)."""
    from skidsteer_env.scenarios import ScenarioOptions
    from skidsteer_env.scenarios.course_run import run_course

    s = run_course(course_id, ScenarioOptions()).summary
    cells = (
        course_id, "yes" if s["completed"] else f"no ({s['reason']})", f"{s['time_s']:.0f}",
        f"{s['distance_m']:.0f}", f"{s['mean_speed_m_s']:.2f}",
        f"{s['cross_track_rms_m']:.3f} / {s['cross_track_max_m']:.2f}",
        f"{s['heading_error_rms_deg']:.2f}", f"{s['source_energy_kwh']:.1f}", f"{s['fuel_l']:.2f}",
        f"{s['soc_end']:.2f}", f"{s['max_roll_deg']:.1f} / {s['max_pitch_deg']:.1f}",
        f"{s['peak_bus_power_kw']:.0f}",
    )  # fmt: skip
    return "| " + " | ".join(cells) + " |"


def _table_rows(doc: str, name: str) -> tuple[int, int, dict[str, str]]:
    """Start and end offsets of the body rows of the table after ``<!-- table: NAME -->``, and
    the rows by their first cell."""
    at = doc.index(f"<!-- table: {name} -->")
    header_end = doc.index("|---", at)
    start = doc.index("\n", header_end) + 1
    end = start
    while doc.startswith("|", end):
        end = doc.index("\n", end) + 1
    rows = {line.split("|")[1].strip(): line for line in doc[start:end].splitlines()}
    return start, end, rows


CASES = ROOT / "docs" / "bench-cases"  # every candidate on the held-out procedural cases
SUITE = ROOT / "docs" / "bench-suite"  # the whole held-out suite: named courses and cases
MPC_TC = "mpc:tuned,env.slip_limit=0.5"  # the MPC behind the pure policy's traction control
CASE_POLICIES = ("ppo_pure_filtered", "ppo_pure_filtered_mixed", "ppo_pure_filtered_mpc",
                 "ppo_pure_filtered_mpc_wide", "ppo_pure_filtered_mpc_wide_tc",
                 "ppo_pure_filtered_mpc_wide_tc_distilled", "ppo_pure",
                 "ppo_residual", "ppo_residual_filtered", "ppo_pure_mixed", "ppo_pure_noise",
                 "ppo_pure_mpc", "mpc:tuned", MPC_TC, "stanley:tuned",
                 "navigator:tuned")  # fmt: skip
SUITE_POLICIES = ("ppo_pure_filtered", "ppo_pure_filtered_mixed", "ppo_pure_filtered_mpc",
                  "ppo_pure_filtered_mpc_wide", "ppo_pure_filtered_mpc_wide_tc",
                  "ppo_pure_filtered_mpc_wide_tc_distilled", "ppo_residual_filtered",
                  "mpc:tuned", MPC_TC, "stanley:tuned",
                  "navigator:tuned")  # fmt: skip
BASELINES = ("navigator", "navigator:tuned", "stanley:tuned", "mpc:tuned", MPC_TC)
CASE_COLUMNS = ("policy", "success", "IQM", "mean", "optimality gap",
                "paired difference from `mpc:tuned`", "cross-track RMS m")  # fmt: skip
CONDITION_COLUMNS = ("policy", "nominal", "heavy", "slippery", "noisy")
PARTS = (*load_suite("heldout").courses, "procedural", "overall")
NAMED_COLUMNS = ("policy", *PARTS)
PURE = "ppo_pure_filtered_mpc_wide_tc_distilled"  # the best pure policy, against each baseline
VERSUS_COLUMNS = (f"{PURE} minus", *PARTS)


def _ci(value: float, low: float, high: float) -> str:
    return f"{value:+.3f} [{low:+.3f}, {high:+.3f}]"


def _report_frame(folder: Path, name: str):
    """A csv of a stored report, its policies (and ``versus``) by their short names."""
    import pandas as pd

    from skidsteer_env.bench.plots import label

    frame = pd.read_csv(folder / name)
    if "versus" in frame:
        frame = frame.assign(versus=frame["versus"].map(label))
    return frame.assign(policy=frame["policy"].map(label))


def _case_row(policy: str) -> str:
    """docs/RL.md's held-out table: a policy's success rate, the composite's rliable estimates
    over the 60 cases, its paired difference from the MPC and its cross-track RMS."""
    agg = _report_frame(CASES, "aggregates.csv").query("policy == @policy and course == 'overall'")
    est = {r.estimator: _ci(r.value, r.ci_low, r.ci_high) for r in agg.itertuples()}
    cmp = _report_frame(CASES, "comparison.csv").query(
        "policy == @policy and versus == 'mpc:tuned' and course == 'overall'"
    )
    paired = "-" if cmp.empty else _ci(*cmp[["delta", "delta_ci_low", "delta_ci_high"]].iloc[0])
    rows = _report_frame(CASES, "bench.csv").query("policy == @policy")
    done = rows[rows["success"] == 1.0]
    cells = (policy, f"{rows['success'].mean():.2f}", est["iqm"], est["mean"],
             est["optimality_gap"].replace("+", ""), paired,
             f"{done['cross_track_rms_m'].mean():.3f}")  # fmt: skip
    return "| " + " | ".join(cells) + " |"


def _condition_row(policy: str) -> str:
    """docs/RL.md's table by condition set: the composite less the navigator's, paired."""
    frame = _report_frame(CASES, "conditions.csv").query("policy == @policy")
    frame = frame.set_index("conditions")
    cells = [_ci(*frame.loc[c, ["delta", "delta_ci_low", "delta_ci_high"]])
             for c in CONDITION_COLUMNS[1:]]  # fmt: skip
    return "| " + " | ".join([policy, *cells]) + " |"


def _paired_cells(policy: str, versus: str) -> list[str]:
    """The whole suite's paired composite difference ``policy - versus`` per course, on the
    procedural cases pooled and overall; bold where the interval lies above zero."""
    frame = _report_frame(SUITE, "comparison.csv").query("policy == @policy and versus == @versus")
    frame = frame.set_index("course")
    cells = []
    for part in PARTS:
        delta, low, high = frame.loc[part, ["delta", "delta_ci_low", "delta_ci_high"]]
        cell = _ci(delta, low, high)
        cells.append(f"**{cell}**" if low > 0 else cell)
    return cells


def _named_row(policy: str) -> str:
    """docs/RL.md's whole-suite table: the composite less the navigator's, paired."""
    return "| " + " | ".join([policy, *_paired_cells(policy, "navigator")]) + " |"


def _versus_row(baseline: str) -> str:
    """docs/RL.md: the best pure policy's composite less each classical baseline's, paired."""
    return "| " + " | ".join([baseline, *_paired_cells(PURE, baseline)]) + " |"


UNSOLVED_COLUMNS = ("episode", *UNSOLVED_HEADER)
COMPLETION_COLUMNS = ("policy", "completed", "of the episodes some policy completes",
                      "of the episodes not shown infeasible")  # fmt: skip


def _episode_key(course: str, episode: int) -> str:
    return f"{course} #{episode}"


def _unsolved_keys() -> tuple[str, ...]:
    """The whole suite's episodes no policy completes (the cheap part: no course loaded)."""
    from skidsteer_env.bench.analysis import solved_by_any

    frame = _report_frame(SUITE, "bench.csv")
    failed = frame[~solved_by_any(frame)].drop_duplicates(["course", "episode"])
    return tuple(_episode_key(c, k) for c, k in zip(failed.course, failed.episode, strict=True))


@functools.lru_cache(maxsize=1)
def _suite_unsolved():
    """The whole suite's unsolved table with the climb event where they stopped (a minute)."""
    from skidsteer_env.bench import analysis
    from skidsteer_env.bench.feasibility import with_climbs

    return with_climbs(analysis.unsolved(_report_frame(SUITE, "bench.csv")))


def _unsolved_row(key: str) -> str:
    """docs/RL.md: an episode no policy of the whole suite completes, where they ended and
    whether the gradeability event climbs it there (the cells of the report's own table)."""
    table = _suite_unsolved()
    r = next(r for r in table.itertuples() if _episode_key(r.course, r.episode) == key)
    return "| " + " | ".join([key, *unsolved_cells(r)]) + " |"


def _completion_row(policy: str) -> str:
    """docs/RL.md: a policy's completed episodes of those some policy of the suite completes
    and of those the gradeability event does not show infeasible."""
    from skidsteer_env.bench import analysis

    table = analysis.completion_where_solved(_report_frame(SUITE, "bench.csv"), _suite_unsolved())
    r = table.set_index("policy").loc[policy]
    return (f"| {policy} | {int(r.completed)} | {int(r.solved)} ({100 * r.rate:.1f} %) | "
            f"{int(r.feasible)} ({100 * r.feasible_rate:.1f} %) |")  # fmt: skip


TableSpec = tuple[str, tuple[str, ...], tuple[str, ...], tuple[str, ...], Callable[[str], str]]
TABLES: dict[str, TableSpec] = {
    # name: (doc, columns, every row, the rows checked in the slow tier, the row maker)
    "whole-courses": (
        "docs/VALIDATION.md",
        COURSE_COLUMNS,
        COURSE_IDS,
        ("flat", "munson"),
        _course_row,
    ),
    # read from the stored reports (whose episodes the stale check below drives again)
    "suite-heldout": ("docs/RL.md", CASE_COLUMNS, CASE_POLICIES, CASE_POLICIES, _case_row),
    "suite-conditions": (
        "docs/RL.md",
        CONDITION_COLUMNS,
        CASE_POLICIES,
        CASE_POLICIES,
        _condition_row,
    ),
    "suite-whole": ("docs/RL.md", NAMED_COLUMNS, SUITE_POLICIES, SUITE_POLICIES, _named_row),
    "suite-pure-versus": ("docs/RL.md", VERSUS_COLUMNS, BASELINES, BASELINES, _versus_row),
    "suite-unsolved": (
        "docs/RL.md",
        UNSOLVED_COLUMNS,
        _unsolved_keys(),
        _unsolved_keys(),
        _unsolved_row,
    ),
    "suite-completion": (
        "docs/RL.md",
        COMPLETION_COLUMNS,
        (*SUITE_POLICIES, "navigator"),
        (*SUITE_POLICIES, "navigator"),
        _completion_row,
    ),
}


@pytest.mark.slow("drives whole courses (flat 1 km and munson 1.6 km, about a minute)")
@pytest.mark.parametrize("name", sorted(TABLES))
def test_a_result_table_holds_what_its_command_gives_today(name):
    path, columns, every, checked, row = TABLES[name]
    doc_path = ROOT / path
    doc = doc_path.read_text()
    assert "| " + " | ".join(columns) + " |" in doc, f"{path}: {name}'s header is not {columns}"
    start, end, rows = _table_rows(doc, name)
    if os.environ.get("UPDATE_DOC_EXAMPLES"):
        body = "".join(row(key) + "\n" for key in every)
        doc_path.write_text(doc[:start] + body + doc[end:])
        return
    assert list(rows) == list(every), f"{path}: the table's rows are not {every}"
    for key in checked:
        assert rows[key] == row(key), f"{path}: the row of {key} is stale"


def test_a_table_is_read_up_to_its_last_row():
    doc = "x\n<!-- table: t -->\n| a | b |\n|---|---|\n| one | 1 |\n| two | 2 |\n\nafter |\n"
    start, end, rows = _table_rows(doc, "t")
    assert list(rows) == ["one", "two"] and doc[end:] == "\nafter |\n"


# stored benchmark reports: a report in docs keeps every episode's row (bench.csv); the cheapest
# completed episode of each kind of policy in it (the reference navigator, another tracker, a
# saved model) is driven again here and must give the stored numbers, so a model change that
# moves the benchmark cannot leave the report behind unnoticed. Each report's settings: a suite
# by name, or None for the default protocol on the whole named courses, 10 seeds. On the machine
# that made a report the numbers repeat to the last bit; on another CPU the last bits of its
# arithmetic differ and the closed loop amplifies them (a peak such as the largest roll moves most:
# 0.9 % for a Stanley episode, 1e-4 of a tracking RMS for the MPC), so each figure must repeat to
# PRINTED_REL; a change of the model moves an episode by more.
REPORTS: dict[str, str | None] = {
    "docs/bench-suite": "heldout", "docs/bench-cases": "heldout", "docs/bench-pure": None,
}  # fmt: skip
STORED = ("time_s", "cross_track_rms_m", "source_energy_kwh_per_km", "max_roll_deg")


def _kind(policy: str) -> str:
    from agents.policies import is_tracker

    return "reference" if policy == "navigator" else "tracker" if is_tracker(policy) else "model"


def _report_settings(suite: str | None, policy: str):
    from skidsteer_env.bench.protocol import Settings
    from skidsteer_env.bench.suite import load_suite, suite_settings

    if suite is None:
        return Settings((policy,), tuple(COURSE_IDS), 10)
    return suite_settings(load_suite(suite), (policy,))


@pytest.mark.slow("drives the cheapest stored episode of each kind of policy (a minute)")
@pytest.mark.parametrize("folder", sorted(REPORTS))
def test_a_stored_benchmark_report_is_what_the_code_drives_today(folder):
    import pandas as pd

    from skidsteer_env.bench.protocol import Task, run_task

    rows = pd.read_csv(ROOT / folder / "bench.csv")
    rows = rows[rows["success"] == 1.0].assign(kind=rows["policy"].map(_kind))
    rows = rows.assign(part=rows["course"].str.startswith("procedural:"))
    cheapest = rows.sort_values("driven_time_s").groupby(["kind", "part"]).head(1)
    assert {"reference", "model"} <= set(cheapest["kind"]), f"{folder}: too few kinds"
    for row in cheapest.itertuples():
        policy = str(ROOT / row.policy) if row.kind == "model" else row.policy
        task = Task(policy, row.course, int(row.episode), int(row.seed))
        today = run_task(task, _report_settings(REPORTS[folder], policy))["row"]
        assert today["outcome"] == "completed", f"{folder}: {row.policy} on {row.course}: {today}"
        for column in STORED:
            stored = getattr(row, column)
            assert today[column] == pytest.approx(stored, rel=PRINTED_REL), (
                f"{folder}: {row.policy} on {row.course} episode {row.episode}: {column} "
                f"{today[column]} today, {stored} stored: run the benchmark again"
            )
