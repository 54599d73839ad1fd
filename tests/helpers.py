"""Shared helpers for tests: one scenario as a pytree, run through the public kernel."""

from __future__ import annotations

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


def check_gradients(params, config, name, metrics, step, rtol):
    """Forward mode against central finite differences (step ``step`` in ``name``) and reverse
    mode (checkpointed) against forward mode, for the given metrics of one scenario."""
    import jax
    import numpy as np

    def f(x):
        out, _ = td.simulate_scenario(with_value(params, name, x), config)
        return jnp.stack([out[m] for m in metrics])

    x0 = td.params_to_flat(params)[name]
    fd = (f(x0 + step) - f(x0 - step)) / (2 * step)
    forward = jax.jvp(f, (x0,), (jnp.ones_like(x0),))[1]
    reverse = jax.jacrev(f)(x0)
    assert np.all(np.abs(np.asarray(fd)) > 0), "pick metrics whose derivative is not zero"
    np.testing.assert_allclose(forward, fd, rtol=rtol)
    np.testing.assert_allclose(reverse, forward, rtol=1e-9)
