"""Parameters of one scenario as JAX pytrees: the registry's groups, registered once.

Traced values (sweepable per row, differentiable) live in :class:`Params`, a pytree of scalars
(or of ``(batch,)`` arrays once batched). Static choices (model options, grid sizes, step counts)
live in :class:`Config`, which is hashable and passed to ``jit`` as a static argument. The
declarations are pure Python (:mod:`touchdown.core.groups`, :mod:`touchdown.core.config`,
:mod:`touchdown.core.registry`); importing this module registers the groups with JAX, so code
that hands parameters to JAX imports them from here.
"""

from __future__ import annotations

import dataclasses

import jax

from touchdown.core import groups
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
from touchdown.core.registry import (
    _GROUPS,
    INPUT_NAMES,
    REGISTRY,
    STATIC_NAMES,
    SURFACE_DERIVED,
    SURFACE_SPEC,
    TRACED_NAMES,
    config_from_flat,
    params_from_flat,
    params_to_flat,
)
from touchdown.core.spec import CORNERING_COEFFICIENT, GRAVITY, INF, Spec

for _cls in (*_GROUPS.values(), groups.Params):
    jax.tree_util.register_dataclass(
        _cls, data_fields=[f.name for f in dataclasses.fields(_cls)], meta_fields=[]
    )

__all__ = [
    "CORNERING_COEFFICIENT", "GRAVITY", "INF", "INPUT_NAMES",
    "REGISTRY", "STATIC_NAMES", "SURFACE_DERIVED", "SURFACE_SPEC", "TRACED_NAMES", "Approach",
    "Config", "Friction", "Gear", "Landing", "Params", "Rig", "Spec", "Thermal", "Turbine", "Tyre",
    "Wear", "config_from_flat", "params_from_flat", "params_to_flat",
]  # fmt: skip
