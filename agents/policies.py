"""Policies with stable-baselines3's ``predict(obs, state, episode_start, deterministic)``.

:class:`NavigatorPolicy` is a classical path tracker acting through the environment's action
space: it reads the vehicle state and path from the environment it is bound to (it needs more
than the observation), computes left/right wheel torques and scales them to [-1, 1]. Three
trackers share the navigator's speed and yaw-rate loops and differ in the steering law
(:data:`TRACKERS`): ``"navigator"`` (pure pursuit, ``control.navigator``), ``"stanley"``
(``control.stanley``) and ``"mpc"`` (``control.mpc``). :func:`load_policy` turns one of them,
or a saved SB3 model, into a policy.

``"NAME:KEY=VALUE,..."`` is tracker NAME with other settings (keys of its config section:
:class:`~skidsteer_env.config.navigator.NavigatorConfig`,
:class:`~skidsteer_env.config.trackers.StanleyConfig`,
:class:`~skidsteer_env.config.trackers.MpcConfig`; e.g. ``navigator:slip_limit=0.5`` for
traction control): :func:`tracker_config`. ``"NAME:tuned"`` is its shipped tuned settings,
``assets/baselines/{stanley,mpc,navigator-tc}.yaml`` (``navigator:tuned`` is the navigator
with tuned traction control), and ``"NAME:tuned,KEY=VALUE"`` those with an override.
An item ``env.KEY=VALUE`` is an option of the environment the tracker drives, not a setting of
the tracker: one of the actuator options a learned policy's ``config.yaml`` may carry too
(:data:`TRACKER_ENV_KEYS`), so that a tracker and a policy can be run behind the same
per-wheel traction control (``mpc:tuned,env.slip_limit=0.5``): :func:`tracker_env_options`.
``slip_limit`` without ``env.`` is the navigator's own traction control, per side.
"""

from __future__ import annotations

import functools
import os
from pathlib import Path
from typing import Any

import numpy as np

from skidsteer_env.config.navigator import NavigatorConfig
from skidsteer_env.config.trackers import MpcConfig, StanleyConfig
from skidsteer_env.control.mpc import LinearModelMPC
from skidsteer_env.control.navigator import Navigator
from skidsteer_env.control.stanley import Stanley
from skidsteer_env.errors import ConfigError
from skidsteer_env.wheels import WHEELS

NAVIGATOR = "navigator"
# name -> (settings, controller)
TRACKERS: dict[str, tuple[type[NavigatorConfig], type[Navigator]]] = {
    NAVIGATOR: (NavigatorConfig, Navigator),
    "stanley": (StanleyConfig, Stanley),
    "mpc": (MpcConfig, LinearModelMPC),
}
TUNED = "tuned"
TUNED_FILES = {NAVIGATOR: "navigator-tc.yaml", "stanley": "stanley.yaml", "mpc": "mpc.yaml"}
ENV_PREFIX = "env."
# environment options between a tracker's action and the wheels (the torque lag, per-wheel
# traction control); the others would change what the tracker's action means or what it sees
TRACKER_ENV_KEYS = ("torque_time_constant", "slip_limit", "slip_gain", "slip_speed_floor")


def is_navigator(policy: str) -> bool:
    """True for ``"navigator"`` and ``"navigator:KEY=VALUE,..."``."""
    return policy == NAVIGATOR or policy.startswith(NAVIGATOR + ":")


def tracker_name(policy: str) -> str | None:
    """The classical tracker a policy name is (``"stanley:k=1"`` -> ``"stanley"``), or None."""
    name = str(policy).partition(":")[0]
    return name if name in TRACKERS else None


def is_tracker(policy: str) -> bool:
    """True for every classical tracker's name, with or without ``:KEY=VALUE,...``."""
    return tracker_name(policy) is not None


def navigator_config(policy: str) -> NavigatorConfig:
    """The settings of a navigator policy name: the defaults for ``"navigator"``, with the
    overrides of ``"navigator:KEY=VALUE,..."`` (values read as YAML scalars: ``0.25``,
    ``null``). A ConfigError names a malformed item or a bad key or value."""
    if not is_navigator(policy):
        raise ConfigError(policy, "policy", "not a navigator", "navigator[:KEY=VALUE,...]")
    return tracker_config(policy)


