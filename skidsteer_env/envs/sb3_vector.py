"""stable-baselines3 ``VecEnv``s over the native vector environment: N vehicles per process, P
processes.

* :class:`SB3VecEnv`: a :class:`~skidsteer_env.envs.vector_env.CourseFollowingVectorEnv` of N
  environments in this process, with SB3's semantics: an ended episode is reset in the same
  step, its last observation in ``info["terminal_observation"]`` and ``info["TimeLimit.truncated"]``
  set for a time limit; a list of info dicts; ``env_method``, ``get_attr``, ``set_attr``,
  ``seed`` and ``env_is_wrapped`` reach the environments (through their wrappers).
* :class:`ProcessVecEnv`: P worker processes, each holding an :class:`SB3VecEnv` of its share of
  the environments; a step is one pipe round trip per worker for all its vehicles (the round
  trip, ~0.3 ms, then counts once per N vehicles, not once per vehicle). A worker's failure
  raises :class:`~skidsteer_env.envs.vector.VecEnvWorkerError` naming the environment (its
  index in the whole vector environment and its label) and the cause, as
  ``CheckedSubprocVecEnv`` does.
* :func:`make_vec_env`: either of them for ``n_envs`` environments over ``processes``.

``seeds`` (one per environment): each environment is reset with its seed when made, as
``train.py``'s workers always were; SB3's first ``reset()`` then goes on from there. Environment
``k`` drives the same episodes whichever layout holds it.

Needs stable-baselines3 (the ``train`` extra).
"""

from __future__ import annotations

import contextlib
import traceback
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium.vector import AutoresetMode
from stable_baselines3.common.env_util import is_wrapped
from stable_baselines3.common.vec_env.base_vec_env import VecEnv, VecEnvIndices

from skidsteer_env.envs.vector import (
    VecEnvWorkerError,
    _Failure,
    close_workers,
    start_worker,
    worker_context,
)
from skidsteer_env.envs.vector_env import CourseFollowingVectorEnv, Wrapper


@dataclass
class VectorSpec:
    """What a process needs to make its share of the environments (picklable with
    cloudpickle: the wrappers may be closures)."""

    env_kwargs: dict[str, Any]
    num_envs: int = 1
    wrappers: Sequence[Wrapper] = ()
    seeds: Sequence[int | None] | None = None
    options: dict[str, Any] = field(default_factory=dict)  # the vector env's own

    def make(self) -> SB3VecEnv:
        vector = CourseFollowingVectorEnv(
            self.num_envs, AutoresetMode.DISABLED, wrappers=self.wrappers,
            **self.options, **self.env_kwargs,
        )  # fmt: skip
        return SB3VecEnv(vector, seeds=self.seeds)


class SB3VecEnv(VecEnv):
    """SB3's ``VecEnv`` over a :class:`CourseFollowingVectorEnv` (see the module docs); it
    resets ended episodes itself, so ``vector`` should have ``autoreset_mode`` DISABLED."""

    def __init__(self, vector: CourseFollowingVectorEnv,
                 seeds: Sequence[int | None] | None = None) -> None:  # fmt: skip
        self.vector = vector
        n = vector.num_envs
        super().__init__(n, vector.single_observation_space, vector.single_action_space)
        self._actions: np.ndarray | None = None
        self._obs = np.zeros((n, *self.observation_space.shape), np.float32)
        if seeds is not None:
            self.vector.reset_envs(range(n), vector.seeds(list(seeds)))

    def reset(self) -> np.ndarray:
        for i in range(self.num_envs):
            obs, infos = self.vector.reset_envs([i], [self._seeds[i]], self._options[i] or None)
            self._obs[i], self.reset_infos[i] = obs[0], infos[0]
        self._reset_seeds()
        self._reset_options()
        return self._obs.copy()

    def step_async(self, actions: np.ndarray) -> None:
        self._actions = np.asarray(actions)

    def step_wait(self):
        obs, rewards, terminated, truncated, infos = self.vector.step_envs(self._actions)
        dones = terminated | truncated
        for i, info in enumerate(infos):
            info["TimeLimit.truncated"] = bool(truncated[i] and not terminated[i])
        ended = np.flatnonzero(dones).tolist()
        if ended:
            first, reset_infos = self.vector.reset_envs(ended, [None] * len(ended))
            for i, o, reset_info in zip(ended, first, reset_infos, strict=True):
                infos[i]["terminal_observation"] = obs[i].copy()
                obs[i], self.reset_infos[i] = o, reset_info
        self._obs = obs
        return obs.copy(), rewards.astype(np.float32), dones, infos

    def close(self) -> None:
        self.vector.close()

    def get_images(self) -> Sequence[np.ndarray | None]:
        return list(self.vector.render())

    def get_attr(self, attr_name: str, indices: VecEnvIndices = None) -> list[Any]:
        return [self.vector.envs[i].get_wrapper_attr(attr_name) for i in self._get_indices(indices)]

    def set_attr(self, attr_name: str, value: Any, indices: VecEnvIndices = None) -> None:
        for i in self._get_indices(indices):
            self.vector.envs[i].set_wrapper_attr(attr_name, value)

    def env_method(self, method_name: str, *method_args: Any, indices: VecEnvIndices = None,
                   **method_kwargs: Any) -> list[Any]:  # fmt: skip
        indices = list(self._get_indices(indices))
        return self.vector.call_at(indices, method_name, *method_args, **method_kwargs)

    def env_is_wrapped(self, wrapper_class: type[gym.Wrapper],
                       indices: VecEnvIndices = None) -> list[bool]:  # fmt: skip
        return [is_wrapped(self.vector.envs[i], wrapper_class) for i in self._get_indices(indices)]


