"""The library of optional effects: force elements switched on and sized in the vehicle YAML.

Each effect is one class in one file of this package (or of a user's module), registered with
:func:`register` under its ``id``; it is switched on by an entry ``effects.<id>`` in the vehicle
YAML (or ``--set effects.<id>.<param>=...``), off when the entry is absent or null. Its
parameters are a typed :class:`~skidsteer_env.config.base.Section` (``Params``) with units,
physical bounds and sources, checked with the vehicle like every config. An effect outside the
package names its module with ``effects.<id>.plugin: path/to/module.py`` (or a module name).

An effect is a :class:`~skidsteer_env.elements.base.ForceElement` (loads, ledger account, signals;
see that module for the protocol and a worked example). Effects that change the model itself
rather than add a load implement :meth:`Effect.configure` (a payload folds its mass into the
chassis, an aged battery scales the pack's resistances, a worn tire changes its radius), or
:meth:`Effect.structure` (a torsionally compliant chassis splits the body in two).
"""

from __future__ import annotations

import importlib
import importlib.util
import pkgutil
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any, ClassVar

from pydantic import Field, ValidationError

from skidsteer_env.config.base import KeyedValueError, Section
from skidsteer_env.config.vehicle import add_effect_check
from skidsteer_env.elements.base import ForceElement

if TYPE_CHECKING:
    from skidsteer_env.config.vehicle import VehicleConfig

# every module of this package is one built-in effect (module docstring)
BUILTIN = tuple(sorted(m.name for m in pkgutil.iter_modules(__path__) if not m.ispkg))
EFFECTS: dict[str, type[Effect]] = {}


@dataclass(frozen=True)
class Size:
    """A parameter by which ``skidsteer discover`` sizes an effect: ``null`` is its value with
    the effect absent (0 N of friction, a factor of 1, a rigid chassis), and the fit runs from
    there towards ``lo`` or ``hi`` (geometrically with ``log``, for quantities over decades).
    A ``form`` parameter says how the effect acts, not how much (a share between two physical
    forms): its whole range is physical, so a fit at an end of it is no misfit, and the effect
    is absent at the null of its other sizes whatever its form."""

    param: str
    null: float
    lo: float
    hi: float
    log: bool = False
    form: bool = False


def param(default: float, lo: float, hi: float, unit: str, description: str) -> Any:
    """A bounded effect parameter: ``lo <= value <= hi`` in ``unit``, with its meaning and
    source in ``description``."""
    return Field(default, ge=lo, le=hi, description=description, json_schema_extra={"unit": unit})


class Effect(ForceElement):
    """An optional effect (module docstring). Subclasses set ``id``, ``description``,
    ``stage`` and ``Params``, and override what they need of the element lifecycle."""

    id: ClassVar[str] = ""
    description: ClassVar[str] = ""
    Params: ClassVar[type[Section]] = Section
    sizes: ClassVar[tuple[Size, ...]] = ()  # what discover fits (none: not a candidate)

    def __init__(self, params: Section, cfg: VehicleConfig) -> None:
        self.params = params
        self.cfg = cfg

    @property
    def name(self) -> str:  # its ledger account and signal prefix
        return self.id

    @classmethod
    def check(cls, cfg: VehicleConfig, params: Section) -> None:
        """Refuse a vehicle this effect cannot act on (raise KeyedValueError)."""

    @classmethod
    def configure(cls, cfg: VehicleConfig, params: Section) -> VehicleConfig:
        """The vehicle with the effect folded into its parameters (default: unchanged)."""
        return cfg

    @classmethod
    def structure(cls, params: Section) -> dict[str, Any] | None:
        """Changes of the multibody's structure the effect needs (default: none)."""
        return None


def register(cls: type[Effect]) -> type[Effect]:
    """Add an effect class to the library under its ``id`` (a class decorator)."""
    if not cls.id:
        raise ValueError(f"effect class {cls.__name__} has no id")
    EFFECTS[cls.id] = cls
    return cls


