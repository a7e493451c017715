"""The flags of a tiny ``train.py`` run (64-step PPO updates on 60 m procedural courses, no
evaluation or checkpoint within it): seconds, not minutes. Later flags override these."""

TINY = ["--n-envs", "1", "--no-progress", "--total-timesteps", "64", "--set", "n_steps=64",
        "--set", "batch_size=32", "--set", "eval_freq=100000", "--set", "checkpoint_freq=100000",
        "--set", "env.random_length=60.0"]  # fmt: skip
