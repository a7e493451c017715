"""Gymnasium environments; ``import skidsteer_env`` registers them.

In a process that has not imported the package (e.g. a SubprocVecEnv worker), use
``gym.make("skidsteer_env:SkidSteer/CourseFollowing-v0")``: Gymnasium imports the module
named before the colon. (The ``gymnasium.envs`` entry point in pyproject.toml serves Gymnasium
versions that load plugins; 1.x no longer does.)

``gym.make_vec(ENV_ID, num_envs=N, vectorization_mode="vector_entry_point")`` gives N
environments in this process stepped together (``skidsteer_env.envs.vector_env``).
"""

from __future__ import annotations

import gymnasium as gym

ENV_ID = "SkidSteer/CourseFollowing-v0"


def register_envs() -> None:
    """Register the environments (also the ``gymnasium.envs`` entry point); idempotent."""
    if ENV_ID not in gym.registry:
        gym.register(
            id=ENV_ID,
            entry_point="skidsteer_env.envs.course_following:CourseFollowingEnv",
            vector_entry_point="skidsteer_env.envs.vector_env:CourseFollowingVectorEnv",
            max_episode_steps=None,
        )
