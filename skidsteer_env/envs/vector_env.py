"""N ``SkidSteer/CourseFollowing-v0`` environments in this process, stepped together: a native
Gymnasium ``VectorEnv``.

    envs = gymnasium.make_vec("SkidSteer/CourseFollowing-v0", num_envs=8,
                              vectorization_mode="vector_entry_point", course="random")

Each vehicle has a PyBullet world of its own (one client each): N vehicles in one world cost
more per vehicle, not less (measured: ``stepSimulation`` 11 us for one vehicle alone, 21 us per
vehicle with 16 in a world). Every environment keeps its own course, seed, randomisation and
reset, so vehicle ``i`` of ``reset(seed=s)`` drives exactly (bit for bit) the trajectory of a
single environment reset with ``seed=s + i``, as Gymnasium's ``SyncVectorEnv`` seeds them.

Environment options pass through as keyword arguments (``course``, ``max_distance``, ...);
``autoreset_mode`` is one of Gymnasium's modes (``metadata["autoreset_mode"]``):

* ``NEXT_STEP`` (default, as Gymnasium's vector environments): the step after an episode's
  end resets that environment (its action is ignored, reward 0, the reset's info);
* ``SAME_STEP``: the ending step resets it at once; the last observation and info are in
  ``info["final_obs"]`` and ``info["final_info"]`` (masked by ``info["_final_obs"]``);
* ``DISABLED``: the caller resets ended environments with ``reset(options={"reset_mask":
  mask})``.

Infos are Gymnasium's dict of arrays, each key ``k`` with its mask ``_k``. ``call``,
``get_attr`` and ``set_attr`` reach every environment (e.g. ``call("set_difficulty", 0.5)``,
a curriculum's hook). :meth:`CourseFollowingVectorEnv.step_envs` and
:meth:`~CourseFollowingVectorEnv.reset_envs` are the batch itself, the one place where the
vehicles are stepped and reset; ``skidsteer_env.envs.sb3_vector`` drives them directly for
stable-baselines3. An exception in an environment carries its index (``env_index``, and a
note on the exception).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from skidsteer_env.envs.course_following import CourseFollowingEnv
from skidsteer_env.errors import ConfigError

Wrapper = Callable[[gym.Env], gym.Env]
StepResult = tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, list[dict[str, Any]]]


def tag_env_index(exc: BaseException, index: int) -> None:
    """Mark ``exc`` as raised by environment ``index`` (``exc.env_index`` and a note), once:
    the innermost batch knows the index, outer ones keep it."""
    if getattr(exc, "env_index", None) is None:
        exc.env_index = index
        exc.add_note(f"(in environment {index} of the vector environment)")


class CourseFollowingVectorEnv(VectorEnv):
    """``num_envs`` CourseFollowing environments in this process (see the module docs).

    ``wrappers``: applied to each environment in order (e.g. SB3's ``Monitor``); they see
    every step and reset of their environment."""

    def __init__(
        self,
        num_envs: int = 1,
        autoreset_mode: str | AutoresetMode = AutoresetMode.NEXT_STEP,
        render_mode: str | None = None,
        wrappers: Sequence[Wrapper] = (),
        **kwargs: Any,
    ) -> None:
        if isinstance(num_envs, bool) or not isinstance(num_envs, int) or num_envs < 1:
            raise ConfigError("SkidSteer/CourseFollowing-v0", "num_envs", repr(num_envs),
                              "a whole number >= 1")  # fmt: skip
        self.autoreset_mode = _autoreset_mode(autoreset_mode)
        kwargs.pop("max_episode_steps", None)  # the registration's None: episodes end by time
        self.envs: list[gym.Env] = []
        try:
            for i in range(num_envs):
                self.envs.append(_made(i, render_mode, wrappers, kwargs))
        except BaseException:
            self.close_extras()
            raise
        first = self.envs[0]
        self.num_envs = num_envs
        self.metadata = dict(first.metadata, autoreset_mode=self.autoreset_mode)
        self.render_mode = render_mode
        self.single_observation_space = first.observation_space
        self.single_action_space = first.action_space
        self.observation_space = batch_space(first.observation_space, num_envs)
        self.action_space = batch_space(first.action_space, num_envs)
        self._ended = np.zeros(num_envs, dtype=bool)  # the last step ended the episode
        self._obs = np.zeros(self.observation_space.shape, np.float32)  # the last returned

    # ------------------------------------------------------------------ the batch
    def step_envs(self, actions: np.ndarray, indices: Sequence[int] | None = None) -> StepResult:
        """Step the environments ``indices`` (default all) with their rows of ``actions``
        (one row per environment stepped): observations (n, obs), rewards, terminated and
        truncated (n,) and the n info dicts, in the order of ``indices``."""
        indices = range(self.num_envs) if indices is None else indices
        obs, rewards, terminated, truncated, infos = [], [], [], [], []
        for row, i in enumerate(indices):
            try:
                o, r, te, tr, info = self.envs[i].step(actions[row])
            except Exception as exc:
                tag_env_index(exc, i)
                raise
            obs.append(o)
            rewards.append(r)
            terminated.append(te)
            truncated.append(tr)
            infos.append(info)
        flags = np.array(terminated, dtype=bool), np.array(truncated, dtype=bool)
        return np.stack(obs), np.array(rewards, dtype=np.float64), *flags, infos

    def reset_envs(
        self,
        indices: Sequence[int],
        seeds: Sequence[int | None],
        options: dict[str, Any] | None = None,
    ) -> tuple[list[np.ndarray], list[dict[str, Any]]]:
        """Reset the environments ``indices`` with their ``seeds``: observations and infos."""
        obs, infos = [], []
        for i, seed in zip(indices, seeds, strict=True):
            try:
                o, info = self.envs[i].reset(seed=seed, options=options)
            except Exception as exc:
                tag_env_index(exc, i)
                raise
            obs.append(o)
            infos.append(info)
        self._ended[list(indices)] = False
        return obs, infos

    # ------------------------------------------------------------------ Gymnasium's API
    def reset(
        self,
        *,
        seed: int | Sequence[int | None] | None = None,
        options: dict[str, Any] | None = None,
    ) -> tuple[np.ndarray, dict[str, Any]]:
        """Reset every environment (or those of ``options["reset_mask"]``); ``seed``: an int
        ``s`` seeds environment ``i`` with ``s + i``, a list one seed per environment."""
        seeds = self.seeds(seed)
        options = dict(options) if options else None
        mask = np.ones(self.num_envs, dtype=bool)
        if options is not None and "reset_mask" in options:
            mask = _checked_mask(options.pop("reset_mask"), self.num_envs)
        indices = np.flatnonzero(mask).tolist()
        obs, infos = self.reset_envs(indices, [seeds[i] for i in indices], options or None)
        every: list[dict[str, Any]] = [{} for _ in range(self.num_envs)]
        for i, info in zip(indices, infos, strict=True):
            every[i] = info
        if obs:
            self._obs[indices] = np.stack(obs)
        return self._obs.copy(), batched_info(every)

    def seeds(self, seed: int | Sequence[int | None] | None) -> list[int | None]:
        """One seed per environment: None, ``s + i`` for an int ``s``, or the list given."""
        if seed is None:
            return [None] * self.num_envs
        if isinstance(seed, int | np.integer):
            return [int(seed) + i for i in range(self.num_envs)]
        seeds = list(seed)
        if len(seeds) != self.num_envs:
            raise ValueError(f"{len(seeds)} seeds for {self.num_envs} environments")
        return seeds

    def step(self, actions: np.ndarray):
        """One step of every environment, with Gymnasium's autoreset of ``autoreset_mode``."""
        actions = np.asarray(actions)
        if self.autoreset_mode == AutoresetMode.DISABLED and self._ended.any():
            ended = np.flatnonzero(self._ended).tolist()
            raise RuntimeError(f"environments {ended} ended: reset them (reset_mask) first")
        reset_now = self._ended.copy() if self.autoreset_mode == AutoresetMode.NEXT_STEP else None
        stepping = np.flatnonzero(~reset_now) if reset_now is not None else np.arange(self.num_envs)
        obs = np.empty((self.num_envs, *self.single_observation_space.shape), np.float32)
        rewards = np.zeros(self.num_envs)
        terminated = np.zeros(self.num_envs, dtype=bool)
        truncated = np.zeros(self.num_envs, dtype=bool)
        infos: list[dict[str, Any]] = [{} for _ in range(self.num_envs)]
        if len(stepping):
            o, r, te, tr, step_infos = self.step_envs(actions[stepping], stepping.tolist())
            obs[stepping], rewards[stepping], terminated[stepping], truncated[stepping] = (
                o,
                r,
                te,
                tr,
            )
            for i, info in zip(stepping, step_infos, strict=True):
                infos[i] = info
        ended = terminated | truncated
        if reset_now is not None and reset_now.any():
            self._reset_into(np.flatnonzero(reset_now).tolist(), obs, infos)
        if self.autoreset_mode == AutoresetMode.SAME_STEP and ended.any():
            done = np.flatnonzero(ended).tolist()
            finals = {i: {"final_obs": obs[i].copy(), "final_info": infos[i]} for i in done}
            self._reset_into(done, obs, infos)
            for i in done:
                infos[i] = finals[i] | infos[i]
            ended[:] = False
        self._ended = ended
        self._obs = obs
        return obs.copy(), rewards, terminated, truncated, batched_info(infos)

    def _reset_into(self, indices: list[int], obs: np.ndarray, infos: list[dict]) -> None:
        """Reset ``indices`` (no seed: their generators go on) into ``obs`` and ``infos``."""
        reset_obs, reset_infos = self.reset_envs(indices, [None] * len(indices))
        for i, o, info in zip(indices, reset_obs, reset_infos, strict=True):
            obs[i], infos[i] = o, info

    def render(self) -> tuple[Any, ...]:
        return tuple(env.render() for env in self.envs)

    def call(self, name: str, *args: Any, **kwargs: Any) -> tuple[Any, ...]:
        """``name(*args, **kwargs)`` of every environment (or its value, if not callable)."""
        return tuple(self.call_at(range(self.num_envs), name, *args, **kwargs))

    def call_at(self, indices: Sequence[int], name: str, *args: Any, **kwargs: Any) -> list[Any]:
        """:meth:`call` for the environments ``indices`` only."""
        out = []
        for i in indices:
            value = self.envs[i].get_wrapper_attr(name)
            out.append(value(*args, **kwargs) if callable(value) else value)
        return out

    def get_attr(self, name: str) -> tuple[Any, ...]:
        return tuple(env.get_wrapper_attr(name) for env in self.envs)

    def set_attr(self, name: str, values: Any) -> None:
        """Set ``name`` in every environment: one value each (list or tuple), or one for all."""
        if not isinstance(values, list | tuple):
            values = [values] * self.num_envs
        if len(values) != self.num_envs:
            raise ValueError(f"{len(values)} values for {self.num_envs} environments")
        for env, value in zip(self.envs, values, strict=True):
            env.set_wrapper_attr(name, value)

    def close_extras(self, **kwargs: Any) -> None:
        for env in getattr(self, "envs", []):
            env.close()


def batched_info(infos: Sequence[dict[str, Any]]) -> dict[str, Any]:
    """One info dict per environment as Gymnasium's dict of arrays: each key's values in an
    array (dtype of its first value: a number's type, an array's dtype, else object; nested
    dicts batched alike), its mask under ``_key``. The same result as
    ``VectorEnv._add_info`` applied environment by environment, in one pass per key."""
    n, out = len(infos), {}
    for key in dict.fromkeys(k for info in infos for k in info):
        present = [key in info for info in infos]
        rows = range(n) if all(present) else [i for i in range(n) if present[i]]
        first = infos[rows[0]][key]
        if isinstance(first, dict) and key != "final_obs":
            out[key] = batched_info([info.get(key, {}) for info in infos])
        else:
            out[key] = _column([infos[i][key] for i in rows], rows, first, n, key == "final_obs")
        out[f"_{key}"] = np.array(present, dtype=bool)
    return out


def _column(values: list[Any], rows: Sequence[int], first: Any, n: int,
            objects: bool) -> np.ndarray:  # fmt: skip
    """``values`` at ``rows`` of an array of ``n`` (see :func:`batched_info` for the dtype)."""
    if not objects and (type(first) in (int, float, bool) or isinstance(first, np.number)):
        dtype, shape = type(first), (n,)
    elif not objects and isinstance(first, np.ndarray):
        dtype, shape = first.dtype, (n, *first.shape)
    else:
        array = np.full(n, None, dtype=object)
        for i, value in zip(rows, values, strict=True):
            array[i] = value
        return array
    if len(rows) == n:
        return np.array(values, dtype=dtype)
    array = np.zeros(shape, dtype=dtype)
    array[list(rows)] = values
    return array


def _made(index: int, render_mode: str | None, wrappers: Sequence[Wrapper],
          kwargs: dict[str, Any]) -> gym.Env:  # fmt: skip
    """Environment ``index``, wrapped; an exception carries its index."""
    try:
        env: gym.Env = CourseFollowingEnv(render_mode=render_mode, **kwargs)
        for wrap in wrappers:
            env = wrap(env)
    except Exception as exc:
        tag_env_index(exc, index)
        raise
    return env


def _autoreset_mode(mode: str | AutoresetMode) -> AutoresetMode:
    """``mode`` as an AutoresetMode (a ConfigError naming the allowed ones otherwise)."""
    try:
        return mode if isinstance(mode, AutoresetMode) else AutoresetMode(mode)
    except ValueError:
        allowed = ", ".join(m.value for m in AutoresetMode)
        raise ConfigError("SkidSteer/CourseFollowing-v0", "autoreset_mode", repr(mode),
                          allowed) from None  # fmt: skip


def _checked_mask(mask: Any, n: int) -> np.ndarray:
    """``options["reset_mask"]``: a bool array of shape (n,) with a True in it."""
    if not isinstance(mask, np.ndarray) or mask.dtype != np.bool_ or mask.shape != (n,):
        raise ValueError(f'options["reset_mask"] must be a numpy bool array of shape ({n},)')
    if not mask.any():
        raise ValueError('options["reset_mask"] has no True entry: nothing to reset')
    return mask