def _vector_worker(remote: Any, parent_remote: Any, spec_wrapper: Any) -> None:
    """A worker's loop: its :class:`SB3VecEnv` answers the parent's commands. An exception is
    sent back as a failure (with the environment's place, when known) before the process ends."""
    parent_remote.close()
    try:
        venv = spec_wrapper.var.make()
        while True:
            cmd, data = remote.recv()
            if cmd == "close":
                venv.close()
                remote.close()
                return
            remote.send(_answer(venv, cmd, data))
    except (EOFError, KeyboardInterrupt):
        return
    except Exception as exc:
        failure = _Failure(f"{type(exc).__name__}: {exc}", traceback.format_exc(),
                           getattr(exc, "env_index", None))  # fmt: skip
        with contextlib.suppress(Exception):
            remote.send(failure)


def _answer(venv: SB3VecEnv, cmd: str, data: Any) -> Any:
    """The reply of a worker's :class:`SB3VecEnv` to one command of :class:`ProcessVecEnv`."""
    if cmd == "step":
        venv.step_async(data)
        return (*venv.step_wait(), venv.reset_infos)
    if cmd == "reset":
        venv._seeds, venv._options = data
        return venv.reset(), venv.reset_infos
    if cmd == "get_spaces":
        return venv.observation_space, venv.action_space
    if cmd == "env_method":
        name, args, kwargs, indices = data
        return venv.env_method(name, *args, indices=indices, **kwargs)
    if cmd == "get_attr":
        return venv.get_attr(data[0], data[1])
    if cmd == "set_attr":
        venv.set_attr(*data)
        return [None] * len(data[2])
    if cmd == "is_wrapped":
        return venv.env_is_wrapped(*data)
    if cmd == "get_images":
        return venv.get_images()
    raise NotImplementedError(f"{cmd!r} is not a command of the vector worker")