def library() -> dict[str, type[Effect]]:
    """Every registered effect (the built-in ones imported on first use)."""
    for name in BUILTIN:
        importlib.import_module(f"skidsteer_env.effects.{name}")
    return EFFECTS


def _load_plugin(ref: str) -> None:
    """Import an effect module given as a file path or a module name (it registers itself)."""
    path = Path(ref)
    if path.suffix == ".py":
        if not path.is_file():
            raise KeyedValueError("plugin", f"no file {ref!r}", "a Python file or module name")
        spec = importlib.util.spec_from_file_location(f"skidsteer_effect_{path.stem}", path)
        module = importlib.util.module_from_spec(spec)
        sys.modules[spec.name] = module
        spec.loader.exec_module(module)
    else:
        try:
            importlib.import_module(ref)
        except ImportError as exc:
            raise KeyedValueError("plugin", f"cannot import {ref!r}: {exc}", "a module") from None


def effect_class(effect_id: str, entry: dict[str, Any]) -> type[Effect]:
    """The class of effect ``effect_id`` (importing its plugin first, if the entry names one)."""
    if "plugin" in entry:
        try:
            _load_plugin(str(entry["plugin"]))
        except KeyedValueError as exc:
            raise KeyedValueError(f"{effect_id}.{exc.key}", exc.problem, exc.allowed) from None
    effects = library()
    if effect_id not in effects:
        raise KeyedValueError(effect_id, "unknown effect", "one of " + ", ".join(sorted(effects)))
    return effects[effect_id]


def effect_params(effect_id: str, entry: dict[str, Any]) -> tuple[type[Effect], Section]:
    """The effect class and its validated parameters for one ``effects`` entry."""
    cls = effect_class(effect_id, entry)
    values = {k: v for k, v in entry.items() if k != "plugin"}
    try:
        params = cls.Params(**values)
    except ValidationError as exc:
        err = exc.errors()[0]
        key = ".".join(str(p) for p in err["loc"])
        allowed = ""
        if err["type"] == "extra_forbidden":
            allowed = "keys " + ", ".join(cls.Params.model_fields)
        raise KeyedValueError(
            f"{effect_id}.{key}", err["msg"] + f" (got {err.get('input')!r})", allowed
        ) from None
    return cls, params


def check_effects(cfg: VehicleConfig) -> None:
    """Validate every active effect entry of a vehicle (its config validator calls it)."""
    for effect_id, entry in cfg.active_effects.items():
        try:
            cls, params = effect_params(effect_id, entry)
            cls.check(cfg, params)
        except KeyedValueError as exc:
            key = exc.key if exc.key.startswith(effect_id) else f"{effect_id}.{exc.key}"
            raise KeyedValueError(f"effects.{key}", exc.problem, exc.allowed) from None


add_effect_check(check_effects)


def active(cfg: VehicleConfig) -> list[tuple[type[Effect], Section]]:
    """(class, parameters) of the vehicle's effects that are on, in config order."""
    return [effect_params(i, e) for i, e in cfg.active_effects.items()]


def configured(cfg: VehicleConfig) -> VehicleConfig:
    """The vehicle with every configuring effect folded in (what the multibody is built from)."""
    for cls, params in active(cfg):
        cfg = cls.configure(cfg, params)
    return cfg


def describe() -> dict[str, dict[str, Any]]:
    """``{id: {description, parameters: {name: {unit, default, bounds, description}}}}``."""
    out: dict[str, dict[str, Any]] = {}
    for effect_id, cls in sorted(library().items()):
        params = {}
        for name, field in cls.Params.model_fields.items():
            lo = hi = None
            for m in field.metadata:
                lo = getattr(m, "ge", lo)
                hi = getattr(m, "le", hi)
            extra = field.json_schema_extra or {}
            params[name] = {
                "unit": extra.get("unit", ""),
                "default": field.default,
                "bounds": [lo, hi],
                "description": field.description or "",
            }
        out[effect_id] = {"description": cls.description, "parameters": params}
    return out
