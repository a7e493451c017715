"""Discover on field tests made outside the project (:mod:`fieldlab`): a set of trials, each a
hidden effect (or none) with training and holdout maneuvers; one JSON line per trial. Where
discover cannot tell candidates apart, the field run of its separating maneuver (where fieldlab
has one: :data:`FIELD_OF`) is added to the training tests and discover runs again
(``after_separating``): the separating maneuver is checked by running it.

Run from the worktree: ``PYTHONPATH=$PWD:tests python tests/fieldlab_trials.py OUT [JOBS]
[LABELS]`` (LABELS: a comma-separated subset of the trials' labels, run in that order); the
field tests are kept in OUT and made again only when their arguments change. Not a test (it
takes tens of minutes); its figures go in the report.
"""

from __future__ import annotations

import json
import math
import sys
import time
from pathlib import Path

import fieldlab
from fieldlab import make_field_test

from skidsteer_env.io import to_jsonable
from skidsteer_env.measured.discover import discover
from skidsteer_env.measured.spec import load_test

PAYLOAD = {"mass_kg": 1100.0, "x_m": -0.8, "y_m": 0.0, "z_m": 0.5}
# (label, hidden, training maneuvers, holdout maneuvers, terrain)
TRIALS = (
    ("clean asphalt", {}, ("accel_coast", "skid_turn"), ("steady_circle",), "asphalt"),
    ("clean soft soil", {}, ("accel_coast", "skid_turn"), ("steady_circle",), "sandy-loam"),
    ("payload 1100", {"payload": PAYLOAD}, ("accel_coast", "skid_turn"), ("steady_circle",),
     "asphalt"),
    ("drag 8", {"aero_drag": 8.0}, ("accel_coast", "steady_circle"), ("weave",), "asphalt"),
    ("rolling 0.02", {"rolling_resistance": 0.02}, ("accel_coast", "steady_circle"),
     ("skid_turn",), "asphalt"),
    ("clean asphalt 2", {}, ("skid_turn", "weave"), ("accel_coast",), "asphalt"),
    ("friction 40", {"drive_friction": 40.0}, ("accel_coast", "steady_circle"), ("weave",),
     "asphalt"),
    ("rolling 0.03", {"rolling_resistance": 0.03}, ("accel_coast", "skid_turn"),
     ("steady_circle",), "asphalt"),
    ("friction 66", {"drive_friction": 66.0}, ("accel_coast", "skid_turn"),
     ("steady_circle",), "asphalt"),
    ("scrub 0.18", {"lateral_scrub": 0.18}, ("skid_turn", "steady_circle"), ("weave",),
     "asphalt"),
    # one steady circle and no holdout: a load, a spin and a torque dependence look alike, so
    # discover's separating maneuver is what tells them apart (run in the field, added, again)
    ("rolling 0.025 one circle", {"rolling_resistance": 0.025}, ("steady_circle",), (),
     "asphalt"),
)  # fmt: skip


def _coast_down(t: float) -> tuple:
    """Up to 24 rad/s (12 m/s) in 8 s, held to 10 s, then no torque: a coast-down."""
    return ("coast",) if t >= 10.0 else ("side_speed", 24.0 * min(t / 8.0, 1.0),
                                         24.0 * min(t / 8.0, 1.0))  # fmt: skip


def _accel_12(t: float) -> tuple:
    """Up to 24 rad/s (12 m/s) in 8 s, held: an acceleration to speed."""
    w = 24.0 * min(t / 8.0, 1.0)
    return ("side_speed", w, w)


# the field runs of discover's separating maneuvers (scenario, brake level: field maneuver)
fieldlab.MANEUVERS.setdefault("coast_down", (22.0, _coast_down))
fieldlab.MANEUVERS.setdefault("accel_12", (16.0, _accel_12))
FIELD_OF = {("brake", 0.001): "coast_down", ("accel", None): "accel_12",
            ("skid-turn", None): "skid_turn"}  # fmt: skip


