"""A new run from a saved model's weights (``train.py``'s ``init_from`` and ``init_log_std``).

``--resume`` continues a run: stable-baselines3 reloads the model with the settings it was saved
with (learning rate, clip range, ...) and its step count. Fine-tuning asks for the opposite: the
weights and observation statistics of a model (a DAgger clone, a checkpoint of another run),
this run's settings and a step count from zero. ``init_from: MODEL.zip`` does that. The model
must have this run's algorithm, action shape and ``net_arch``, and this run's observation or
the start of it: a run whose ``observation_extras`` are the model's followed by more (e.g.
``error_integrals`` added) starts with zero weights on the appended entries and their
normalisation statistics at mean 0, variance 1, so that it first acts exactly as the model.
Its normalisation statistics (``agents.policies.normalisation_stats``) come with it when the
run normalises. ``init_log_std`` (PPO only) sets the policy's log standard deviation afterwards:
the exploration noise a fine-tune starts with (the model's own, learned one, if unset).
With an ``imitation`` section the DAgger rounds start from the model (e.g. a student that starts
as its teacher, widened by an extra input, then distilled from the teacher's privileged labels);
``imitation.log_std`` then sets the exploration. Everything is checked before the run writes
anything. A resumed run (``--resume``, the same command) continues from its checkpoint and does
not start from ``init_from`` again.
"""

from __future__ import annotations

import json
import zipfile
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from agents.policies import model_config, normalisation_stats
from agents.settings import TrainSettings, ppo_only
from skidsteer_env.errors import ConfigError, SkidSteerError


def check_saved_model(flag: str, path: Path, normalize: bool) -> int:
    """The number of steps ``path`` was trained for; a clear error (naming ``flag``) when it is
    missing, not an SB3 model, or, for a normalising run, has no statistics beside it (a model
    fed observations scaled by other statistics sees another input)."""
    if not path.is_file():
        raise SkidSteerError(f"{flag}: no model {path}")
    try:
        with zipfile.ZipFile(path) as z:
            done = int(json.loads(z.read("data"))["num_timesteps"])
    except (zipfile.BadZipFile, KeyError, ValueError, TypeError):
        raise SkidSteerError(f"{flag}: {path} is not a saved SB3 model") from None
    if normalize and not normalisation_stats(path).is_file():
        raise SkidSteerError(
            f"{flag}: no normalisation statistics for {path} (no "
            f"{path.stem}_vecnormalize.pkl, rl_model_vecnormalize_<N>_steps.pkl or "
            "vecnormalize.pkl beside it)"
        )
    return done


@dataclass
class WarmStart:
    """The checked start: the saved model, where its statistics are, and the log std to set."""

    model: Any  # the loaded SB3 model
    stats: Path | None
    log_std: float | None
    appended: int = 0  # observation entries this run has after the model's own

    def apply(self, model: Any) -> None:
        """Copy the saved weights into ``model`` (built with this run's settings), the first
        layers' columns for appended observation entries zero, and set its log std."""
        import torch

        saved = self.model.policy.state_dict()
        state = model.policy.state_dict()
        for key, ours in state.items():
            theirs = saved[key]
            if ours.shape != theirs.shape:  # a first layer: the observation's columns
                widened = torch.zeros_like(ours)
                widened[:, : theirs.shape[1]] = theirs
                theirs = widened
            state[key] = theirs
        model.policy.load_state_dict(state)
        if self.log_std is not None:
            with torch.no_grad():
                model.policy.log_std.fill_(self.log_std)

    def normalised(self, venv: Any) -> Any:
        """``venv`` wrapped in the saved VecNormalize statistics, those of appended entries
        mean 0 and variance 1."""
        import pickle

        with open(self.stats, "rb") as f:
            wrapper = pickle.load(f)
        if self.appended:
            rms = wrapper.obs_rms
            rms.mean = np.concatenate([rms.mean, np.zeros(self.appended)])
            rms.var = np.concatenate([rms.var, np.ones(self.appended)])
            wrapper.observation_space = venv.observation_space
        wrapper.set_venv(venv)
        return wrapper