def tracker_config(policy: str) -> NavigatorConfig:
    """The settings of a tracker policy name (module docstring): its config section with the
    defaults, or the tuned file's settings for ``tuned``, then the ``KEY=VALUE`` overrides
    (YAML scalars: ``0.25``, ``null``). A ConfigError names a malformed item or a bad key or
    value."""
    name = tracker_name(policy)
    if name is None:
        allowed = ", ".join(f"{n}[:KEY=VALUE,...]" for n in TRACKERS)
        raise ConfigError(policy, "policy", "not a classical tracker", allowed)
    from pydantic import ValidationError

    section = TRACKERS[name][0]
    overrides: dict[str, Any] = {}
    for key, value in _spec_items(policy, name):
        if key == TUNED:
            overrides |= tuned_settings(name)
        elif not key.startswith(ENV_PREFIX):
            overrides[key] = value
    try:
        return section(**overrides)
    except ValidationError as exc:
        err = exc.errors()[0]
        key = ".".join(str(part) for part in err["loc"])
        raise ConfigError(policy, key, err["msg"], f"a {section.__name__} setting") from None


def tracker_env_options(policy: str) -> dict[str, Any]:
    """The environment options a tracker policy name sets (its ``env.KEY=VALUE`` items, module
    docstring), checked as the environment checks them; {} for any other policy. A ConfigError
    names a key outside :data:`TRACKER_ENV_KEYS` or a value the environment refuses."""
    name = tracker_name(policy)
    if name is None:
        return {}
    options = {}
    for key, value in _spec_items(policy, name):
        if key.startswith(ENV_PREFIX):
            option = key[len(ENV_PREFIX) :]
            if option not in TRACKER_ENV_KEYS:
                raise ConfigError(policy, key, "not an option a tracker may set",
                                  ", ".join(ENV_PREFIX + k for k in TRACKER_ENV_KEYS))  # fmt: skip
            options[option] = value
    if options:
        from skidsteer_env.envs.options import CourseFollowingConfig

        CourseFollowingConfig(**options)
    return options


def _spec_items(policy: str, name: str) -> list[tuple[str, Any]]:
    """The ``KEY=VALUE`` items after ``NAME:`` (values read as YAML scalars), ``(TUNED, None)``
    for ``tuned``; a ConfigError names a malformed item."""
    import yaml

    items: list[tuple[str, Any]] = []
    for item in filter(None, policy[len(name) + 1 :].split(",")):
        if item.strip() == TUNED:
            items.append((TUNED, None))
            continue
        key, sep, value = item.partition("=")
        if not sep or not key.strip():
            raise ConfigError(policy, item, "not KEY=VALUE", f"{name}:KEY=VALUE,...")
        items.append((key.strip(), yaml.safe_load(value)))
    return items


def tuned_settings(name: str) -> dict[str, Any]:
    """The ``settings`` mapping of tracker ``name``'s tuned file (``assets/baselines``)."""
    from skidsteer_env.config.base import load_yaml
    from skidsteer_env.io import asset_path

    path = asset_path("baselines", TUNED_FILES[name])
    data = load_yaml(path)
    settings = data.get("settings")
    if data.get("policy") != name or not isinstance(settings, dict):
        raise ConfigError(str(path), "settings", "not a tuned file of " + name,
                          f"policy: {name} and a settings mapping")  # fmt: skip
    return dict(settings)


class NavigatorPolicy:
    """A classical tracker as a policy for one (unwrapped) CourseFollowingEnv: the one whose
    settings ``config`` is (:data:`TRACKERS`; None: the navigator's defaults, the paper's). It
    reads the state through the environment's sensors (its observation noise) and, under noise,
    a Kalman filter (``state_estimator``), or with ``true_state`` the simulator's own (an
    imitation teacher's privileged view)."""

    def __init__(
        self, env: Any, config: NavigatorConfig | None = None, true_state: bool = False
    ) -> None:
        self.env = env.unwrapped if hasattr(env, "unwrapped") else env
        self.config = config
        self.true_state = true_state  # True: a teacher's view, past the sensors' noise
        self._nav: Navigator | None = None
        self._path = None

    def _navigator(self) -> Navigator:
        env = self.env
        if self._nav is None or self._path is not env.path:
            kind = _controller(self.config)
            self._nav = kind(env.path, env.sim.cfg, self.config, speed=env.target_speed)
            self._path = env.path
        return self._nav

    def predict(
        self,
        observation: np.ndarray,
        state: Any = None,
        episode_start: np.ndarray | None = None,
        deterministic: bool = True,
    ) -> tuple[np.ndarray, Any]:
        """Action for the bound environment's current state as its sensors give it
        (``sensed_state``: with the environment's observation noise), or as it is with
        ``true_state``; ``observation`` is not needed."""
        if episode_start is not None and np.any(episode_start):
            self._nav = None
        env = self.env
        if getattr(env, "residual", False):  # the environment adds the navigator itself
            return np.zeros(env.action_space.shape, dtype=np.float32), state
        nav = self._navigator()
        cmd = nav.command(self._vehicle(), env.step_time)
        torque = np.asarray(cmd.wheel_torque) / env.sim.cfg.drive.max_wheel_torque
        action = WHEELS.side_values(torque) if env.action_space.shape[0] == 2 else torque
        return np.clip(action, -1.0, 1.0).astype(np.float32), state

    def _vehicle(self) -> Any:
        """The state the tracker acts on: the simulator's with ``true_state``; else the sensed
        one, through a Kalman filter (``control.estimator``) where there is sensor noise and the
        settings' ``state_estimator`` is on (the default)."""
        env = self.env
        if self.true_state:
            return env.sim.state
        if not (self.config or NavigatorConfig()).state_estimator:
            return env.sensed_state
        return env.estimated_state  # the simulator's state without noise, as sensed_state


