"""Stage options: one frozen dataclass a stage, built from its config section, validated once.

A parameter travels config.yaml → the stage's section (a JSON object handed over by the rule,
``--options``) → `from_section` (keys checked, values typed and checked finite) → the dataclass
(ranges checked in ``__post_init__``). A CLI flag overrides one field of the same dataclass;
it is not a second source. Config keys are the field names unless the class maps them
(``CONFIG_KEYS``: config key -> field name); keys that name a rule's inputs rather than a
setting are listed in ``WORKFLOW_KEYS`` and passed over. This module also holds the shared options:
`GridOptions` (the C-space grid, section ``grid``).
"""

from __future__ import annotations

import collections
import dataclasses
import json
import math
import types
import typing
from collections.abc import Mapping
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, TypeVar

from cagepipe.errors import ConfigError
from cagepipe.limits import check_grid_memory

if TYPE_CHECKING:
    from cagepipe.caging.cspace import Grid

T = TypeVar("T")

N_B_BOXES = 25
"""The paper's caging threshold n_b: caged when the largest enclosed region has more boxes."""


def from_section(cls: type[T], section: Mapping | None, *, name: str, **overrides: Any) -> T:
    """`cls` from config section `name` (a mapping of config keys), then `overrides` (field
    names; None means "not given") on top.

    Raises
    ------
    ConfigError
        An unknown key, a value of the wrong type, or a non-finite number; the message names
        ``section.key`` and what is valid. Range errors come from the class itself.
    """
    if section is not None and not isinstance(section, Mapping):
        raise ConfigError(f"{name}: a config section is a mapping, got {type(section).__name__}")
    keys = getattr(cls, "CONFIG_KEYS", {})
    skip = set(getattr(cls, "WORKFLOW_KEYS", ()))
    hints = typing.get_type_hints(cls)
    known = {f.name for f in dataclasses.fields(cls) if f.init}
    kwargs = {}
    for key, value in (section or {}).items():
        if key in skip:
            continue
        field = keys.get(key, key)
        if field not in known:
            valid = sorted({_config_key(cls, f) for f in known})
            raise ConfigError(f"{name}.{key}: unknown key; valid: {', '.join(valid)}")
        kwargs[field] = _coerce(value, hints[field], f"{name}.{key}")
    for field, value in overrides.items():
        if value is not None:
            kwargs[field] = _coerce(value, hints[field], f"{name}.{_config_key(cls, field)}")
    try:
        return cls(**kwargs)
    except ConfigError:
        raise
    except (TypeError, ValueError) as exc:
        raise ConfigError(f"{name}: {exc}") from None


def section_from_json(text: str | None, *, name: str) -> dict:
    """The config section `name` from an ``--options`` JSON object (None or '' → empty)."""
    if not text:
        return {}
    try:
        obj = json.loads(text)
    except json.JSONDecodeError as exc:
        raise ConfigError(f"--options: not a JSON object ({exc})") from None
    if not isinstance(obj, dict):
        raise ConfigError(f"--options: expected a JSON object, got {type(obj).__name__}")
    section = obj.get(name, {})
    if not isinstance(section, dict):
        raise ConfigError(f"--options: section {name!r} is not an object")
    return section


def config_defaults(cls: type) -> dict:
    """The dataclass's defaults keyed as in the config (nested dataclasses as dicts)."""
    out = {}
    for f in dataclasses.fields(cls):
        if not f.init:
            continue
        value = f.default_factory() if f.default is dataclasses.MISSING else f.default
        if dataclasses.is_dataclass(value):
            value = {
                k: list(v) if isinstance(v, tuple) else v
                for k, v in dataclasses.asdict(value).items()
            }
        out[_config_key(cls, f.name)] = list(value) if isinstance(value, tuple) else value
    return out


def require(ok: bool, key: str, value: object, valid: str) -> None:
    """ConfigError naming `key`, its `value` and the `valid` range unless `ok`."""
    if not ok:
        raise ConfigError(f"{key} = {value!r} is out of range; valid: {valid}")


INT_MAX = 2**63 - 1
"""Largest integer any option takes (numpy's int64); every range check is within it."""

SEED_MAX = 2**32 - 1
"""Largest seed numpy's generators take (seeds are 0..2³² − 1)."""


def require_seed(value: int, key: str) -> None:
    """ConfigError naming `key` unless `value` is a seed numpy takes (0..2³² − 1)."""
    require(0 <= value <= SEED_MAX, key, value, f"an integer 0..{SEED_MAX}")


