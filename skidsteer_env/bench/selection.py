"""Checkpoint selection on the benchmark's own score, not on the training reward.

Each candidate model of a training run (its checkpoints ``checkpoints/rl_model_<N>_steps.zip``,
``best_model.zip``, ``final_model.zip``) drives a suite's procedural cases (``validation`` by
default: a seed range of its own, never drawn in training nor in the held-out suite,
:mod:`skidsteer_env.courses.procedural`) under the benchmark protocol (:mod:`skidsteer_env.bench`),
paired with the navigator on the same episodes. A model's score is the interquartile mean of its
composite (rliable's IQM, Agarwal et al. 2021, with the 95 % stratified bootstrap interval):
the figure the benchmark reports. The selected model is the one of highest IQM.

Why not the reward: the mean validation reward ranks policies otherwise than the composite does
(three fine-tunes, docs/RL.md, rose on the reward while their held-out composite fell), and the
reward of an episode that fails early is a small negative number beside the long sums of the
others. The composite weighs time, cross-track and energy against the navigator's and scores a
failure at its floor.

Writes in the run folder: ``selection.csv`` (one row per candidate, named from the run folder:
steps, IQM and its interval, mean composite, success rate), ``selected_model.zip`` with its
normalisation statistics (``selected_model_vecnormalize.pkl``), and ``selection/episodes`` (the
benchmark's store: the navigator's reference is driven once, a candidate once).
"""

from __future__ import annotations

import hashlib
import re
import shutil
from pathlib import Path

import pandas as pd

from agents.policies import normalisation_stats
from skidsteer_env.errors import ConfigError
from skidsteer_env.io import atomic_path

SELECTED = "selected_model.zip"
TABLE = "selection.csv"
STORE = "selection"
_STEPS = re.compile(r"rl_model_(\d+)_steps\.zip$")
COLUMNS = ("model", "steps", "iqm", "iqm_low", "iqm_high", "mean", "success", "episodes")


def candidates(run: str | Path) -> list[Path]:
    """The run's saved models: checkpoints in step order, then ``best_model.zip`` and
    ``final_model.zip`` where they exist and are not a checkpoint's copy (the same model and
    statistics, byte for byte); a ConfigError for a folder with none."""
    run = Path(run)
    if not run.is_dir():
        raise ConfigError("skidsteer select", "RUN", f"{run}: not a folder", "a train.py --out")
    found = sorted(run.glob("checkpoints/rl_model_*_steps.zip"), key=lambda m: steps_of(m) or 0)
    seen = {_contents(m) for m in found}
    for name in ("best_model.zip", "final_model.zip"):
        if (run / name).is_file() and _contents(run / name) not in seen:
            found.append(run / name)
    if not found:
        raise ConfigError("skidsteer select", "RUN", f"{run}: no saved model",
                          "a train.py --out with checkpoints or best_model.zip")  # fmt: skip
    return found


def _contents(model: Path) -> tuple[str, str]:
    """Digests of a model's file and of its normalisation statistics ("" without)."""
    stats = normalisation_stats(model)
    return (_sha(model), _sha(stats) if stats.is_file() else "")


def _sha(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def steps_of(model: Path) -> int | None:
    """A checkpoint's environment steps from its name (None for other models)."""
    match = _STEPS.search(model.name)
    return int(match.group(1)) if match else None


def score(
    models: list[Path], suite: str = "validation", store: Path | None = None, seed: int = 0,
    jobs: int = 1, progress: bool = False,
) -> pd.DataFrame:  # fmt: skip
    """One row per model (:data:`COLUMNS`): its composite against the navigator over the suite's
    procedural cases (IQM with its 95 % interval, mean, success rate, episodes)."""
    from skidsteer_env.bench import REFERENCE, bench
    from skidsteer_env.bench.suite import load_suite, suite_settings

    names = tuple(str(m) for m in models)
    settings = suite_settings(load_suite(suite), (*names, REFERENCE), seed, ("cases",))
    result = bench(settings, jobs=jobs, progress=progress, out_dir=store)
    aggregates = result.aggregates.set_index(["policy", "course", "estimator"])
    episodes = result.episodes
    rows = []
    for model, name in zip(models, names, strict=True):
        iqm = aggregates.loc[(name, "overall", "iqm")]
        mine = episodes[episodes.policy == name]
        rows.append({"model": name, "steps": steps_of(model), "iqm": iqm["value"],
                     "iqm_low": iqm["ci_low"], "iqm_high": iqm["ci_high"],
                     "mean": float(mine.composite.mean()), "success": float(mine.success.mean()),
                     "episodes": len(mine)})  # fmt: skip
    return pd.DataFrame(rows, columns=list(COLUMNS)).astype({"steps": "Int64"})


def select(
    run: str | Path, suite: str = "validation", seed: int = 0, jobs: int = 1,
    progress: bool = False, models: list[Path] | None = None,
) -> pd.DataFrame:  # fmt: skip
    """Score ``models`` (None: every candidate of ``run``) with those scored before
    (``selection.csv``), write the table and copy the best to ``selected_model.zip``; the
    table, best first."""
    run = Path(run)
    todo = candidates(run) if models is None else list(models)
    table = score(todo, suite, run / STORE, seed, jobs, progress)
    table["model"] = [_within(Path(m), run) for m in table.model]
    earlier = run / TABLE
    if earlier.is_file():
        old = pd.read_csv(earlier)
        table = pd.concat([old[~old.model.isin(table.model)], table], ignore_index=True)
    table = table.astype({"steps": "Int64"}).sort_values(
        ["iqm", "mean"], ascending=False, ignore_index=True
    )
    with atomic_path(earlier) as tmp:
        table.to_csv(tmp, index=False)
    _copy_selected(run / table.model.iloc[0], run)
    return table


def _within(model: Path, run: Path) -> str:
    """``model``'s path from the run folder (as ``selection.csv`` names it), else absolute."""
    try:
        return model.resolve().relative_to(run.resolve()).as_posix()
    except ValueError:
        return str(model.resolve())


def _copy_selected(model: Path, run: Path) -> None:
    """``model`` and its normalisation statistics as ``selected_model.zip`` (atomically)."""
    target = run / SELECTED
    if model.resolve() == target.resolve():
        return
    stats, target_stats = normalisation_stats(model), run / f"{target.stem}_vecnormalize.pkl"
    if stats.is_file():
        with atomic_path(target_stats) as tmp:
            shutil.copyfile(stats, tmp)
    else:  # another selection's statistics would rescale this model's observations
        target_stats.unlink(missing_ok=True)
    with atomic_path(target) as tmp:
        shutil.copyfile(model, tmp)