def _controller(config: NavigatorConfig | None) -> type[Navigator]:
    """The tracker class of a settings section (the most derived section that matches)."""
    for section, controller in reversed(TRACKERS.values()):
        if isinstance(config, section):
            return controller
    return Navigator


def model_config(model: str | os.PathLike) -> Path:
    """The ``config.yaml`` that belongs to a saved model (the file may not exist): beside it,
    or for a checkpoint (``RUN/checkpoints/rl_model_<N>_steps.zip``) its run's
    (``RUN/config.yaml``), so that a checkpoint is driven with its run's environment options."""
    path = Path(model)
    beside = path.with_name("config.yaml")
    if not beside.is_file() and path.parent.name == "checkpoints":
        return path.parent.parent / "config.yaml"
    return beside


def normalisation_stats(model: str | os.PathLike) -> Path:
    """The VecNormalize statistics that belong to a saved model (the file may not exist):
    ``<stem>_vecnormalize.pkl`` (``best_model_vecnormalize.pkl``, saved by ``train.py`` with
    each new best), stable-baselines3's checkpoint pair (``rl_model_vecnormalize_<N>_steps.pkl``
    for ``rl_model_<N>_steps.zip``), else ``vecnormalize.pkl`` beside it (the statistics at
    the end of training, which belong to ``final_model.zip``). Observations normalised with
    another moment's statistics are rescaled: the policy would see another input."""
    path = Path(model)
    own = path.with_name(f"{path.stem}_vecnormalize.pkl")
    if own.is_file():
        return own
    if path.stem.startswith("rl_model_") and path.stem.endswith("_steps"):
        pair = path.with_name(path.stem.replace("rl_model_", "rl_model_vecnormalize_", 1) + ".pkl")
        if pair.is_file():
            return pair
    return path.with_name("vecnormalize.pkl")


