"""An imitation start for a pure policy: DAgger with the waypoint navigator as the expert, then
PPO from there (``train.py``'s ``imitation`` section; ``agents/ppo_pure_dagger.yaml``).

PPO from a random policy spends millions of steps learning to drive at all, and the pure run of
``agents/ppo_pure.yaml`` at 2M steps still ignored low speed targets. Starting RL from a
demonstrator's policy is the field's answer (e.g. Rajeswaran et al. 2018, arXiv:1709.10087:
behaviour cloning, then policy gradient). Cloning alone drifts: the learner's small errors take
it to states the expert never visited. DAgger (Ross, Gordon & Bagnell 2011, AISTATS, "A
Reduction of Imitation Learning and Structured Prediction to No-Regret Online Learning") fixes
that by labelling the states the learner itself visits:

* round ``i`` (``0 .. rounds - 1``) drives ``steps_per_round`` environment steps (all workers)
  with the mixed policy: each step, the expert's action with probability ``beta ** i`` (round 0:
  the expert alone), else the learner's deterministic action;
* every visited state is labelled with the expert's action there (:class:`ExpertLabels`: the
  navigator in the worker, queried once per step, so its integrators follow the states seen;
  ``expert``: a classical tracker's policy name, e.g. ``navigator:slip_limit=0.5`` for the
  navigator with traction control, which keeps out of the soft-soil yaw limit cycle the
  paper's navigator can fall into (``skidsteer_env.control.navigator``), or ``mpc:tuned``; a
  saved residual policy, whose navigator-plus-correction is then distilled; or a saved pure
  policy of the run's action type and control rate, which labels from the observation its own
  ``observation_extras`` make of the true state). The expert reads the simulator's true state,
  past any observation noise: a teacher with a privileged view, whose labels the noisy
  learner cannot copy blindly (Chen et al. 2019, "Learning by Cheating", CoRL);
* the learner's mean action is fitted to all labels so far (mean squared error, ``epochs`` over
  the aggregate, Adam at ``learning_rate``);
* with ``mirror``, each labelled state also enters the aggregate as its left-right mirror image
  with the mirrored label (``CourseFollowingEnv.mirror_maps``: the vehicle and the navigator are
  symmetric). A clone fitted to one side's states only keeps a small left-right bias, which
  on a straight holds the vehicle a few centimetres off the path; with both images its fit
  error has no preferred side (Yu, Turk and Liu 2018, "Learning Symmetric and Low-Energy
  Locomotion", ACM TOG 37(4), train with the same symmetry).

The navigator needs the simulator state, not only the observation, and keeps two integrators,
so the clone is an approximation; ``imitation.json`` records how close (``label_rmse``, in
units of the maximum torque, on the round's new states before it is fitted to them).

Before PPO starts, the critic is fitted to the discounted returns of the collected episodes
(``gamma`` of the run; the steps of an episode the collection cut short are left out), and the
policy's log standard deviation is set to ``log_std``: a random critic's advantages would push
the cloned actor anywhere in its first updates. Observation statistics (VecNormalize) come from
the collected states and go on updating in PPO.
"""

from __future__ import annotations

from typing import Any, ClassVar, NamedTuple

import gymnasium as gym
import numpy as np
from pydantic import Field, StrictBool, field_validator

from agents.policies import (
    NavigatorPolicy,
    SB3Policy,
    is_tracker,
    model_config,
    tracker_config,
    tracker_env_options,
)
from agents.settings import TrainSection
from skidsteer_env.config.checked import Number, Whole, number_field, whole_field
from skidsteer_env.envs.actions import make_action_type
from skidsteer_env.envs.course_following import OBS_SIZE
from skidsteer_env.envs.observations import ObservationLayout
from skidsteer_env.envs.options import CourseFollowingConfig
from skidsteer_env.errors import ConfigError

Mirror = tuple[np.ndarray, np.ndarray, np.ndarray]  # CourseFollowingEnv.mirror_maps()
EXPERTS = (
    "a classical tracker (navigator, stanley or mpc, [:KEY=VALUE,...|:tuned]) or a saved "
    "model with its config.yaml (a residual policy, or a pure one)"
)
DEFAULTS = CourseFollowingConfig.model_fields


