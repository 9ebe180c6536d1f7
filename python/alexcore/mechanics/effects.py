"""The effect library: candidate unmodelled effects (reference sheet section 5) as data.

data/effects.toml is the one registry: each effect's side (process: acts inside the flight
dynamics; measurement: acts on the sensors), its parameters with defaults, units, plausible ranges
and hard bounds, a one-line model and, for a process effect, its patch of the model file.
:func:`parse_effects` reads the command-line form ``ID:param=value,param=value``; the
:class:`Effect` objects it makes travel unchanged to the flight model (alexcore.mechanics.flight, which
applies the patches) and the sensor model (alexcore.records.sensors). See docs/effects.md.
"""
from __future__ import annotations

import copy
import functools
import math
import warnings
from dataclasses import dataclass, field

from ..config import settings

SIDES = ("process", "measurement")


@functools.lru_cache(maxsize=None)
def registry() -> dict[str, dict]:
    """data/effects.toml, read and checked on first use: each entry with a known side and a patch
    exactly when it is a process effect. Shared: read it, do not change it (effect_library copies)."""
    library = settings("effects")
    for name, spec in library.items():
        if spec.get("side") not in SIDES:
            raise ValueError(f"data/effects.toml: [{name}] side must be one of {', '.join(SIDES)}")
        if (spec["side"] == "process") != isinstance(spec.get("patch"), dict):
            raise ValueError(f"data/effects.toml: [{name}] a process effect has a patch table, a measurement "
                             f"effect none")
    return library


class EffectError(ValueError):
    """An effect specification that cannot be used; the message names the effect and parameter."""


class EffectRangeWarning(UserWarning):
    """A parameter value outside the effect's plausible range (allowed, but probably a mistake)."""


def _check_value(effect: str, key: str, value: float, spec: dict) -> None:
    lo, hi = spec["valid"]
    if not (math.isfinite(value) and lo <= value <= hi):
        raise EffectError(f"effect '{effect}': parameter '{key}' = {value!r} {spec['unit']} is outside the "
                          f"valid bounds [{lo:g}, {hi:g}]")
    r_lo, r_hi = spec["range"]
    size = abs(value) if spec.get("magnitude") else value
    if not r_lo <= size <= r_hi:
        what = "|value|" if spec.get("magnitude") else "value"
        warnings.warn(f"effect '{effect}': parameter '{key}' = {value:g} {spec['unit']} lies outside the plausible "
                      f"range ({what} in [{r_lo:g}, {r_hi:g}])", EffectRangeWarning, stacklevel=4)


@dataclass(frozen=True)
class Effect:
    """One effect switched on. Made with a known name and known parameters (EffectError otherwise),
    values outside the plausible range warn (EffectRangeWarning); missing parameters get their
    defaults, so ``params`` always holds all of the effect's parameters."""
    name: str
    params: dict = field(default_factory=dict)

    def __post_init__(self):
        side_of(self.name)
        specs = registry()[self.name]["params"]
        if not isinstance(self.params or {}, dict):
            raise EffectError(f"effect '{self.name}': params must be a table {{param: value}}, got {self.params!r}")
        given = dict(self.params or {})
        unknown = [k for k in given if k not in specs]
        if unknown:
            raise EffectError(f"effect '{self.name}': unknown parameter(s) {', '.join(map(repr, unknown))} "
                              f"(known: {', '.join(specs)})")
        full = {}
        for key, spec in specs.items():
            value = given.get(key, spec["default"])
            if isinstance(value, bool) or not isinstance(value, (int, float)):
                raise EffectError(f"effect '{self.name}': parameter '{key}' must be a number ({spec['unit']}), "
                                  f"got {value!r}")
            _check_value(self.name, key, float(value), spec)
            full[key] = float(value)
        object.__setattr__(self, "params", full)

    @classmethod
    def fitted(cls, name: str, params: dict) -> "Effect":
        """An effect at fitted values: checked like any other, but without the plausible-range
        warning (the diagnosis judges a fit's plausibility itself, with its own widening)."""
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", EffectRangeWarning)
            return cls(name, params)

    @property
    def side(self) -> str:
        return side_of(self.name)

    @property
    def patch(self) -> dict:
        """The model-file patch of a process effect (effects.toml; {} for a measurement effect)."""
        return registry()[self.name].get("patch", {})

    def to_dict(self) -> dict:
        """The form of the truth files: {"name", "params", "side"}."""
        return {"name": self.name, "params": dict(self.params), "side": self.side}


def side_of(name: str) -> str:
    """The side ("process" or "measurement") of a known effect."""
    if not isinstance(name, str) or name not in registry():
        raise EffectError(f"unknown effect {name!r} (known: {', '.join(registry())})")
    return registry()[name]["side"]


def effect_library() -> dict[str, dict]:
    """The registry: effect id -> {side, model, params: {name: {default, unit, range, valid, about}}
    and, for a process effect, patch} (a copy)."""
    return copy.deepcopy(registry())


def parse_effect(text: str) -> Effect:
    """One ``ID`` or ``ID:param=value,param=value`` (the --effects flag)."""
    name, _, rest = text.strip().partition(":")
    name = name.strip()
    if not name:
        raise EffectError(f"--effects {text!r}: no effect id (form: ID or ID:param=value,param=value)")
    params = {}
    for item in filter(None, (s.strip() for s in rest.split(","))):
        key, eq, value = item.partition("=")
        key = key.strip()
        if not eq or not key:
            raise EffectError(f"--effects {text!r}: '{item}' is not param=value")
        if key in params:
            raise EffectError(f"--effects {text!r}: parameter '{key}' given twice")
        try:
            params[key] = float(value)
        except ValueError:
            raise EffectError(f"--effects {text!r}: effect '{name}': parameter '{key}' = {value.strip()!r} "
                              f"is not a number") from None
    return Effect(name, params)


def parse_effects(spec) -> list[Effect]:
    """Effects from the command line: a string or a list of strings (the flag repeated), each
    ``ID`` (defaults) or ``ID:param=value,...``; Effect objects pass through and {"name", "params"}
    dicts (a truth file's list) are checked likewise. An effect may appear once."""
    if spec is None:
        return []
    items = [spec] if isinstance(spec, (str, Effect, dict)) else list(spec)
    out: list[Effect] = []
    for item in items:
        if isinstance(item, Effect):
            e = item
        elif isinstance(item, dict):
            e = Effect(item.get("name"), item.get("params"))
        else:
            e = parse_effect(str(item))
        if any(o.name == e.name for o in out):
            raise EffectError(f"effect '{e.name}' given more than once")
        out.append(e)
    return out


def process_effects(effects) -> list[Effect]:
    """The effects that act inside the flight dynamics (Flight.build's)."""
    return [e for e in parse_effects(effects) if e.side == "process"]


def measurement_effects(effects) -> list[Effect]:
    """The effects that act on the sensors (sensor_table's)."""
    return [e for e in parse_effects(effects) if e.side == "measurement"]
