"""Checked ``train.py`` sections (``curriculum``, ``imitation``, ``anchor``): a frozen dataclass
of settings made from its YAML mapping, with an unknown key or a non-mapping named; and the
check that a PPO-only setting is not given to another algorithm."""

from __future__ import annotations

from dataclasses import fields
from typing import Any, TypeVar

from skidsteer_env.errors import ConfigError

T = TypeVar("T")


def ppo_only(cfg: dict[str, Any], key: str) -> None:
    """A ConfigError naming ``key`` when the run's algorithm is not PPO (``key`` is set)."""
    if cfg["algo"] != "ppo":
        raise ConfigError("train.py", key, f"set for {cfg['algo']}", "ppo only")


def section_from_mapping(cls: type[T], section: str, data: Any) -> T:
    """``cls(**data)``, after checking that ``data`` is a mapping of ``cls``'s fields."""
    if not isinstance(data, dict):
        raise ConfigError("train.py", section, repr(data), "a mapping of settings")
    known = [f.name for f in fields(cls)]
    unknown = sorted(set(data) - set(known))
    if unknown:
        raise ConfigError("train.py", f"{section}.{unknown[0]}", "unknown key",
                          "keys " + ", ".join(known))  # fmt: skip
    return cls(**data)
