"""The flags of a tiny ``train.py`` run (64-step PPO updates on 60 m procedural courses, no
evaluation or checkpoint within it): seconds, not minutes. Later flags override these. And the
check that ``train.py`` refuses a run before writing anything."""

from pathlib import Path

TINY = ["--n-envs", "1", "--no-progress", "--total-timesteps", "64", "--set", "n_steps=64",
        "--set", "batch_size=32", "--set", "eval_freq=100000", "--set", "checkpoint_freq=100000",
        "--set", "env.random_length=60.0"]  # fmt: skip


def assert_refused(args: list[str], out: Path, capsys, fragment: str) -> None:
    """``train.py`` with ``args`` exits 2, names ``fragment`` on stderr and leaves no ``out``."""
    from agents import train

    assert train.main(args) == 2
    assert fragment in capsys.readouterr().err
    assert not out.exists()
