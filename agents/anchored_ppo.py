"""PPO held near an expert: after each PPO update, a behaviour-cloning step on the rollout's
states towards the expert's actions there, its step size decaying update by update
(``train.py``'s ``anchor`` section).

PPO started from a clone of the navigator drifts away from it: its per-step signal for a
centimetre of tracking is below the noise of its advantages (a PPO run from the clone lost
0.07-0.13 of the composite on perryman-a by tracking alone). Rajeswaran
et al. (2018, "Learning Complex Dexterous Manipulation with Deep Reinforcement Learning and
Demonstrations", RSS; DAPG) keep the policy near the demonstrations with a behaviour-cloning
term in the policy-gradient objective whose weight decays as ``lambda0 * lambda1 ** k`` over
the updates ``k``, so RL is free later on to improve on the expert. Here the expert labels the
states the learner visits (as in DAgger: ``agents.imitation.ExpertLabels`` in each worker), and
the cloning term is a step of its own after the PPO update, as the symmetry step of
``agents.mirror_ppo`` is: ``passes`` passes of the mean squared difference between the
policy's mean action and the label, Adam at PPO's learning rate times ``weight * decay ** k``.
Adam's steps do not scale with the loss, so the decay acts on the step size, not on a loss
weight. ``train/anchor_loss`` in the log is the mean before the step (squared units of the
action), ``train/anchor_lr`` its step size.

``smoothness`` adds to the cloning loss that weight times the mean squared change of the mean
action from each rollout state to the next of its episode (Mysore et al. 2021, CAPS; see
``agents.imitation.temporal_change``): the expert's labels say where the action should be, not
how still it should stay, and a policy fitted to them is free to chatter between them, which
under sensor noise costs power. ``train/action_change`` in the log is that mean before the step.
"""

from __future__ import annotations

from collections import deque
from typing import Any, ClassVar

import numpy as np
from pydantic import Field, field_validator
from stable_baselines3.common.vec_env import VecEnvWrapper

from agents.imitation import Fit, check_expert, fit_actor, temporal_change
from agents.mirror_ppo import MirrorPPO
from agents.settings import TrainSection
from skidsteer_env.config.checked import Number, Whole, number_field, whole_field


class AnchorConfig(TrainSection):
    """``train.py``'s ``anchor`` section (see the module docstring)."""

    KEY: ClassVar[str] = "anchor"

    expert: str = Field(
        "navigator", description="a tracker or a saved residual or pure model (ExpertLabels)"
    )
    weight: Number = number_field(
        1.0, 0.0, 100.0, "the cloning step's learning rate over PPO's at the first update",
        lo_open=True,
    )  # fmt: skip
    decay: Number = number_field(0.99, 0.0, 1.0, "its factor per PPO update", lo_open=True)
    passes: Whole = whole_field(1, 1, 100, "over the rollout's states after each update")
    smoothness: Number = number_field(
        0.0, 0.0, 100.0, "weight of the mean squared change of the mean action from a state "
        "to the next in its episode, against the cloning error (CAPS' temporal term)",
    )  # fmt: skip

    @field_validator("expert", mode="before")
    @classmethod
    def _expert(cls, value: Any) -> Any:
        check_expert(value, "anchor.expert")
        return value


class ExpertLabelLog(VecEnvWrapper):
    """Records the workers' ``expert_action()`` for every observation the vector environment
    returns (at reset and after each step), the last ``size + 1`` of them: enough to label a
    rollout of ``size`` steps, whose first state came from the step before it."""

    def __init__(self, venv: Any, size: int) -> None:
        super().__init__(venv)
        self._log: deque[np.ndarray] = deque(maxlen=size + 1)

    def _record(self) -> None:
        self._log.append(np.asarray(self.venv.env_method("expert_action"), dtype=np.float32))

    def reset(self) -> Any:
        obs = self.venv.reset()
        self._record()
        return obs

    def step_wait(self) -> Any:
        result = self.venv.step_wait()
        self._record()
        return result

    def rollout_labels(self, steps: int) -> np.ndarray:
        """The labels of the states of the rollout of ``steps`` steps just collected, (steps,
        workers, act): the states SB3 stored, each one the observation before its step."""
        if len(self._log) < steps + 1:
            raise RuntimeError(f"{len(self._log)} labels recorded, {steps + 1} needed")
        return np.stack(list(self._log)[-(steps + 1) : -1])


