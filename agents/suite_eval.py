"""Evaluation over a benchmark suite's cases: one environment that drives case 0, then case 1,
... at each reset, in order, the same seed for a case at every evaluation.

``train.py``'s ``eval_suite: validation`` selects ``best_model.zip`` by the mean episode reward
over the cases of ``assets/suites/validation.yaml``: procedural courses from their own seed
range, never drawn in training nor in the held-out benchmark suite
(:mod:`skidsteer_env.courses.procedural`), so the checkpoint is chosen on courses the
benchmark does not use. Each case's episode has the case's conditions
(:mod:`skidsteer_env.courses.suites`) over the training options, without the training's
randomisation ranges (the evaluation is the same episode set every time).
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym

ENV_ID = "SkidSteer/CourseFollowing-v0"


def case_options(
    env_kwargs: dict[str, Any], case: Any, max_distance: float | None = None
) -> dict[str, Any]:
    """The options of ``case``'s environment: training's on the case's course (its first
    ``max_distance`` m; None: whole), without its randomisation, with the case's own options
    over them."""
    from skidsteer_env.courses.suites import merged_options

    base = dict(env_kwargs) | {"course": case.course, "max_distance": max_distance,
                               "randomise": {}}  # fmt: skip
    return merged_options(base, dict(case.options))


class SuiteEvalEnv(gym.Env):
    """Each reset makes (or reuses) the next case's environment; spaces are the first's."""

    def __init__(
        self, env_kwargs: dict[str, Any], suite: str, seed: int = 0,
        max_distance: float | None = None,
    ) -> None:  # fmt: skip
        import skidsteer_env.envs  # noqa: F401  (registers the environment)
        from skidsteer_env.courses.suites import load_suite

        loaded = load_suite(suite)
        self.cases = list(loaded.cases) * loaded.case_episodes
        if not self.cases:
            raise ValueError(f"suite {suite} has no procedural case to evaluate on")
        self.env_kwargs = dict(env_kwargs)
        self.max_distance = max_distance
        self.seed_base = int(seed)
        self._next = 0
        self._env: gym.Env | None = None
        self._course: str | None = None
        first = gym.make(ENV_ID, **self._options(self.cases[0]))
        self.observation_space, self.action_space = first.observation_space, first.action_space
        first.close()

    @property
    def n_cases(self) -> int:
        """Episodes in one pass over the suite."""
        return len(self.cases)

    def _options(self, case: Any) -> dict[str, Any]:
        return case_options(self.env_kwargs, case, self.max_distance)

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        index = self._next % len(self.cases)
        case = self.cases[index]
        self._next += 1
        if self._env is None or case.course != self._course:
            if self._env is not None:
                self._env.close()
            self._env = gym.make(ENV_ID, **self._options(case))
            self._course = case.course
        return self._env.reset(seed=self.seed_base + index)

    def step(self, action):
        return self._env.step(action)

    def close(self) -> None:
        if self._env is not None:
            self._env.close()
            self._env = None
