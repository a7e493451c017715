"""A stable-baselines3 ``SubprocVecEnv`` whose worker failures name the environment and the cause.

With SB3's own ``SubprocVecEnv``, an exception in a worker (a ``ValueError`` for a non-finite
action, a ``ConfigError`` for a bad option, ...) ends the worker process: the parent sees a bare
``EOFError`` on its pipe, and the worker's traceback is only in its stderr.
:class:`CheckedSubprocVecEnv` runs SB3's worker loop inside a guard that sends the exception
back through the pipe before the worker exits; the parent raises :class:`VecEnvWorkerError`
naming the environment (its index and the label given for it) and the cause, with the worker's
traceback, and reaps the dead worker. A worker killed outright (a signal) is reported with its
exit code. Use it as SB3's::

    from skidsteer_env.envs.vector import CheckedSubprocVecEnv
    venv = CheckedSubprocVecEnv([make_env(k) for k in range(4)], labels=["course=random"] * 4)

Needs stable-baselines3 (the ``train`` extra).
"""

from __future__ import annotations

import contextlib
import multiprocessing as mp
import signal
import traceback
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import gymnasium as gym
from stable_baselines3.common.vec_env import SubprocVecEnv
from stable_baselines3.common.vec_env.base_vec_env import CloudpickleWrapper, VecEnv
from stable_baselines3.common.vec_env.subproc_vec_env import _worker as _sb3_worker

JOIN_TIMEOUT_S = 5.0


class VecEnvWorkerError(RuntimeError):
    """An environment of a :class:`CheckedSubprocVecEnv` failed in its worker process."""

    def __init__(self, index: int, label: str, cause: str, worker_traceback: str = "") -> None:
        self.index, self.label, self.cause = index, label, cause
        self.worker_traceback = worker_traceback
        text = f"environment {index} ({label}) failed in its worker process: {cause}"
        if worker_traceback:
            text += f"\n--- worker traceback ---\n{worker_traceback.rstrip()}"
        super().__init__(text)


@dataclass
class _Failure:
    """What a worker sends back before it exits on an exception."""

    cause: str
    worker_traceback: str
    index: int | None = None  # the failed environment's place in its worker, when known


def _guarded_worker(remote: Any, parent_remote: Any, env_fn: CloudpickleWrapper) -> None:
    """SB3's worker loop; an exception from it (or from making the environment) is sent to the
    parent as a :class:`_Failure` before the process ends."""
    try:
        _sb3_worker(remote, parent_remote, env_fn)
    except Exception as exc:
        with contextlib.suppress(Exception):
            remote.send(_Failure(f"{type(exc).__name__}: {exc}", traceback.format_exc()))


class _CheckedRemote:
    """The parent's end of a worker pipe: ``recv`` raises VecEnvWorkerError for a failure.
    ``indices`` and ``labels``: the worker's environments (their indices in the vector
    environment and their labels), one for an SB3 worker, several for a vector worker."""

    def __init__(self, remote: Any, process: Any, indices: Sequence[int],
                 labels: Sequence[str]) -> None:  # fmt: skip
        self.remote, self.process = remote, process
        self.indices, self.labels = list(indices), list(labels)

    def send(self, message: Any) -> None:
        try:
            self.remote.send(message)
        except (BrokenPipeError, EOFError, OSError):
            self._died()

    def recv(self) -> Any:
        try:
            message = self.remote.recv()
        except (EOFError, ConnectionResetError, OSError):
            self._died()
        if isinstance(message, _Failure):
            self._raise(message)
        return message

    def close(self) -> None:
        self.remote.close()

    def _died(self) -> None:
        """The worker is gone: raise the failure it sent before exiting, or its exit code."""
        with contextlib.suppress(EOFError, OSError):
            if self.remote.poll():
                message = self.remote.recv()
                if isinstance(message, _Failure):
                    self._raise(message)
        self.process.join(JOIN_TIMEOUT_S)
        code = self.process.exitcode
        how = f"exit code {code}"
        if code is not None and code < 0:
            how = f"killed by signal {signal.Signals(-code).name}"
        label = self.labels[0]
        if len(self.indices) > 1:
            label += f"; the worker of environments {self.indices[0]}-{self.indices[-1]}"
        raise VecEnvWorkerError(self.indices[0], label, f"the worker died without a reply ({how})")

    def _raise(self, failure: _Failure) -> None:
        """Raise ``failure`` as a VecEnvWorkerError naming its environment (the worker's first
        when the failure does not say which), the worker reaped."""
        self.process.join(JOIN_TIMEOUT_S)
        k = failure.index if failure.index is not None and failure.index < len(self.indices) else 0
        raise VecEnvWorkerError(
            self.indices[k], self.labels[k], failure.cause, failure.worker_traceback
        )


