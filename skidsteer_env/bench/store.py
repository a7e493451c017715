"""Finished benchmark episodes on disk, so that a benchmark stopped part way resumes.

A whole-course benchmark runs for hours; a killed process, a closed session or a machine restart
should cost the episode under way, not the ones before it. Each finished episode is written to
``OUT/episodes/<key>.json`` (atomically: a kill leaves whole files only) and a later
``skidsteer bench`` with the same ``--out`` reads it back instead of driving it again.

The key is a SHA-256 over everything that decides the episode's numbers: the course, the
episode's index and seed, the distance driven, the protocol's conditions (randomisation, start
perturbation, observation noise), the segment length, the package version, the record's format,
under noise the trackers' state estimator, and the policy's
files (a saved model's zip, with the ``config.yaml`` and normalisation statistics that
:class:`agents.SB3Policy` reads beside it, by content, not by path: a retrained model at the same
path is a new policy). The simulator's code is not in it beyond the package version: after
changing the model, start a fresh ``--out``.

When a benchmark ends, its episodes are also packed into ``OUT/episodes.jsonl.xz`` (a line per
episode: its key, a tab and its JSON; sorted by key; xz, about a tenth of the files' size):
a report folder kept without its ``episodes/`` folder (in git, say) still holds every episode,
and a later benchmark into it drives only the episodes whose key is in neither, e.g. a changed
policy's.
"""

from __future__ import annotations

import hashlib
import json
import lzma
import os
from dataclasses import asdict
from functools import lru_cache
from pathlib import Path
from typing import Any

from skidsteer_env.bench.protocol import RECORD_FORMAT, REFERENCE, Settings, Task
from skidsteer_env.io import atomic_path, to_jsonable, write_json

ESTIMATOR_FORMAT = 1  # of the trackers' state estimator (control.estimator); in a noisy key
PACK = "episodes.jsonl.xz"


class EpisodeStore:
    """The finished episodes under ``out_dir/episodes`` of one benchmark's ``settings``."""

    def __init__(self, out_dir: str | os.PathLike, settings: Settings) -> None:
        self.folder = Path(out_dir) / "episodes"
        self.pack_path = Path(out_dir) / PACK
        self.settings = settings
        self._packed: dict[str, str] | None = None  # key -> its line of the pack, read once

    def key(self, task: Task) -> str:
        """The file stem of ``task``'s episode (hex SHA-256 of what decides its numbers)."""
        from skidsteer_env.version import __version__

        s = self.settings
        what = {
            "policy": policy_digest(task.policy),
            "task": {k: v for k, v in asdict(task).items() if k != "policy"},
            "max_distance": s.max_distance,
            "conditions": s.env_options(task.course),
            "segment_m": s.segment_m,
            "package_version": __version__,
            "record_format": RECORD_FORMAT,
        }
        if estimates_state(task.policy) and noisy(what["conditions"]):
            what["state_estimator"] = ESTIMATOR_FORMAT
        return hashlib.sha256(json.dumps(what, sort_keys=True).encode()).hexdigest()

    def load(self, task: Task) -> dict[str, Any] | None:
        """``task``'s stored result (``run_task``'s dict, ``policy`` as named now), from its file
        or else the pack, or None."""
        key = self.key(task)
        try:
            text = (self.folder / f"{key}.json").read_text()
        except OSError:
            text = self.packed().get(key)
        try:
            result = json.loads(text)
            result = {"row": dict(result["row"]), "segments": list(result["segments"])}
            result["row"]["policy"] = task.policy
        except (ValueError, KeyError, TypeError):  # absent, cut short or not ours
            return None
        return result

    def save(self, task: Task, result: dict[str, Any]) -> None:
        """Write ``task``'s result (atomically)."""
        write_json(self.folder / f"{self.key(task)}.json", result)

    def packed(self) -> dict[str, str]:
        """The pack's episodes by key (empty when there is none or it is not whole)."""
        if self._packed is None:
            self._packed = {}
            try:
                with lzma.open(self.pack_path, "rt") as f:
                    for line in f:
                        key, _, rest = line.partition("\t")
                        self._packed[key] = rest
            except (OSError, EOFError, lzma.LZMAError):
                self._packed = {}
        return self._packed

    def write_pack(self, tasks: list[Task], results: list[dict[str, Any] | None]) -> Path:
        """Pack the episodes of ``tasks`` whose ``results`` (in the same order, ``run_task``'s
        dicts) are there (atomically; a None is left out): one line each, its key, a tab and
        its JSON, as ``save`` writes it."""
        lines = {}
        for task, result in zip(tasks, results, strict=True):
            if result is not None:
                episode = {"row": result["row"], "segments": result["segments"]}
                lines[self.key(task)] = json.dumps(to_jsonable(episode))
        with atomic_path(self.pack_path) as tmp, lzma.open(tmp, "wt", preset=6) as f:
            for key in sorted(lines):
                f.write(f"{key}\t{lines[key]}\n")
        self._packed = None
        return self.pack_path


# settings added after episodes were stored, left out of a tracker's key while they hold the
# value those episodes were driven with (a key names what decides the numbers; these did not)
UNKEYED_WHEN: dict[str, Any] = {"turning_adaptation": None}


def policy_digest(policy: str) -> str:
    """A classical tracker's name and settings (``navigator`` for the navigator's defaults), or
    the SHA-256 of a saved model's zip and the files read beside it."""
    if policy == REFERENCE:
        return REFERENCE
    from agents.policies import policy_files, tracker_config, tracker_env_options, tracker_name

    if (name := tracker_name(policy)) is not None:
        # the estimator decides nothing without noise: the key names it only under noise
        config = tracker_config(policy)
        unnamed = {"state_estimator"} | {
            key for key, value in UNKEYED_WHEN.items() if getattr(config, key, None) == value
        }
        digest = f"{name}:{config.model_dump_json(exclude=unnamed)}"
        env = tracker_env_options(policy)
        return digest + (f"|env:{json.dumps(env, sort_keys=True)}" if env else "")

    # absolute, not resolved: a policy folder may link another's model beside its own config
    path = Path(policy).absolute()
    return _digest(tuple((str(p), p.stat().st_mtime_ns) for p in policy_files(path)))


def estimates_state(policy: str) -> bool:
    """Whether ``policy`` is a classical tracker that reads a Kalman estimate under noise
    (``state_estimator``: the reference navigator and every tracker by default)."""
    from agents.policies import tracker_config, tracker_name

    return tracker_name(policy) is not None and tracker_config(policy).state_estimator


def noisy(options: dict[str, Any]) -> bool:
    """Whether environment ``options`` give the sensors noise (fixed or randomised)."""
    randomised = (options.get("randomise") or {}).get("observation_noise", 0.0)
    return bool(options.get("observation_noise", 0.0) or randomised)


@lru_cache(maxsize=16)
def _digest(files: tuple[tuple[str, int], ...]) -> str:
    """SHA-256 over the named files' contents (cached by path and modification time)."""
    h = hashlib.sha256()
    for name, _ in files:
        h.update(Path(name).name.encode())
        h.update(Path(name).read_bytes())
    return h.hexdigest()