def saved_expert_env(path: str, key: str = "imitation.expert") -> dict[str, Any]:
    """The ``env`` section of a saved model's ``config.yaml``
    (:func:`agents.policies.model_config`); a ConfigError naming ``key`` for a missing model or
    config."""
    from pathlib import Path

    from skidsteer_env.config.base import load_yaml

    model = Path(path)
    config = model_config(model)
    if not model.is_file() or not config.is_file():
        raise ConfigError("train.py", key, f"{path}: no model with a config.yaml", EXPERTS)
    return load_yaml(config).get("env") or {}


def is_residual_expert(path: str, key: str = "imitation.expert") -> bool:
    """True for a saved residual model, False for a saved pure one (a ConfigError as
    :func:`saved_expert_env`)."""
    return saved_expert_env(path, key).get("action_type") == "residual"


def residual_scale(path: str, key: str = "imitation.expert") -> float:
    """The ``residual_scale`` of a saved residual model, read from its ``config.yaml``
    (a ConfigError naming ``key`` for a missing model or one that is not a residual policy)."""
    env = saved_expert_env(path, key)
    if env.get("action_type") != "residual":
        raise ConfigError("train.py", key, f"{path}: not a residual policy", EXPERTS)
    return float(env.get("residual_scale", DEFAULTS["residual_scale"].default))


def check_pure_expert(path: str, key: str = "imitation.expert") -> None:
    """A ConfigError naming ``key`` unless the saved pure model takes the observation its
    ``config.yaml`` describes (action type and observation extras)."""
    env = saved_expert_env(path, key)
    layout = _expert_layout(env)
    shape = SB3Policy(path).model.observation_space.shape
    if tuple(shape) != (layout.size,):
        raise ConfigError("train.py", key, f"{path}: takes observations of shape {tuple(shape)}, "
                          f"its config.yaml describes ({layout.size},)", EXPERTS)  # fmt: skip


def _expert_layout(env: dict[str, Any]) -> ObservationLayout:
    """The observation layout a saved pure model's ``env`` section describes."""
    action = make_action_type(env.get("action_type", DEFAULTS["action_type"].default))
    return ObservationLayout(action, env.get("observation_extras") or ())


def check_expert(expert: Any, key: str) -> None:
    """A ConfigError naming ``key`` unless ``expert`` is a navigator's policy name with valid
    settings, a saved residual model or a saved pure one that takes its described observation."""
    if not isinstance(expert, str):
        raise ConfigError("train.py", key, repr(expert), EXPERTS)
    if is_tracker(expert):
        tracker_config(expert)
        if tracker_env_options(expert):  # the expert labels in the run's environment
            raise ConfigError("train.py", key, f"{expert}: env.* options",
                              "the run's own env section for environment options")  # fmt: skip
    elif is_residual_expert(expert, key):
        residual_scale(expert, key)
    else:
        check_pure_expert(expert, key)


def check_expert_for(expert: str, env: dict[str, Any], key: str = "imitation.expert") -> None:
    """A ConfigError naming ``key`` when ``expert`` cannot label the actions of a run with
    environment options ``env``: a residual expert adds its correction to the two side torques,
    so it needs ``sides``; a pure model's actions are labels only for its own action type and
    control rate."""
    if is_tracker(expert):
        return
    action_type = env.get("action_type", DEFAULTS["action_type"].default)
    if is_residual_expert(expert, key):
        if action_type != "sides":
            raise ConfigError("train.py", key, f"a residual expert for {action_type}",
                              "env.action_type sides")  # fmt: skip
        return
    saved = saved_expert_env(expert, key)
    for option in ("action_type", "control_rate"):
        mine = env.get(option, DEFAULTS[option].default)
        theirs = saved.get(option, DEFAULTS[option].default)
        if theirs != mine:
            raise ConfigError("train.py", key, f"{expert}: {option} {theirs!r}, the run {mine!r}",
                              f"a pure expert with the run's {option}")  # fmt: skip


