"""Tuning the classical baselines with one budget, on procedural training courses only.

Each baseline (Stanley, the MPC, the navigator with traction control) gets the same number of
evaluations: its default settings plus ``samples`` points of a scrambled Sobol sequence
(``scipy.stats.qmc.Sobol``, seeded) over its box of settings (:data:`SPACES`, log-spaced where
marked), each point one policy name ``stanley:KEY=VALUE,...``. All of them, and the default
navigator as the reference, drive the same procedural TRAINING courses (seeds below
``courses.procedural.TRAINING_SEED_END``, difficulty spread evenly over 0.1-0.9; never a named
benchmark course nor a held-out seed), through the benchmark itself (``skidsteer_env.bench``:
its protocol, paired seeds and composite score). The study engine (``skidsteer sweep``) sweeps
vehicle and run settings of navigator course runs and reports run metrics, not policies
scored by the composite against the navigator, so the bench API is the engine here.

A setting's score is its mean paired composite difference from the default navigator over the
courses (the bench's ``comparison``, "overall"); each baseline's best is then benched again on
the same courses with fresh seeds (``confirm_seed``) and more episodes (with the default
navigator), so its reported score and 95 % interval are not the maximum of its own noisy tuning
scores; it is kept only if it also beats the baseline's defaults there (paired, on the same
fresh seeds), else the defaults are. ``--write`` saves the
winners as ``assets/baselines/{stanley,mpc,navigator-tc}.yaml`` (``NAME:tuned``).

    nice python -m skidsteer_env.bench.tuning --out runs/tuning --jobs 2 [--write]

The episodes are kept in ``OUT/tune`` and ``OUT/confirm`` (the bench's store): a rerun resumes,
and a larger ``--samples`` (a power of 2) adds points to the same Sobol sequence. The shipped
files come from the defaults (8 courses of 400 m, 16 points, 528 episodes): about 25 min with
``--jobs 2`` on the 2-core machine.
"""

from __future__ import annotations

import argparse
import json
import math
import time
from pathlib import Path
from typing import Any

import numpy as np

from skidsteer_env.bench import REFERENCE, Settings, bench
from skidsteer_env.courses.procedural import TRAINING_SEED_END, procedural_id

# baseline -> (policy name, {setting: (low, high, log-spaced)})
SPACES: dict[str, tuple[str, dict[str, tuple[float, float, bool]]]] = {
    "stanley": ("stanley", {
        "stanley_gain": (0.3, 5.0, True),
        "stanley_softening": (0.3, 5.0, True),
        "control_point": (1.0, 8.0, False),
        "yaw_damping": (0.0, 0.5, False),
        "max_steer": (0.5, 1.3, False),
    }),
    "mpc": ("mpc", {
        "weight_lateral": (0.1, 10.0, True),
        "weight_heading": (0.1, 10.0, True),
        "weight_rate_change": (0.1, 20.0, True),
        "slip_scale": (0.0, 3.0, False),
        "max_yaw_accel": (0.5, 4.0, False),
        "yaw_time_constant": (0.1, 0.5, True),
    }),
    "navigator-tc": ("navigator", {
        "slip_limit": (0.15, 0.7, False),
        "slip_gain": (0.05, 1.0, True),
        "slip_speed_floor": (0.3, 4.0, False),
        "lookahead_time": (0.4, 1.2, False),
        "lookahead_min": (2.5, 8.0, False),
    }),
}  # fmt: skip
# the defaults each baseline's budget starts from (the navigator-tc's: traction control on)
DEFAULTS = {"stanley": {}, "mpc": {}, "navigator-tc": {"slip_limit": 0.5}}
DIFFICULTY = (0.1, 0.9)


def training_courses(count: int, seed: int, length_m: float) -> list[str]:
    """``count`` procedural training course ids, difficulty evenly over 0.1-0.9, seeds drawn
    below TRAINING_SEED_END."""
    seeds = np.random.default_rng([seed, 31]).integers(0, TRAINING_SEED_END, count)
    levels = np.linspace(*DIFFICULTY, count)
    return [
        procedural_id(int(s), round(float(d), 3), length_m)
        for s, d in zip(seeds, levels, strict=True)
    ]


