"""``train.py``'s settings as checked sections: :class:`TrainSettings` (the whole file), the
base :class:`TrainSection` of its ``curriculum``, ``imitation`` and ``anchor`` sections, and the
check that a PPO-only setting is not given to another algorithm."""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from typing import Annotated, Any, ClassVar

from pydantic import Field, PlainValidator, StrictBool, StrictStr, model_validator

from skidsteer_env.config import checked
from skidsteer_env.config.base import KeyedValueError
from skidsteer_env.config.checked import Number, Whole, number_field, whole_field
from skidsteer_env.errors import ConfigError


class TrainSection(checked.CheckedSection):
    """A section of ``train.py``'s settings: its errors name ``train.py`` and the dotted key."""

    SOURCE: ClassVar[str] = "train.py"


def ppo_only(cfg: TrainSettings, key: str) -> None:
    """A ConfigError naming ``key`` when the run's algorithm is not PPO (``key`` is set)."""
    if cfg.algo != "ppo":
        raise ConfigError("train.py", key, f"set for {cfg.algo}", "ppo only")


ALGOS = ("ppo", "sac")
PPO_KEYS = ("n_steps", "n_epochs", "gae_lambda", "clip_range", "ent_coef")
SAC_KEYS = ("buffer_size", "tau", "learning_starts")
PPO_ONLY = ("imitation", "anchor", "mirror_passes")  # settings of PPO variants
MAX_STEPS = 10**9  # environment steps: a bound on every frequency and count of steps


def _one_of(names: tuple[str, ...]):
    """A validator refusing a value not in ``names`` (the names are what is allowed)."""

    def check(value: Any) -> str:
        if value not in names:
            raise KeyedValueError("", repr(value), ", ".join(names))
        return value

    return PlainValidator(check)


def _layers(value: Any) -> list[int]:
    if isinstance(value, (str, Mapping)) or not isinstance(value, Iterable):
        raise KeyedValueError("", checked.got(value), "a list of layer widths, e.g. [128, 128]")
    widths = list(value)
    if not widths or any(isinstance(w, bool) or not isinstance(w, int) or w < 1 for w in widths):
        raise KeyedValueError(
            "", checked.got(value), "a list of whole numbers >= 1, e.g. [128, 128]"
        )
    return widths


def _net_arch(value: Any) -> list[int] | dict[str, list[int]]:
    """SB3's ``net_arch``: the layer widths, or a mapping of them (``{pi: [...], vf: [...]}``)."""
    if isinstance(value, Mapping):
        return {str(k): _layers(v) for k, v in value.items()}
    return _layers(value)