class ImitationConfig(TrainSection):
    """DAgger settings (see the module docstring)."""

    KEY: ClassVar[str] = "imitation"

    rounds: Whole = whole_field(4, 1, 100, "DAgger rounds")
    steps_per_round: Whole = whole_field(
        25_000, 1, 10**8, "environment steps per round, all workers together"
    )
    beta: Number = number_field(
        0.5, 0.0, 1.0, "the expert drives a step with probability beta ** round"
    )
    epochs: Whole = whole_field(10, 1, 10_000, "passes over the aggregated labels after each round")
    batch_size: Whole = whole_field(256, 1, 10**6, "labels per gradient step")
    learning_rate: Number = number_field(1e-3, 0.0, 1.0, "the fit's Adam step size", lo_open=True)
    log_std: Number = number_field(
        -2.0, -10.0, 2.0, "PPO's exploration after cloning (-2: std 0.14 of the torque range)"
    )
    critic_epochs: Whole = whole_field(
        10, 0, 10_000, "passes over the collected returns before PPO starts"
    )
    mirror: StrictBool = Field(
        False, description="add each state's left-right mirror image (and label) to the fit"
    )
    expert: str = Field(
        "navigator", description="a tracker or a saved residual or pure model (ExpertLabels)"
    )

    @field_validator("expert", mode="before")
    @classmethod
    def _expert(cls, value: Any) -> Any:
        check_expert(value, "imitation.expert")
        return value


class ExpertLabels(gym.Wrapper):
    """Adds ``expert_action()``: the expert's action for the environment's current state, in
    the environment's action space. The expert is queried once per state, at the first call
    (the navigator's integrators advance with it); later calls before the next step or reset
    return the same label, so the DAgger rounds and PPO's anchor can both ask.

    ``expert``: a navigator's policy name (``navigator[:KEY=VALUE,...]``), or a saved residual
    policy (``action_type: residual``, e.g. ``assets/policies/ppo_residual/model.zip``), which
    drives the paper's navigator plus its correction: its observation is this environment's
    first 27 entries (the same quantities) and the navigator's torques, its action
    ``clip(navigator + residual_scale x correction)``, as ``CourseFollowingEnv`` applies it. A
    residual expert needs ``action_type: sides``. Or a saved pure policy: its deterministic
    action on the observation its own ``observation_extras`` make of the true state (no
    noise, no estimator), whatever this environment's observation is."""

    def __init__(self, env: gym.Env, expert: str = "navigator") -> None:
        super().__init__(env)
        self.residual: SB3Policy | None = None
        self.teacher: SB3Policy | None = None
        check_expert_for(expert, env.unwrapped.config.model_dump())
        if is_tracker(expert):
            self.expert = NavigatorPolicy(env, tracker_config(expert), true_state=True)
        elif is_residual_expert(expert):
            self.scale = residual_scale(expert)
            self.expert = NavigatorPolicy(env, true_state=True)
            self.residual = SB3Policy(expert)
        else:
            self.teacher = SB3Policy(expert)
            self.layout = _expert_layout(self.teacher.env_kwargs)
        self._new_episode = True
        self._obs: np.ndarray | None = None
        self._label: np.ndarray | None = None  # the current state's, once asked for

    def reset(self, **kwargs: Any):
        self._new_episode = True
        obs, info = self.env.reset(**kwargs)
        self._obs, self._label = obs, None
        return obs, info

    def step(self, action: Any):
        obs, reward, terminated, truncated, info = self.env.step(action)
        self._obs, self._label = obs, None
        return obs, reward, terminated, truncated, info

    def expert_action(self) -> np.ndarray:
        if self._label is None:
            self._label = self._query()
        return self._label.copy()

    def _query(self) -> np.ndarray:
        start = np.array([self._new_episode])
        self._new_episode = False
        if self.teacher is not None:
            seen = self.layout.observe(self.env.unwrapped, None, 0.0)
            action, _ = self.teacher.predict(seen[None], None, start, deterministic=True)
            return action[0].astype(np.float32)
        action, _ = self.expert.predict(None, episode_start=start)
        if self.residual is None:
            return action
        seen = np.concatenate([self._obs[:OBS_SIZE], action]).astype(np.float32)
        correction, _ = self.residual.predict(seen[None], deterministic=True)
        return np.clip(action + self.scale * correction[0], -1.0, 1.0).astype(np.float32)


class Fit(NamedTuple):
    """A supervised fit's passes over its rows, Adam's step size and the minibatch size."""

    epochs: int
    learning_rate: float
    batch_size: int


def discounted_returns(rewards: np.ndarray, dones: np.ndarray, gamma: float) -> np.ndarray:
    """Per worker stream, shape (steps, workers): the discounted return from each step to its
    episode's end; NaN for the steps of the episode still running when the collection ended."""
    out = np.full(rewards.shape, np.nan)
    running = np.full(rewards.shape[1], np.nan)  # unknown until a done is seen
    for t in range(rewards.shape[0] - 1, -1, -1):
        running = np.where(dones[t], rewards[t], rewards[t] + gamma * running)
        out[t] = running
    return out


