"""The parameter registry: every parameter's dotted name, unit, default, allowed and plausible
range, and the conversions between dotted names and the parameter groups.

The single source that validation, the command line's help, `touchdown params` and the docs read.
Pure Python: the command line's front door reads it without loading JAX.
"""

from __future__ import annotations

from typing import Any

from touchdown.core.config import Config
from touchdown.core.groups import (
    Approach,
    Friction,
    Gear,
    Landing,
    Params,
    Rig,
    Thermal,
    Turbine,
    Tyre,
    Wear,
)
from touchdown.core.spec import Spec, specs_of

_GROUPS = {
    "landing": Landing,
    "gear": Gear,
    "tyre": Tyre,
    "friction": Friction,
    "thermal": Thermal,
    "wear": Wear,
    "rig": Rig,
    "approach": Approach,
    "turbine": Turbine,
}


#: dotted name -> (group attribute in Params or None for Config, field name, Spec)
REGISTRY: dict[str, tuple[str | None, str, Spec]] = {}
for _group, _cls in _GROUPS.items():
    for _name, (_field, _spec) in specs_of(_cls).items():
        REGISTRY[_name] = (_group, _field, _spec)
for _name, (_field, _spec) in specs_of(Config).items():
    REGISTRY[_name] = (None, _field, _spec)

#: scenario inputs of docs/model.md §2 that are not numbers
SURFACE_SPEC = Spec(
    "surface",
    "dry_concrete",
    "",
    "named runway surface (friction constants and runway material)",
)

#: the traced parameters that default to the row's surface when not set explicitly
SURFACE_DERIVED = (
    "friction.c1",
    "friction.c2",
    "friction.c3",
    "thermal.runway_conductivity",
    "thermal.runway_density",
    "thermal.runway_specific_heat",
)

TRACED_NAMES = tuple(n for n, (g, _, _) in REGISTRY.items() if g is not None)
STATIC_NAMES = tuple(n for n, (g, _, _) in REGISTRY.items() if g is None)
#: the scenario inputs an output table starts with (the aircraft, the landing, the runway)
INPUT_NAMES = ("aircraft", "gear_group") + tuple(specs_of(Landing)) + ("surface",)


def params_from_flat(values: dict[str, Any]) -> Params:
    """Build :class:`Params` from a mapping of every traced dotted name to a value or array."""
    groups: dict[str, dict[str, Any]] = {g: {} for g in _GROUPS}
    for name in TRACED_NAMES:
        group, field, _ = REGISTRY[name]
        groups[group][field] = values[name]
    return Params(**{g: _GROUPS[g](**kw) for g, kw in groups.items()})


def params_to_flat(params: Params) -> dict[str, Any]:
    """Inverse of :func:`params_from_flat`: dotted name -> leaf."""
    out = {}
    for name in TRACED_NAMES:
        group, field, _ = REGISTRY[name]
        out[name] = getattr(getattr(params, group), field)
    return out


def config_from_flat(values: dict[str, Any]) -> Config:
    """Build :class:`Config` from a mapping of static dotted names (missing ones default)."""
    kwargs = {}
    for name, value in values.items():
        _, field, spec = REGISTRY[name]
        kwargs[field] = int(value) if spec.integer else value
    return Config(**kwargs)