def candidates(baseline: str, samples: int, seed: int) -> list[dict[str, float]]:
    """The baseline's settings to evaluate: its defaults, then ``samples`` Sobol points."""
    from scipy.stats import qmc

    _, space = SPACES[baseline]
    unit = qmc.Sobol(len(space), scramble=True, seed=seed).random(samples)
    out = [dict(DEFAULTS[baseline])]
    for row in unit:
        point = dict(DEFAULTS[baseline])
        for u, (key, (lo, hi, log)) in zip(row, space.items(), strict=True):
            value = math.exp(math.log(lo) + u * math.log(hi / lo)) if log else lo + u * (hi - lo)
            point[key] = float(f"{value:.4g}")
        out.append(point)
    return out


def policy_name(baseline: str, settings: dict[str, float]) -> str:
    """``NAME:KEY=VALUE,...`` (the bare name for no settings)."""
    name = SPACES[baseline][0]
    items = ",".join(f"{k}={v:g}" for k, v in settings.items())
    return f"{name}:{items}" if items else name


def _overall(result, versus: str = REFERENCE) -> dict[str, dict[str, float]]:
    """Per policy: the overall paired composite difference from ``versus`` and its interval."""
    table = result.comparison
    rows = table[(table.course == "overall") & (table.versus == versus)]
    return {r.policy: {"delta": r.delta, "ci_low": r.delta_ci_low, "ci_high": r.delta_ci_high,
                       "p_improvement": r.p_improvement} for r in rows.itertuples()}  # fmt: skip


def tune(out: Path, samples: int, n_courses: int, length_m: float, episodes: int,
         confirm_episodes: int, seed: int, confirm_seed: int,
         jobs: int) -> dict[str, Any]:  # fmt: skip
    """Run the tuning and the confirmation; the record of both (also ``OUT/tuning.json``).
    Each baseline's best tuning point is confirmed beside its defaults on fresh seeds and kept
    only if it beats them there (the paired mean), else the defaults are: the largest of many
    noisy tuning scores is biased up."""
    courses = training_courses(n_courses, seed, length_m)
    trials = {b: candidates(b, samples, seed + i) for i, b in enumerate(SPACES)}
    names = {b: [policy_name(b, p) for p in points] for b, points in trials.items()}
    start = time.time()
    policies = tuple(dict.fromkeys([n for b in names.values() for n in b] + [REFERENCE]))
    result = bench(Settings(policies, tuple(courses), episodes, None, seed), jobs, True,
                   out_dir=out / "tune")  # fmt: skip
    scores = _overall(result)
    tuning_s = time.time() - start
    best = {b: max(range(len(ns)), key=lambda i, ns=ns: _score(scores, ns[i]))
            for b, ns in names.items()}  # fmt: skip
    start = time.time()
    confirm = tuple(dict.fromkeys(
        [n for b in names for n in (names[b][best[b]], names[b][0])] + [REFERENCE]
    ))  # fmt: skip
    check = bench(Settings(confirm, tuple(courses), confirm_episodes, None, confirm_seed), jobs,
                  True, out_dir=out / "confirm")  # fmt: skip
    confirmed = _overall(check)
    record = {
        "courses": courses, "samples": samples, "evaluations_each": samples + 1,
        "episodes": episodes, "seed": seed, "confirm_seed": confirm_seed,
        "confirm_episodes": confirm_episodes, "tuning_wall_s": tuning_s,
        "confirm_wall_s": time.time() - start, "jobs": jobs,
        "trials": {b: [{"policy": n, "settings": p, "score": _score(scores, n)}
                       for n, p in zip(names[b], trials[b], strict=True)] for b in names},
        "chosen": {},
    }  # fmt: skip
    for b, ns in names.items():
        tuned, default = ns[best[b]], ns[0]
        name, gain = kept(check, tuned, default)
        keep = ns.index(name)
        record["chosen"][b] = {
            "policy": name, "settings": trials[b][keep], "kept": "tuned" if keep else "default",
            "tuning_score": _score(scores, ns[keep]), "confirmed": confirmed.get(ns[keep]),
            "best_tuned": tuned, "best_tuned_score": _score(scores, tuned),
            "best_tuned_confirmed": confirmed.get(tuned), "best_over_default": gain,
            "default": default, "default_score": _score(scores, default),
            "default_confirmed": confirmed.get(default),
        }  # fmt: skip
    (out / "tuning.json").write_text(json.dumps(record, indent=1, default=float))
    return record