class TrainSettings(TrainSection):
    """``train.py``'s settings: ``agents/<algo>.yaml`` (or ``--config``), then ``--set``, then
    the flags. The ``env`` options are checked as the environment's (``CourseFollowingConfig``),
    the ``curriculum``, ``imitation`` and ``anchor`` sections by their own classes; PPO's and
    SAC's own keys are required for that algorithm."""

    algo: Annotated[str, _one_of(ALGOS)] = Field(description="ppo or sac (the --algo flag)")
    env: dict[str, Any] = Field(description="training environment's options (gym.make kwargs)")
    eval_course: str | None = Field(None, description="held-out evaluation course")
    eval_suite: str | None = Field(
        None, description="or a benchmark suite whose cases the evaluation drives (validation)"
    )
    eval_max_distance: Number | None = Field(
        None, description="evaluation episodes' length (m; None: whole courses)"
    )
    eval_freq: Whole = whole_field(..., 1, MAX_STEPS, "environment steps between evaluations")
    eval_episodes: Whole | None = whole_field(
        None, 1, 10_000, "episodes per evaluation (None: 2 on eval_course, each case of a suite)"
    )
    checkpoint_freq: Whole = whole_field(..., 1, MAX_STEPS, "environment steps between saves")
    select_suite: str | None = Field(
        None, description="score each checkpoint on this suite's composite against the "
        "navigator, the best kept as selected_model.zip (bench/selection.py; validation)",
    )  # fmt: skip
    normalize: StrictBool = Field(description="VecNormalize on observations (not rewards)")
    policy: str = Field(description="SB3 policy class name, e.g. MlpPolicy")
    learning_rate: Number = number_field(..., 0.0, 1.0, "optimiser step size")
    batch_size: Whole = whole_field(..., 1, 10**6, "samples per gradient step")
    gamma: Number = number_field(..., 0.0, 1.0, "discount factor per step", lo_open=True)
    net_arch: Annotated[list[int] | dict[str, list[int]], PlainValidator(_net_arch)] = Field(
        description="hidden layer widths of the policy (and value) networks"
    )
    log_std_init: Number | None = number_field(
        None, -10.0, 2.0, "initial log standard deviation of the actions (PPO)"
    )
    # PPO's
    n_steps: Whole | None = whole_field(None, 1, 10**7, "rollout steps per environment, PPO")
    n_epochs: Whole | None = whole_field(None, 1, 10_000, "passes over each rollout, PPO")
    gae_lambda: Number | None = number_field(None, 0.0, 1.0, "GAE lambda, PPO")
    clip_range: Number | None = number_field(
        None, 0.0, 10.0, "policy ratio clip, PPO", lo_open=True
    )
    ent_coef: Number | None = number_field(None, 0.0, 10.0, "entropy bonus weight, PPO")
    target_kl: Number | None = number_field(
        None, 0.0, 10.0, "KL divergence that stops an update early, PPO", lo_open=True
    )
    mirror_passes: Whole | None = whole_field(
        None, 0, 100, "left-right symmetry passes after each update, PPO"
    )
    # SAC's
    buffer_size: Whole | None = whole_field(None, 1, MAX_STEPS, "replay buffer size, SAC")
    tau: Number | None = number_field(
        None, 0.0, 1.0, "target network update rate, SAC", lo_open=True
    )
    learning_starts: Whole | None = whole_field(
        None, 0, MAX_STEPS, "steps collected before learning starts, SAC"
    )
    # the policy's start and the sections checked by their own classes
    init_from: str | None = Field(None, description="a saved model to start from (warm_start)")
    init_log_std: Number | None = number_field(
        None, -10.0, 2.0, "log standard deviation set after init_from, PPO"
    )
    curriculum: dict[str, Any] | None = Field(None, description="agents/curriculum.py")
    imitation: dict[str, Any] | None = Field(None, description="agents/imitation.py (DAgger)")
    anchor: dict[str, Any] | None = Field(None, description="agents/anchored_ppo.py")
    # written by train.py into the run's config.yaml, read by others
    command: list[str] | None = Field(None, description="the command that wrote config.yaml")
    mirror_average: StrictBool | None = Field(
        None, description="a saved policy acts as its mirror average (agents/policies.py)"
    )
    noise_free_policy: StrictStr | None = Field(
        None, description="a saved policy's model where there is no noise (agents/policies.py)"
    )

    @model_validator(mode="after")
    def _algorithm_keys(self) -> TrainSettings:
        """PPO-only settings are not set for SAC; each algorithm's own keys are there."""
        if self.algo != "ppo":
            for key in PPO_ONLY:  # a section, even empty, is on; mirror_passes 0 is off
                if getattr(self, key) not in (None, 0):
                    raise KeyedValueError(key, f"set for {self.algo}", "ppo only")
        for key in PPO_KEYS if self.algo == "ppo" else SAC_KEYS:
            if getattr(self, key) is None:
                raise KeyedValueError(key, f"required key is missing for {self.algo}")
        if (self.eval_course is None) == (self.eval_suite is None):
            raise KeyedValueError("eval_suite", "give eval_course or eval_suite",
                                  "one of them")  # fmt: skip
        return self