class ProcessVecEnv(VecEnv):
    """P worker processes of an :class:`SB3VecEnv` each (see the module docs). ``specs``: one
    :class:`VectorSpec` per worker; ``labels``: a text per environment for error messages."""

    def __init__(self, specs: Sequence[VectorSpec], labels: Sequence[str] | None = None,
                 start_method: str | None = None) -> None:  # fmt: skip
        sizes = [spec.num_envs for spec in specs]
        n = sum(sizes)
        labels = list(labels) if labels is not None else [f"env {k}" for k in range(n)]
        if len(labels) != n:
            raise ValueError(f"{len(labels)} labels for {n} environments")
        self.offsets = np.cumsum([0, *sizes]).tolist()
        ctx = worker_context(start_method)
        self.waiting, self.closed = False, False
        self.remotes = []
        for w, spec in enumerate(specs):
            own = range(self.offsets[w], self.offsets[w + 1])
            self.remotes.append(start_worker(ctx, _vector_worker, spec, own,
                                             [labels[k] for k in own]))  # fmt: skip
        self.processes = [remote.process for remote in self.remotes]
        try:
            self.remotes[0].send(("get_spaces", None))
            observation_space, action_space = self.remotes[0].recv()
        except VecEnvWorkerError:
            self.close()
            raise
        super().__init__(n, observation_space, action_space)  # asks every worker (render_mode)

    def _call(self, messages: Sequence[tuple[int, Any]]) -> list[Any]:
        """Send ``(worker, message)`` pairs, then collect the replies in the same order; a
        worker's failure closes every worker and raises its VecEnvWorkerError."""
        try:
            for w, message in messages:
                self.remotes[w].send(message)
            self.waiting = True
            replies = [self.remotes[w].recv() for w, _ in messages]
            self.waiting = False
        except VecEnvWorkerError:
            self.waiting = False
            self.close()
            raise
        return replies

    def _share(self, w: int, values: Sequence[Any]) -> list[Any]:
        return list(values[self.offsets[w] : self.offsets[w + 1]])

    def reset(self) -> np.ndarray:
        workers = range(len(self.remotes))
        msgs = [(w, ("reset", (self._share(w, self._seeds), self._share(w, self._options))))
                for w in workers]  # fmt: skip
        replies = self._call(msgs)
        self.reset_infos = [info for _, infos in replies for info in infos]
        self._reset_seeds()
        self._reset_options()
        return np.concatenate([obs for obs, _ in replies])

    def step_async(self, actions: np.ndarray) -> None:
        self._actions = np.asarray(actions)

    def step_wait(self):
        msgs = [(w, ("step", self._actions[self.offsets[w] : self.offsets[w + 1]]))
                for w in range(len(self.remotes))]  # fmt: skip
        replies = self._call(msgs)
        obs, rewards, dones, infos, reset_infos = zip(*replies, strict=True)
        self.reset_infos = [info for part in reset_infos for info in part]
        infos_all = [info for part in infos for info in part]
        return np.concatenate(obs), np.concatenate(rewards), np.concatenate(dones), infos_all

    def _by_worker(self, indices: VecEnvIndices) -> dict[int, list[int]]:
        """The local indices in each worker of the environments ``indices``."""
        out: dict[int, list[int]] = {}
        for k in self._get_indices(indices):
            w = int(np.searchsorted(self.offsets, k, side="right")) - 1
            out.setdefault(w, []).append(k - self.offsets[w])
        return out

    def _per_env(self, cmd: str, make_data: Callable[[list[int]], Any],
                 indices: VecEnvIndices) -> list[Any]:  # fmt: skip
        groups = self._by_worker(indices)
        replies = self._call([(w, (cmd, make_data(local))) for w, local in groups.items()])
        return [value for reply in replies for value in reply]

    def env_method(self, method_name: str, *method_args: Any, indices: VecEnvIndices = None,
                   **method_kwargs: Any) -> list[Any]:  # fmt: skip
        def data(local: list[int]) -> Any:
            return method_name, method_args, method_kwargs, local

        return self._per_env("env_method", data, indices)

    def get_attr(self, attr_name: str, indices: VecEnvIndices = None) -> list[Any]:
        return self._per_env("get_attr", lambda local: (attr_name, local), indices)

    def set_attr(self, attr_name: str, value: Any, indices: VecEnvIndices = None) -> None:
        self._per_env("set_attr", lambda local: (attr_name, value, local), indices)

    def env_is_wrapped(self, wrapper_class: type[gym.Wrapper],
                       indices: VecEnvIndices = None) -> list[bool]:  # fmt: skip
        return self._per_env("is_wrapped", lambda local: (wrapper_class, local), indices)

    def get_images(self) -> Sequence[np.ndarray | None]:
        replies = self._call([(w, ("get_images", None)) for w in range(len(self.remotes))])
        return [image for reply in replies for image in reply]

    def close(self) -> None:
        if not self.closed:
            close_workers(self.remotes, self.processes, self.waiting)
            self.closed = True


def split(n_envs: int, processes: int) -> list[int]:
    """``n_envs`` environments over ``processes`` workers, as even as can be (the first ones
    take one more)."""
    if not 1 <= processes <= n_envs:
        raise ValueError(f"{processes} processes for {n_envs} environments: 1 to {n_envs}")
    share, extra = divmod(n_envs, processes)
    return [share + (w < extra) for w in range(processes)]


def make_vec_env(
    env_kwargs: dict[str, Any],
    n_envs: int,
    processes: int = 1,
    seeds: Sequence[int | None] | None = None,
    wrappers: Sequence[Wrapper] = (),
    labels: Sequence[str] | None = None,
) -> VecEnv:
    """``n_envs`` CourseFollowing environments (options ``env_kwargs``, each wrapped by
    ``wrappers``, reset with its seed in ``seeds`` when made): an :class:`SB3VecEnv` in this
    process for ``processes=1``, else a :class:`ProcessVecEnv` of ``processes`` workers."""
    seeds = list(seeds) if seeds is not None else [None] * n_envs
    if len(seeds) != n_envs:
        raise ValueError(f"{len(seeds)} seeds for {n_envs} environments")
    if processes == 1:
        return VectorSpec(dict(env_kwargs), n_envs, wrappers, seeds).make()
    specs, start = [], 0
    for size in split(n_envs, processes):
        specs.append(VectorSpec(dict(env_kwargs), size, wrappers, seeds[start : start + size]))
        start += size
    return ProcessVecEnv(specs, labels)
