"""Shared helpers for tests: one scenario as a pytree, run through the public kernel."""

from __future__ import annotations

import dataclasses

import jax.numpy as jnp

import touchdown as td
from touchdown.params import STATIC_NAMES, config_from_flat


def scenario(row=None, **overrides):
    """(Params with scalar float64 leaves, Config) for one resolved row."""
    table = td.build_table([row or {}], overrides=overrides)
    config = config_from_flat(table.iloc[0][list(STATIC_NAMES)].to_dict())
    params = td.params_batch(table, jnp.float64)
    import jax

    return jax.tree.map(lambda x: x[0], params), config


def with_value(params, dotted, value):
    """A copy of ``params`` with one dotted parameter replaced (differentiable in ``value``)."""
    flat = td.params_to_flat(params)
    flat[dotted] = value
    return td.params_from_flat(flat)


def replace(obj, **kw):
    return dataclasses.replace(obj, **kw)
