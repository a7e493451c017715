"""``train.py``'s stable-baselines3 callbacks: the evaluation that keeps the training
environment's observation statistics, the statistics saved beside each new best model, the
selection of each new checkpoint on the benchmark's composite, and a progress bar. Imported
only once the ``train`` extra is known to be installed."""

from __future__ import annotations

import subprocess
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


class SelectOnComposite(BaseCallback):
    """After each checkpoint (every ``every`` calls, as SB3's CheckpointCallback placed before
    it), score the new checkpoint on ``suite``'s composite and keep the best of the run as
    ``selected_model.zip`` (:mod:`skidsteer_env.bench.selection`). The scoring runs in a
    process of its own (its own torch threads and PyBullet worlds); a failure is reported,
    not raised: a long run goes on and ``skidsteer select RUN`` scores the checkpoint later."""

    def __init__(self, out: Path, suite: str, every: int) -> None:
        super().__init__()
        self.out, self.suite, self.every = out, suite, every

    def _on_step(self) -> bool:
        if self.n_calls % self.every == 0:
            checkpoint = self.out / "checkpoints" / f"rl_model_{self.num_timesteps}_steps.zip"
            if checkpoint.is_file():
                command = [sys.executable, "-m", "skidsteer_env.cli", "select", str(self.out),
                           "--suite", self.suite, "--model", str(checkpoint)]  # fmt: skip
                done = subprocess.run(command, capture_output=True, text=True)
                if done.returncode != 0:
                    print(f"selection of {checkpoint.name} failed ({done.returncode}): "
                          f"{done.stderr.strip()[-500:]}", file=sys.stderr)  # fmt: skip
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