class SB3Policy:
    """A saved stable-baselines3 model (with its VecNormalize statistics if saved beside it:
    :func:`normalisation_stats`).

    ``env_kwargs``: the environment options the model was trained with that change what its
    observations and actions mean (action type, residual scale, control rate, observation
    extras) or what its episodes earn (reward weights), read from the ``config.yaml`` that
    ``train.py`` writes beside the model; an evaluation environment must be made with them. The
    training distribution (course, randomisation, lengths, start perturbation, observation
    noise) is not among them: an evaluation sets its own conditions.

    ``mirror_average: true`` in that ``config.yaml`` makes the policy act as the mirror average
    of its network: ``(a(s) + P a(M s)) / 2``, with ``M`` and ``P`` the environment's mirror
    maps of observation and action (``CourseFollowingEnv.mirror_maps``). That policy is
    exactly left-right symmetric whatever the network learned. Why it matters: a network's
    small asymmetry (the part of the torque difference left and right that is even under the
    mirror) is a steady yaw moment, and where the steering's gain on the lateral error is low
    (soft soil, straights) the vehicle settles off the path until the gain balances it: ppo-v8
    held -5.4 cm on perryman-3's straights from an asymmetry of 0.12 of the maximum torque
    (a network of ours, trained without it). Abdolhosseini et al. (2019, "On Learning Symmetric
    Locomotion", MIG) compare this kind of symmetry by construction with the mirror loss
    (``mirror_ppo``). Deterministic actions only (a stochastic call raises ValueError: the
    average of two samples is not a sample of the policy).

    ``noise_free_policy: PATH`` in that ``config.yaml`` (relative to its folder) schedules two
    networks by the sensors' noise: where the observation's ``noise_std`` entry is 0 the saved
    model at PATH acts (on the observation without that entry), elsewhere this one, e.g. a
    student distilled under noise from that teacher (``agents.imitation``) that leaves the
    teacher's noise-free driving exactly as it was. This model's ``observation_extras`` must be
    PATH's followed by ``noise_std``, its other environment options PATH's.
    """

    ENV_KEYS = ("action_type", "residual_scale", "control_rate", "observation_extras", "reward",
                "state_estimator", "torque_time_constant", "slip_limit", "slip_gain",
                "slip_speed_floor")  # fmt: skip

    def __init__(self, path: str | os.PathLike) -> None:
        path = Path(path)
        if not path.is_file():
            raise FileNotFoundError(f"no model file {path}")
        from stable_baselines3 import PPO, SAC

        last: Exception | None = None
        for algo in (PPO, SAC):
            try:
                self.model = algo.load(path, device="cpu")
                break
            except Exception as exc:  # wrong algorithm for this file: try the next one
                last = exc
        else:
            raise ValueError(f"{path} is not a PPO or SAC model: {last}")
        self.env_kwargs: dict[str, Any] = {}
        self.mirror: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None
        self.noise_free: SB3Policy | None = None  # acts where the noise_std entry is 0
        config = model_config(path)
        if config.is_file():
            from skidsteer_env.config.base import load_yaml

            settings = load_yaml(config)
            env = settings.get("env", {})
            self.env_kwargs = {k: env[k] for k in self.ENV_KEYS if k in env}
            self.mirror = _mirror_if_asked(settings.get("mirror_average", False), config,
                                           self.env_kwargs)  # fmt: skip
            if settings.get("noise_free_policy") is not None:
                self.noise_free = _noise_free_policy(settings["noise_free_policy"], config,
                                                     self.env_kwargs)  # fmt: skip
        self.obs_rms = None
        stats = normalisation_stats(path)
        if stats.is_file():
            import pickle

            with stats.open("rb") as f:
                vec = pickle.load(f)
            self.obs_rms, self.clip_obs, self.epsilon = vec.obs_rms, vec.clip_obs, vec.epsilon

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        obs = np.asarray(observation, dtype=np.float32)
        if self.noise_free is None:
            return self._own_predict(obs, state, episode_start, deterministic)
        clean = obs[..., -1] == 0.0  # the noise_std entry, last
        if not np.any(clean):
            return self._own_predict(obs, state, episode_start, deterministic)
        teacher, state = self.noise_free.predict(obs[..., :-1], state, episode_start, deterministic)
        if np.all(clean):
            return teacher, state
        own, _ = self._own_predict(obs, None, episode_start, deterministic)
        return np.where(clean[..., None], teacher, own).astype(own.dtype), state

    def _own_predict(self, obs: np.ndarray, state: Any, episode_start: Any, deterministic: bool):
        """This model's action (mirror-averaged where its config says so)."""
        if self.mirror is None:
            return self._predict(self._normalised(obs), state, episode_start, deterministic)
        if not deterministic:
            raise ValueError("a mirror-averaged policy acts deterministically only")
        perm, sign, action_perm = self.mirror
        image = (obs[..., perm] * sign).astype(np.float32)
        action, state = self._predict(self._normalised(obs), state, episode_start, True)
        mirrored, _ = self._predict(self._normalised(image), None, episode_start, True)
        return (0.5 * (action + mirrored[..., action_perm])).astype(action.dtype), state

    def _predict(self, obs: np.ndarray, state: Any, episode_start: Any, deterministic: bool):
        """The model's ``predict`` for a normalised observation; one observation's
        deterministic PPO action by :meth:`_mean_action`, which gives the same numbers."""
        if deterministic and obs.ndim == 1 and self._actor is not None:
            return self._mean_action(obs), state
        return self.model.predict(obs, state, episode_start, deterministic)

    @functools.cached_property
    def _actor(self) -> Any:
        """The PPO policy whose mean action :meth:`_mean_action` reads (a Gaussian over a box),
        switched to evaluation once; None for any other model."""
        from gymnasium import spaces
        from stable_baselines3.common.distributions import DiagGaussianDistribution

        policy = getattr(self.model, "policy", None)
        ok = isinstance(getattr(policy, "action_dist", None), DiagGaussianDistribution)
        if not ok or not isinstance(policy.action_space, spaces.Box) or policy.squash_output:
            return None
        policy.set_training_mode(False)
        return policy

    def _mean_action(self, obs: np.ndarray) -> np.ndarray:
        """A deterministic PPO action: stable-baselines3's ``predict`` (features, actor
        network, the Gaussian's mean, clipped to the action box) without what it does on every
        call beside (the training-mode switch over every module, a distribution object): a
        third of a benchmark episode's time."""
        import torch

        policy = self._actor
        with torch.no_grad():
            x = torch.as_tensor(obs.reshape((1, *policy.observation_space.shape)))
            features = policy.extract_features(x, policy.pi_features_extractor)
            mean = policy.action_net(policy.mlp_extractor.forward_actor(features))
        action = mean.cpu().numpy().reshape(policy.action_space.shape)
        return np.clip(action, policy.action_space.low, policy.action_space.high)

    def _normalised(self, obs: np.ndarray) -> np.ndarray:
        """``obs`` as the network saw observations in training (VecNormalize's statistics)."""
        if self.obs_rms is None:
            return obs
        return np.clip(
            (obs - self.obs_rms.mean) / np.sqrt(self.obs_rms.var + self.epsilon),
            -self.clip_obs,
            self.clip_obs,
        ).astype(np.float32)