def collect(model: Any, venv: Any, steps: int, beta: float, rng: np.random.Generator,
            gamma: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:  # fmt: skip
    """Drive about ``steps`` steps (all workers) with the mixed policy. Returns the raw
    observations (n, obs), the expert's actions there (n, act) and the discounted returns (n,;
    NaN in episodes the collection cut short). ``venv``: a VecNormalize over workers wrapped
    in :class:`ExpertLabels` (its statistics update with the states seen)."""
    n = venv.num_envs
    obs = venv.reset()
    raw, labels, rewards, dones = [], [], [], []
    for _ in range(max(1, -(-steps // n))):
        expert = np.asarray(venv.env_method("expert_action"), dtype=np.float32)
        learner, _ = model.predict(obs, deterministic=True)
        action = np.where((rng.random(n) < beta)[:, None], expert, learner)
        raw.append(venv.get_original_obs().copy())
        labels.append(expert)
        obs, reward, done, _ = venv.step(action)
        rewards.append(reward)
        dones.append(done)
    returns = discounted_returns(np.array(rewards), np.array(dones), gamma)
    return _flat(raw), _flat(labels), returns.reshape(-1)


def _flat(per_step: list[np.ndarray]) -> np.ndarray:
    """(steps, workers, k) stacked to (steps * workers, k)."""
    a = np.stack(per_step)
    return a.reshape(-1, *a.shape[2:])


def _batches(n: int, size: int, rng: np.random.Generator):
    order = rng.permutation(n)
    for start in range(0, n, size):
        yield order[start : start + size]


def _minimise(params: list, loss_of: Any, n: int, fit: Fit, rng: np.random.Generator) -> float:
    """Adam at ``fit.learning_rate`` over ``fit.epochs`` passes of minibatches of the ``n``
    rows; ``loss_of(rows)`` is the mean loss of those rows. Returns the last pass's mean loss."""
    import torch

    opt = torch.optim.Adam(params, lr=fit.learning_rate)
    total = 0.0
    for _ in range(fit.epochs):
        total = 0.0
        for idx in _batches(n, fit.batch_size, rng):
            loss = loss_of(idx)
            opt.zero_grad()
            loss.backward()
            opt.step()
            total += loss.item() * len(idx)
    return total / n


def fit_actor(policy: Any, obs: np.ndarray, labels: np.ndarray, fit: Fit,
              rng: np.random.Generator, smoothness: float = 0.0,
              successors: np.ndarray | None = None) -> float:  # fmt: skip
    """Fit the policy's mean action to ``labels`` (normalised ``obs``, (n, obs); labels (n,
    act)); the last epoch's mean loss. With ``smoothness`` > 0 the loss adds that weight times
    the mean squared change of the mean action from each state to its successor in the same
    episode (``successors`` (n,): the row of the next state, -1 for none; see
    :func:`temporal_change`)."""
    import torch

    params = [*policy.mlp_extractor.policy_net.parameters(), *policy.action_net.parameters()]
    x, y = torch.as_tensor(obs, dtype=torch.float32), torch.as_tensor(labels)

    def loss_of(idx):
        mean = policy.get_distribution(x[idx]).distribution.mean
        loss = torch.nn.functional.mse_loss(mean, y[idx])
        if smoothness > 0.0:
            loss = loss + smoothness * temporal_change(policy, x, idx, successors, mean)
        return loss

    return _minimise(params, loss_of, len(x), fit, rng)


def temporal_change(
    policy: Any, x: Any, rows: np.ndarray, successors: np.ndarray, mean: Any = None
) -> Any:
    """Mean squared change of the policy's mean action from the states ``x[rows]`` to their
    successors (``successors[rows]``, -1 where the episode ended), in squared action units; a
    torch scalar, zero when no row has a successor. The temporal term of Mysore, Mabsout,
    Mancuso and Saenko (2021, "Regularizing Action Policies for Smooth Control with
    Reinforcement Learning", ICRA; CAPS): a policy whose action jitters from one step to the
    next draws power for nothing, and under sensor noise it passes the noise to the motors.
    ``mean``: the mean actions at ``x[rows]`` when already computed."""
    import torch

    rows = np.asarray(rows)
    has_next = successors[rows] >= 0
    if not has_next.any():
        return torch.zeros(())
    if mean is None:
        mean = policy.get_distribution(x[rows]).distribution.mean
    following = policy.get_distribution(x[successors[rows[has_next]]]).distribution.mean
    return torch.nn.functional.mse_loss(mean[torch.as_tensor(has_next)], following)


def fit_critic(policy: Any, obs: np.ndarray, returns: np.ndarray, cfg: ImitationConfig,
               rng: np.random.Generator) -> float:  # fmt: skip
    """Fit the value head to the discounted ``returns`` (rows with a NaN return left out); the
    last epoch's root mean squared error (reward units), NaN when nothing was fitted."""
    import torch

    known = np.isfinite(returns)
    if cfg.critic_epochs == 0 or not known.any():
        return float("nan")
    params = [*policy.mlp_extractor.value_net.parameters(), *policy.value_net.parameters()]
    x = torch.as_tensor(obs[known], dtype=torch.float32)
    y = torch.as_tensor(returns[known], dtype=torch.float32)

    def loss_of(idx):
        return torch.nn.functional.mse_loss(policy.predict_values(x[idx]).squeeze(-1), y[idx])

    fit = Fit(cfg.critic_epochs, cfg.learning_rate, cfg.batch_size)
    return float(np.sqrt(_minimise(params, loss_of, len(x), fit, rng)))


def label_rmse(model: Any, obs: np.ndarray, labels: np.ndarray) -> float:
    """Root mean square of learner (deterministic, clipped) minus expert action."""
    action, _ = model.predict(obs, deterministic=True)
    return float(np.sqrt(np.mean((action - labels) ** 2)))


def mirrored(batch: tuple[np.ndarray, np.ndarray, np.ndarray], maps: Mirror):
    """``batch`` (raw observations, labels, returns) followed by its mirror images (the
    returns are the same: the task is symmetric)."""
    obs, labels, returns = batch
    perm, sign, action_perm = maps
    states = np.concatenate([obs, obs[:, perm] * sign]).astype(obs.dtype)
    return states, np.concatenate([labels, labels[:, action_perm]]), np.tile(returns, 2)


def dagger(model: Any, venv: Any, cfg: ImitationConfig, seed: int,
           mirror: Mirror | None = None) -> dict[str, Any]:  # fmt: skip
    """Run the DAgger rounds on ``model`` (an SB3 PPO with a Gaussian policy) through ``venv``
    (VecNormalize over :class:`ExpertLabels` workers), fit its critic and set its exploration;
    returns the record (settings, per round: expert share, steps, label RMSE before and after
    fitting, the fit's MSE; the critic's RMSE). ``mirror``: the environment's mirror maps, used
    when ``cfg.mirror``."""
    import torch

    rng = np.random.default_rng(seed)
    policy = model.policy
    gamma = float(model.gamma)
    data: list[tuple[np.ndarray, np.ndarray, np.ndarray]] = []
    record: dict[str, Any] = {"settings": cfg.model_dump(), "rounds": []}
    for i in range(cfg.rounds):
        beta = cfg.beta**i
        batch = collect(model, venv, cfg.steps_per_round, beta, rng, gamma)
        data.append(mirrored(batch, mirror) if cfg.mirror else batch)
        obs, labels, returns = (np.concatenate(part) for part in zip(*data, strict=True))
        normed = venv.normalize_obs(obs)
        first = len(obs) - len(data[-1][0])  # this round's rows are the last ones
        new = normed[first : first + len(batch[0])]  # the states seen (not their mirrors)
        before = label_rmse(model, new, batch[1])
        mse = fit_actor(policy, normed, labels, Fit(cfg.epochs, cfg.learning_rate, cfg.batch_size),
                        rng)  # fmt: skip
        after = label_rmse(model, new, batch[1])
        record["rounds"].append({"round": i, "expert_share": beta, "steps": len(batch[0]),
                                 "label_rmse_before": before, "label_rmse_after": after,
                                 "fit_mse": mse})  # fmt: skip
        print(f"DAgger round {i}: expert share {beta:.3f}, {len(batch[0])} steps, "
              f"label RMSE {before:.4f} -> {after:.4f}", flush=True)  # fmt: skip
    record["critic_rmse"] = fit_critic(policy, normed, returns, cfg, rng)
    record["returns_known"] = int(np.isfinite(returns).sum())
    with torch.no_grad():
        policy.log_std.fill_(cfg.log_std)
    return record
