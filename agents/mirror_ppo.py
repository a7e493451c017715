"""PPO that keeps a left-right symmetric policy: after each PPO update, passes of a symmetry
step over the rollout's states (``train.py``'s ``mirror_passes``).

The vehicle and the course-following task are symmetric about the vehicle's x-z plane
(``CourseFollowingEnv.mirror_maps``), so the best policy is too: its mean action in the mirror
image of a state is the mirror image of its mean action there. A clone fitted with mirrored
labels is symmetric (``agents.imitation``), and PPO's updates owe it nothing: its gradient
follows the states the rollout happened to see, on one side more than the other. Yu, Turk and
Liu (2018, "Learning Symmetric and Low-Energy Locomotion", ACM TOG 37(4)) add the mirror
symmetry loss ``|mu(s) - M_a mu(M_o s)|^2`` to the policy-gradient objective. Here it is a step
of its own after the PPO update (its own Adam at PPO's learning rate, minibatches of PPO's
size), which leaves SB3's PPO loss as it is; ``train/mirror_loss`` in the log is its mean before
the step, in squared units of the action.

Observations in the rollout buffer are normalised (VecNormalize): they are mirrored as raw
observations and normalised again, since the normalisation's statistics need not be symmetric.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from stable_baselines3 import PPO

Mirror = tuple[np.ndarray, np.ndarray, np.ndarray]  # CourseFollowingEnv.mirror_maps()


class MirrorPPO(PPO):
    """:class:`~stable_baselines3.PPO` plus ``mirror_passes`` symmetry passes after each update
    (see the module docstring); ``mirror_maps``: the environment's ``mirror_maps()``."""

    def __init__(self, *args: Any, mirror_maps: Mirror | None = None, mirror_passes: int = 1,
                 **kwargs: Any) -> None:  # fmt: skip
        self.mirror_maps = mirror_maps
        self.mirror_passes = mirror_passes
        self._mirror_optimizer = None
        super().__init__(*args, **kwargs)

    def _excluded_save_params(self) -> list[str]:
        return [*super()._excluded_save_params(), "mirror_maps", "_mirror_optimizer"]

    def train(self) -> None:
        super().train()
        if self.mirror_maps is not None and self.mirror_passes > 0:
            self.logger.record("train/mirror_loss", self.symmetrise(self._rollout_states()))

    def _rollout_states(self) -> np.ndarray:
        """The rollout's observations as the policy sees them, (n, obs)."""
        obs = self.rollout_buffer.observations
        return obs.reshape(-1, obs.shape[-1])

    def mirrored(self, obs: np.ndarray) -> np.ndarray:
        """The mirror images of normalised observations (n, obs), normalised again."""
        perm, sign, _ = self.mirror_maps
        norm = self.get_vec_normalize_env()
        raw = norm.unnormalize_obs(obs) if norm is not None else obs
        image = raw[:, perm] * sign
        return (norm.normalize_obs(image) if norm is not None else image).astype(np.float32)

    def mirror_loss(self, obs: Any, image: Any) -> Any:
        """Mean squared difference of the mean action and the mirrored mean action of the
        mirror images (torch tensors of normalised states, (n, obs) each)."""
        import torch

        action_perm = torch.as_tensor(self.mirror_maps[2])
        mean = self.policy.get_distribution(obs).distribution.mean
        mirrored = self.policy.get_distribution(image).distribution.mean[:, action_perm]
        return torch.nn.functional.mse_loss(mean, mirrored)

    def symmetrise(self, obs: np.ndarray) -> float:
        """``mirror_passes`` passes of the symmetry step over the normalised states ``obs``;
        returns the mirror loss before the first."""
        import torch

        policy = self.policy
        params = [*policy.mlp_extractor.policy_net.parameters(), *policy.action_net.parameters()]
        if self._mirror_optimizer is None:
            self._mirror_optimizer = torch.optim.Adam(params, lr=self.learning_rate_now())
        for group in self._mirror_optimizer.param_groups:
            group["lr"] = self.learning_rate_now()
        x = torch.as_tensor(obs, dtype=torch.float32)
        xm = torch.as_tensor(self.mirrored(obs))
        with torch.no_grad():
            before = float(self.mirror_loss(x, xm))
        rng = np.random.default_rng(self.num_timesteps)
        for _ in range(self.mirror_passes):
            for idx in np.array_split(rng.permutation(len(x)), max(1, len(x) // self.batch_size)):
                loss = self.mirror_loss(x[idx], xm[idx])
                self._mirror_optimizer.zero_grad()
                loss.backward()
                torch.nn.utils.clip_grad_norm_(params, self.max_grad_norm)
                self._mirror_optimizer.step()
        return before

    def learning_rate_now(self) -> float:
        """PPO's learning rate at the current progress."""
        return float(self.lr_schedule(self._current_progress_remaining))