def _noise_free_policy(value: Any, config: Path, env_kwargs: dict[str, Any]) -> SB3Policy:
    """The ``noise_free_policy`` a ``config.yaml`` names (class docstring), loaded; a
    ConfigError naming the file where it is missing or does not fit this model."""
    key = "noise_free_policy"
    path = noise_free_path(config, value)
    if path is None or not path.is_file():
        raise ConfigError(str(config), key, repr(value), "a saved model's path, from this folder")
    teacher = SB3Policy(path)
    if teacher.noise_free is not None:
        raise ConfigError(str(config), key, f"{value} schedules a policy of its own",
                          "a model without noise_free_policy")  # fmt: skip
    extras = [*(teacher.env_kwargs.get("observation_extras") or ()), "noise_std"]
    if list(env_kwargs.get("observation_extras") or ()) != extras:
        raise ConfigError(str(config), "env.observation_extras", f"not {value}'s and noise_std",
                          str(extras))  # fmt: skip
    mine, theirs = _meaning(env_kwargs), _meaning(teacher.env_kwargs)
    differ = sorted(k for k in mine if mine[k] != theirs[k])
    if differ:
        raise ConfigError(str(config), f"env.{differ[0]}", f"not {value}'s",
                          repr(theirs[differ[0]]))  # fmt: skip
    return teacher


def _meaning(env_kwargs: dict[str, Any]) -> dict[str, Any]:
    """The options of ``env_kwargs`` (:attr:`SB3Policy.ENV_KEYS` but the observation extras)
    with the environment's defaults where unset."""
    from skidsteer_env.envs.options import CourseFollowingConfig

    keys = set(SB3Policy.ENV_KEYS) - {"observation_extras"}
    given = {k: v for k, v in env_kwargs.items() if k in keys}
    return CourseFollowingConfig(**given).model_dump(include=keys)


def noise_free_path(config: Path, value: Any) -> Path | None:
    """Where a ``config.yaml``'s ``noise_free_policy`` points (relative to its folder), or None
    for a value that is no path."""
    return config.parent / value if isinstance(value, str) else None


def policy_files(model: str | os.PathLike) -> list[Path]:
    """The files a saved model's actions depend on: the zip, the ``config.yaml`` and the
    statistics read beside it, and those of its ``noise_free_policy`` (those that exist)."""
    path = Path(model)
    config = model_config(path)
    files = [path, config, normalisation_stats(path)]
    if config.is_file():
        from skidsteer_env.config.base import load_yaml

        other = noise_free_path(config, load_yaml(config).get("noise_free_policy"))
        if other is not None:
            files += policy_files(other)
    return [f for f in files if f.is_file()]


def _mirror_if_asked(value: Any, config: Path, env_kwargs: dict[str, Any]):
    """The mirror maps for ``mirror_average: true`` (None for false); a ConfigError naming the
    file for anything but a boolean."""
    if not isinstance(value, bool):
        raise ConfigError(str(config), "mirror_average", repr(value), "true or false")
    if not value:
        return None
    from skidsteer_env.envs.course_following import mirror_maps

    layout = ("action_type", "observation_extras")
    return mirror_maps(**{k: env_kwargs[k] for k in layout if k in env_kwargs})


def load_policy(name_or_path: str | os.PathLike, env: Any = None) -> NavigatorPolicy | SB3Policy:
    """A tracker's name, ``"navigator"``, ``"stanley:KEY=VALUE,..."`` (bound to ``env``), or the
    path of a saved SB3 model (``env`` unused: make the environment with the model's
    ``env_kwargs``)."""
    if is_tracker(str(name_or_path)):
        if env is None:
            raise ValueError("a classical tracker policy needs the environment it drives")
        return NavigatorPolicy(env, tracker_config(str(name_or_path)))
    return SB3Policy(name_or_path)