def kept(check, tuned: str, default: str) -> tuple[str, dict[str, float] | None]:
    """The setting to ship from the confirmation benchmark ``check``: the ``tuned`` policy if
    its paired mean composite difference from the ``default`` one is above zero, else the
    default; and that difference with its interval (None when the two are one policy)."""
    if tuned == default:
        return default, None
    gain = _overall(check, default).get(tuned)
    return (tuned if gain is not None and gain["delta"] > 0 else default), gain


def _score(scores: dict[str, dict[str, float]], name: str) -> float:
    value = scores.get(name, {}).get("delta", math.nan)
    return float(value) if math.isfinite(value) else -math.inf


def write_assets(record: dict[str, Any], folder: Path) -> list[Path]:
    """The tuned files (``NAME:tuned``), each with a header saying how it was tuned."""
    import yaml

    folder.mkdir(parents=True, exist_ok=True)
    written = []
    for b, c in record["chosen"].items():
        conf = c["confirmed"] or {}
        header = [
            f"# {b}: tuned settings (agents.policies: `{SPACES[b][0]}:tuned`).",
            "# Tuned by skidsteer_env.bench.tuning, the same budget for every baseline: the",
            f"# defaults plus {record['samples']} scrambled-Sobol points"
            f" ({record['evaluations_each']} evaluations), each {record['episodes']} episode(s)",
            "# on each of these procedural TRAINING courses (seeds below 2**31-1; no benchmark",
            "# or held-out course):",
            *(f"#   {course}" for course in record["courses"]),
            "# score: mean paired composite difference from the default navigator (the bench's).",
            f"# tuning score {c['tuning_score']:+.3f}; confirmed on the same courses with fresh",
            f"# seeds (bench seed {record['confirm_seed']}, {record['confirm_episodes']} episodes"
            f" each): {conf.get('delta', math.nan):+.3f} [{conf.get('ci_low', math.nan):+.3f},"
            f" {conf.get('ci_high', math.nan):+.3f}] (95 % stratified bootstrap).",
            *_kept_lines(c),
        ]
        body = {"policy": SPACES[b][0], "settings": c["settings"]}
        path = folder / f"{b}.yaml"
        path.write_text("\n".join(header) + "\n" + yaml.safe_dump(body, sort_keys=False))
        written.append(path)
    return written


def _kept_lines(chosen: dict[str, Any]) -> list[str]:
    """The header's lines on the best tuning point against the defaults (when it is not them)."""
    gain = chosen.get("best_over_default")
    if not gain:
        return []
    verdict = "kept" if chosen.get("kept") == "tuned" else "not kept: the defaults are"
    return [
        f"# best tuning point {chosen['best_tuned']} (tuning {chosen['best_tuned_score']:+.3f}),",
        f"# confirmed against the defaults: {gain['delta']:+.3f} [{gain['ci_low']:+.3f},"
        f" {gain['ci_high']:+.3f}]: {verdict}.",
    ]


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", type=Path, default=Path("runs/tuning"))
    ap.add_argument("--samples", type=int, default=16, help="Sobol points per baseline")
    ap.add_argument("--courses", type=int, default=8, help="procedural training courses")
    ap.add_argument("--length", type=float, default=400.0, help="m of each course")
    ap.add_argument("--episodes", type=int, default=1, help="seeds per course when tuning")
    ap.add_argument("--confirm-episodes", type=int, default=2)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--confirm-seed", type=int, default=1)
    ap.add_argument("--jobs", type=int, default=1)
    ap.add_argument("--write", action="store_true", help="write assets/baselines/*.yaml")
    args = ap.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)
    record = tune(args.out, args.samples, args.courses, args.length, args.episodes,
                  args.confirm_episodes, args.seed, args.confirm_seed, args.jobs)  # fmt: skip
    for b, c in record["chosen"].items():
        print(b, c["kept"], c["policy"], f"tuning {c['tuning_score']:+.3f}", "confirmed",
              c["confirmed"], "best", c["best_tuned"], "over its default",
              c["best_over_default"])  # fmt: skip
    if args.write:
        from skidsteer_env.io import asset_path

        for path in write_assets(record, asset_path("baselines")):
            print("wrote", path)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