def warm_start(cfg: TrainSettings) -> WarmStart | None:
    """The checked ``init_from`` start of a new run with settings ``cfg``, or None without one
    (a resumed run has its weights: ``train.py`` does not call this then)."""
    log_std = cfg.init_log_std
    if cfg.init_from is None:
        if log_std is not None:
            raise ConfigError("train.py", "init_log_std", repr(log_std), "with init_from only")
        return None
    if cfg.imitation is not None and log_std is not None:
        raise ConfigError("train.py", "init_log_std", "set with an imitation section",
                          "imitation.log_std: the exploration after the rounds")  # fmt: skip
    if log_std is not None:
        ppo_only(cfg, "init_log_std")
    path = Path(cfg.init_from)
    check_saved_model("init_from", path, cfg.normalize)
    saved = _load(cfg.algo, path)
    appended = _check_compatible(saved, cfg, path)
    stats = normalisation_stats(path) if cfg.normalize else None
    return WarmStart(saved, stats, log_std, appended)


def _load(algo: str, path: Path) -> Any:
    from stable_baselines3 import PPO, SAC

    try:
        return (PPO if algo == "ppo" else SAC).load(path, device="cpu")
    except Exception as exc:  # SB3 raises what torch or its own loader does
        raise SkidSteerError(
            f"init_from: {path} is not a saved {algo.upper()} model ({type(exc).__name__})"
        ) from None


def _check_compatible(saved: Any, cfg: TrainSettings, path: Path) -> int:
    """The number of observation entries this run appends to the saved model's (0: the same
    observation); an error where the spaces or layers differ otherwise (its weights do not
    fit)."""
    ours = _spaces(cfg.env)
    appended = _appended_entries(path, cfg.env, saved.observation_space.shape, ours[0])
    for what, theirs, mine in (
        ("action", saved.action_space.shape, ours[1]),
        ("observation", (saved.observation_space.shape[0] + appended,), ours[0]),
    ):
        if tuple(theirs) != tuple(mine):
            raise SkidSteerError(
                f"init_from: {path} takes {what}s of shape {tuple(theirs)}; this run's "
                f"environment has {tuple(mine)} (its env options differ: observation_extras, "
                "action_type)"
            )
    arch = saved.policy_kwargs.get("net_arch")
    if arch is not None and list(arch) != list(cfg.net_arch):
        raise SkidSteerError(
            f"init_from: {path} has net_arch {list(arch)}, this run {list(cfg.net_arch)}"
        )
    return appended


def _spaces(env_options: dict[str, Any]) -> tuple[tuple[int, ...], tuple[int, ...]]:
    """The (observation, action) shapes of the environment with ``env_options``."""
    import gymnasium as gym

    from skidsteer_env.envs import ENV_ID  # the package registers the environment

    env = gym.make(ENV_ID, **env_options)  # no world is built before a reset
    shapes = env.observation_space.shape, env.action_space.shape
    env.close()
    return shapes


def _appended_entries(path: Path, env_options: dict[str, Any], theirs: tuple[int, ...],
                      ours: tuple[int, ...]) -> int:  # fmt: skip
    """Entries this run's observation has after the saved model's: where the model's
    ``config.yaml`` names its ``observation_extras`` and this run's are those followed by more,
    and the shapes say so; else 0 (the shapes must then agree)."""
    from skidsteer_env.config.base import load_yaml

    config = model_config(path)
    if tuple(theirs) == tuple(ours) or not config.is_file():
        return 0
    saved_env = load_yaml(config).get("env") or {}
    before = list(saved_env.get("observation_extras") or [])
    now = list(env_options.get("observation_extras") or [])
    if len(now) <= len(before) or now[: len(before)] != before:
        return 0
    prefix = _spaces(env_options | {"observation_extras": before})[0]
    return ours[0] - theirs[0] if tuple(prefix) == tuple(theirs) else 0