class CheckedSubprocVecEnv(SubprocVecEnv):
    """SB3's ``SubprocVecEnv`` (same arguments, plus ``labels``: a text per environment for error
    messages, default its index) whose worker failures raise :class:`VecEnvWorkerError`."""

    def __init__(
        self,
        env_fns: list[Callable[[], gym.Env]],
        start_method: str | None = None,
        labels: Sequence[str] | None = None,
    ) -> None:
        ctx = worker_context(start_method)
        labels = list(labels) if labels is not None else [f"env {k}" for k in range(len(env_fns))]
        if len(labels) != len(env_fns):
            raise ValueError(f"{len(labels)} labels for {len(env_fns)} environments")
        self.waiting, self.closed = False, False
        self.remotes, self.processes = [], []
        for index, fn in enumerate(env_fns):
            remote = start_worker(ctx, _guarded_worker, fn, [index], [labels[index]])
            self.processes.append(remote.process)
            self.remotes.append(remote)
        try:  # SB3 asks the first worker for the spaces, then every one for its render mode
            self.remotes[0].send(("get_spaces", None))
            observation_space, action_space = self.remotes[0].recv()
            VecEnv.__init__(self, len(env_fns), observation_space, action_space)
        except VecEnvWorkerError:
            self.close()
            raise

    def step_wait(self):
        try:
            return super().step_wait()
        except VecEnvWorkerError:
            self.waiting = False
            self.close()
            raise

    def close(self) -> None:
        """Close every worker, the live ones politely and the dead ones reaped."""
        if not self.closed:
            close_workers(self.remotes, self.processes, self.waiting)
            self.closed = True


def worker_context(start_method: str | None = None) -> Any:
    """The multiprocessing context of the workers: ``start_method``, by default forkserver
    where the platform has it (a fresh interpreter without the parent's threads), else spawn."""
    if start_method is None:
        start_method = "forkserver" if "forkserver" in mp.get_all_start_methods() else "spawn"
    return mp.get_context(start_method)


def start_worker(ctx: Any, target: Callable, payload: Any, indices: Sequence[int],
                 labels: Sequence[str]) -> _CheckedRemote:  # fmt: skip
    """Start ``target(worker_end, parent_end, CloudpickleWrapper(payload))`` in a daemon
    process (no orphan workers if the parent dies); its checked remote for ``indices``."""
    parent_end, worker_end = ctx.Pipe()
    process = ctx.Process(
        target=target, args=(worker_end, parent_end, CloudpickleWrapper(payload)), daemon=True
    )
    process.start()
    worker_end.close()
    return _CheckedRemote(parent_end, process, indices, labels)


def close_workers(remotes: Sequence[_CheckedRemote], processes: Sequence[Any],
                  waiting: bool) -> None:  # fmt: skip
    """Close the workers, the live ones politely (their pending reply read first when
    ``waiting``) and the dead or stuck ones reaped."""
    for remote, process in zip(remotes, processes, strict=True):
        if process.is_alive():
            with contextlib.suppress(VecEnvWorkerError, OSError):
                if waiting:
                    remote.recv()
                remote.send(("close", None))
    for process in processes:
        process.join(JOIN_TIMEOUT_S)
        if process.is_alive():
            process.terminate()
            process.join(JOIN_TIMEOUT_S)
    for remote in remotes:
        remote.close()