def repeated(values) -> list:
    """The values that `values` holds more than once, in sorted order."""
    return sorted(v for v, n in collections.Counter(values).items() if n > 1)


def require_distinct(values: tuple, key: str) -> None:
    """ConfigError naming `key` and the repeated value when a list holds one twice (its
    entries would give results of the same id)."""
    twice = repeated(values)
    if twice:
        raise ConfigError(f"{key} = {list(values)!r} repeats {twice[0]!r}; valid: distinct values")


def _config_key(cls: type, field: str) -> str:
    for key, name in getattr(cls, "CONFIG_KEYS", {}).items():
        if name == field:
            return key
    return field


def _coerce(value: Any, hint: Any, key: str) -> Any:
    """`value` as type `hint` (float, int, bool, str, tuples, Optional, dataclasses)."""
    origin = typing.get_origin(hint)
    if origin in (typing.Union, types.UnionType):
        args = [a for a in typing.get_args(hint) if a is not type(None)]
        return None if value is None else _coerce(value, args[0], key)
    if origin is tuple:
        args = typing.get_args(hint)
        if not isinstance(value, list | tuple):
            raise ConfigError(f"{key}: expected a list, got {value!r}")
        if len(args) == 2 and args[1] is Ellipsis:
            return tuple(_coerce(v, args[0], f"{key}[{i}]") for i, v in enumerate(value))
        if len(value) != len(args):
            raise ConfigError(f"{key}: expected {len(args)} values, got {len(value)}")
        pairs = enumerate(zip(value, args, strict=True))
        return tuple(_coerce(v, a, f"{key}[{i}]") for i, (v, a) in pairs)
    if hint is bool:
        if not isinstance(value, bool):
            raise ConfigError(f"{key}: expected true or false, got {value!r}")
        return value
    if hint is int:
        number = isinstance(value, int | float) and not isinstance(value, bool)
        if not number or (isinstance(value, float) and not math.isfinite(value)):
            raise ConfigError(f"{key}: expected an integer, got {value!r}")
        if value != int(value):
            raise ConfigError(f"{key}: expected an integer, got {value!r}")
        if abs(value) > INT_MAX:
            digits = len(str(abs(int(value))))
            raise ConfigError(f"{key}: an integer of {digits} digits is out of range; valid: "
                              f"|value| <= {INT_MAX}")  # fmt: skip
        return int(value)
    if hint is float:
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise ConfigError(f"{key}: expected a number, got {value!r}")
        if not math.isfinite(value):
            raise ConfigError(f"{key}: expected a finite number, got {value!r}")
        return float(value)
    if hint is str:
        if not isinstance(value, str):
            raise ConfigError(f"{key}: expected a string, got {value!r}")
        return value
    if dataclasses.is_dataclass(hint):
        if isinstance(value, hint):
            return value
        return from_section(hint, value, name=key)
    return value


@dataclass(frozen=True)
class GridOptions:
    """The C-space grid of the caging test (config section ``grid``).

    Attributes
    ----------
    nx_boxes, ny_boxes, ntheta_boxes : int
        Boxes along x, y and θ over [0, 2π).
    extent_mm : float
        Half-width L of the x and y range [-L, L].
    n_b_boxes : int
        Caged when the largest enclosed free region has more than this many boxes.
    supersample : int
        Meta-object lattice refinement (odd).
    """

    nx_boxes: int = 150
    ny_boxes: int = 150
    ntheta_boxes: int = 144
    extent_mm: float = 100.0
    n_b_boxes: int = N_B_BOXES
    supersample: int = 3

    def __post_init__(self) -> None:
        for key in ("nx_boxes", "ny_boxes", "ntheta_boxes"):
            require(getattr(self, key) >= 4, f"grid.{key}", getattr(self, key), ">= 4")
        require(self.extent_mm > 0, "grid.extent_mm", self.extent_mm, "> 0 mm")
        require(self.n_b_boxes >= 0, "grid.n_b_boxes", self.n_b_boxes, ">= 0")
        require(
            self.supersample >= 1 and self.supersample % 2 == 1,
            "grid.supersample",
            self.supersample,
            "an odd integer >= 1",
        )
        check_grid_memory(self.nx_boxes, self.ny_boxes, self.ntheta_boxes)

    @property
    def grid(self) -> Grid:
        """The Grid of these options."""
        from cagepipe.caging.cspace import Grid  # the options module stays free of the kernels

        return Grid(self.nx_boxes, self.ny_boxes, self.ntheta_boxes, self.extent_mm)