def field_of(found) -> str | None:
    """The field maneuver of discover's separating maneuver, or None (not one fieldlab runs)."""
    if found.separating_maneuver is None or found.separating_terrain is not None:
        return None
    return FIELD_OF.get((found.separating_maneuver, found.separating_params.get("brake")))


def shrink(gap: dict | None, floor: float | None) -> float | None:
    """Share of the holdout gap's excess over the noise floor the named effect removed."""
    if gap is None or floor is None or gap["before"] <= floor:
        return None
    before = gap["before"] ** 2 - floor**2
    after = max(gap["after"] ** 2 - floor**2, 0.0)
    return 1.0 - math.sqrt(after / before)


def field_test(folder: Path, maneuver: str, hidden: dict, seed: int, terrain: str):
    """The field test of ``maneuver``, made once: a folder that holds one made with the same
    arguments (its ``made.json``) is read again (a field test is deterministic in its seed)."""
    made = {"maneuver": maneuver, "hidden": hidden, "seed": seed, "terrain": terrain}
    stamp = folder / "made.json"
    if not (stamp.exists() and json.loads(stamp.read_text()) == made):
        make_field_test(folder, maneuver, hidden, seed, terrain=terrain)
        stamp.write_text(json.dumps(made))
    return load_test(folder)


def run(out: Path, jobs: int, only: list[str] | None = None) -> None:
    """The trials (those labelled ``only``, in its order) into ``out``/trials.jsonl."""
    out.mkdir(parents=True, exist_ok=True)
    index = {t[0]: k for k, t in enumerate(TRIALS)}
    for label in only or [t[0] for t in TRIALS]:
        k = index[label]
        _, hidden, train_m, hold_m, terrain = TRIALS[k]
        seed = 100 + 10 * k
        train = [field_test(out / f"{k}-train-{m}", m, hidden, seed + i, terrain)
                 for i, m in enumerate(train_m)]  # fmt: skip
        hold = [field_test(out / f"{k}-hold-{m}", m, hidden, seed + 5 + i, terrain)
                for i, m in enumerate(hold_m)]  # fmt: skip
        started = time.perf_counter()
        found = discover(train, hold, jobs=jobs)
        row = {
            "trial": label, "hidden": hidden, "train": train_m, "holdout": hold_m,
            "terrain": terrain, "verdict": found.verdict, "named": found.named_effect,
            "parameters": found.parameters, "confusion_set": found.confusion_set,
            "rejected": found.rejected, "separating": found.separating_maneuver,
            "separating_terrain": found.separating_terrain,
            "separating_params": found.separating_params,
            "separating_difference": dict(sorted(found.separating_difference.items(),
                                                 key=lambda kv: -kv[1])[:5]),
            "gap": found.gap, "noise_floor": found.noise_floor,
            "holdout_shrink": shrink(found.gap.get("holdout"), found.noise_floor.get("holdout")),
            "candidates": [{k: c[k] for k in ("effect", "score", "holdout_gain", "status",
                                              "reason", "parameters")}
                           for c in found.candidates if c["refined"]],
            "runtime_s": time.perf_counter() - started, "evaluations": found.evaluations,
        }  # fmt: skip
        field = field_of(found) if found.verdict == "confused" else None
        if field is not None:  # run the separating maneuver in the field, add it, discover again
            extra = field_test(out / f"{k}-separate-{field}", field, hidden, seed + 9, terrain)
            again = discover([*train, extra], hold, jobs=jobs, separate=False)
            row["after_separating"] = {"maneuver": field, "verdict": again.verdict,
                                       "named": again.named_effect,
                                       "confusion_set": again.confusion_set,
                                       "rejected": again.rejected}  # fmt: skip
        with (out / "trials.jsonl").open("a") as f:
            f.write(json.dumps(to_jsonable(row)) + "\n")
        print(label, found.summary(), row["holdout_shrink"], f"{row['runtime_s']:.0f} s",
              row.get("after_separating"), flush=True)  # fmt: skip


if __name__ == "__main__":
    run(Path(sys.argv[1]), int(sys.argv[2]) if len(sys.argv) > 2 else 2,
        sys.argv[3].split(",") if len(sys.argv) > 3 else None)  # fmt: skip
