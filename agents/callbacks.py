"""``train.py``'s stable-baselines3 callbacks: the evaluation that keeps the training
environment's observation statistics, the statistics saved beside each new best model, and a
progress bar. Imported only once the ``train`` extra is known to be installed."""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Any

from stable_baselines3.common.callbacks import BaseCallback, EvalCallback

from skidsteer_env.io import atomic_path


class SyncedEvaluation(EvalCallback):
    """SB3's EvalCallback that copies the training environment's observation statistics
    (``train_env.obs_rms``, a VecNormalize) to the evaluation environment before each
    evaluation (``normalize``: whether there are statistics)."""

    def __init__(self, eval_env: Any, train_env: Any, normalize: bool, **kwargs: Any) -> None:
        super().__init__(eval_env, **kwargs)
        self.train_env, self.normalize = train_env, normalize

    def _on_step(self) -> bool:
        if self.normalize and self.n_calls % self.eval_freq == 0:
            self.eval_env.obs_rms = self.train_env.obs_rms
        return super()._on_step()


class SaveBestStats(BaseCallback):
    """On a new best model: the statistics it was evaluated with, saved beside it
    (``best_model_vecnormalize.pkl``, atomically)."""

    def __init__(self, train_env: Any, out: Path) -> None:
        super().__init__()
        self.train_env, self.out = train_env, out

    def _on_step(self) -> bool:
        with atomic_path(self.out / "best_model_vecnormalize.pkl") as tmp:
            self.train_env.save(str(tmp))
        return True


class Progress(BaseCallback):
    """A tqdm bar (stderr) advanced by the environment steps taken, up to ``total``."""

    def __init__(self, total: int) -> None:
        super().__init__()
        self.total = total

    def _on_training_start(self) -> None:
        from tqdm import tqdm

        self.bar = tqdm(total=self.total, unit="step", file=sys.stderr, dynamic_ncols=True)
        self.start = self.num_timesteps

    def _on_step(self) -> bool:
        self.bar.update(min(self.num_timesteps - self.start, self.total) - self.bar.n)
        return True

    def _on_training_end(self) -> None:
        self.bar.close()