class SameDepth(VecEnvWrapper):
    """A wrapper that changes nothing, around the evaluation environment when the training one
    has an :class:`ExpertLabelLog`: SB3's ``sync_envs_normalization`` walks the two wrapper
    stacks level by level and needs them the same depth."""

    def reset(self) -> Any:
        return self.venv.reset()

    def step_wait(self) -> Any:
        return self.venv.step_wait()


class AnchoredPPO(MirrorPPO):
    """:class:`~agents.mirror_ppo.MirrorPPO` plus the cloning step after each update (see the
    module docstring). ``label_log``: the :class:`ExpertLabelLog` inside the training
    environment; ``anchor``: its settings. Saved models load as a plain PPO."""

    def __init__(self, *args: Any, label_log: ExpertLabelLog | None = None,
                 anchor: AnchorConfig | None = None, **kwargs: Any) -> None:  # fmt: skip
        self.label_log = label_log
        self.anchor = anchor or AnchorConfig()
        self.anchor_updates = 0  # saved with the model: a resumed run goes on decaying
        super().__init__(*args, **kwargs)

    def _excluded_save_params(self) -> list[str]:
        return [*super()._excluded_save_params(), "label_log", "anchor"]

    def train(self) -> None:
        super().train()
        if self.label_log is None:
            return
        lr = self.learning_rate_now() * self.anchor.weight * self.anchor.decay**self.anchor_updates
        self.logger.record("train/anchor_loss", self.clone_step(self.rollout_labels(), lr))
        self.logger.record("train/anchor_lr", lr)
        self.anchor_updates += 1

    def rollout_labels(self) -> np.ndarray:
        """The expert's labels in the order of the rollout buffer's observations, (n, act)."""
        labels = self.label_log.rollout_labels(self.n_steps)
        if self.rollout_buffer.generator_ready:  # PPO's update flattened the buffer by worker
            labels = labels.swapaxes(0, 1)
        return labels.reshape(-1, labels.shape[-1])

    def clone_step(self, labels: np.ndarray, learning_rate: float) -> float:
        """``anchor.passes`` passes fitting the mean action on the rollout's states to
        ``labels`` (n, act); returns the mean squared difference before them."""
        import torch

        obs = self._rollout_states()
        successors = self.rollout_successors()
        x = torch.as_tensor(obs)
        with torch.no_grad():
            mean = self.policy.get_distribution(x).distribution.mean
            before = float(torch.nn.functional.mse_loss(mean, torch.as_tensor(labels)))
            change = temporal_change(self.policy, x, np.arange(len(obs)), successors, mean)
        self.logger.record("train/action_change", float(change))
        fit = Fit(self.anchor.passes, learning_rate, self.batch_size)
        fit_actor(self.policy, obs, labels, fit, np.random.default_rng(self.num_timesteps),
                  self.anchor.smoothness, successors)  # fmt: skip
        return before

    def rollout_successors(self) -> np.ndarray:
        """For each row of :meth:`_rollout_states`, the row of the state after it in the same
        worker's episode, -1 after the rollout's last step or an episode's end, (n,)."""
        return successors(self.rollout_buffer.episode_starts, self.rollout_buffer.generator_ready)


def successors(episode_starts: np.ndarray, by_worker: bool) -> np.ndarray:
    """The row of each state's successor in a rollout flattened by step (``by_worker`` False:
    row ``t * workers + w``) or by worker (True: ``w * steps + t``, as PPO's update leaves the
    buffer), -1 where there is none; ``episode_starts`` (steps, workers): 1 where that state
    began an episode (SB3's rollout buffer)."""
    steps, workers = episode_starts.shape
    t, w = np.meshgrid(np.arange(steps), np.arange(workers), indexing="ij")
    row = w * steps + t if by_worker else t * workers + w
    following = np.full((steps, workers), -1)
    goes_on = episode_starts[1:] == 0
    following[:-1][goes_on] = row[1:][goes_on]
    out = np.empty(steps * workers, dtype=np.int64)
    out[row.ravel()] = following.ravel()
    return out
