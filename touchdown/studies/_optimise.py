"""Gradient-based fits through the simulator: a loss whose gradient comes from forward mode, and
optax's L-BFGS iterating on it. Shared by the calibration and the robust pre-spin design.

Both fit a handful of numbers through a 20 000-step scan. Reverse mode would store the scan's
trajectory; forward mode carries one tangent per fitted number and stores nothing, so the loss's
gradient is ``J^T grad(outer)`` with the Jacobian J of the simulator part from ``jax.jacfwd``,
wired in through a custom VJP so that the L-BFGS line search's reverse-mode calls never trace a
reverse pass through the scan.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator

import jax
import jax.numpy as jnp
import optax


def forward_mode_loss(inner: Callable, outer: Callable) -> Callable:
    """``loss(z) = outer(inner(z))``, differentiable in reverse mode at forward-mode cost.

    ``inner``: the expensive map of the fitted vector (or scalar) z to an array (residuals, an
    exceedance), differentiated by ``jax.jacfwd``; ``outer``: a cheap scalar function of that
    array, differentiated by ``jax.grad``.
    """

    @jax.custom_vjp
    def loss(z):
        return outer(inner(z))

    def loss_fwd(z):
        value = inner(z)
        return outer(value), (jax.grad(outer)(value), jax.jacfwd(inner)(z))

    def loss_bwd(saved, g):
        slope, jac = saved  # jac: value's shape followed by z's
        axes = slope.ndim
        return (g * jnp.tensordot(slope, jac, axes=(tuple(range(axes)), tuple(range(axes)))),)

    loss.defvjp(loss_fwd, loss_bwd)
    return loss


def lbfgs(loss: Callable, z0, max_iter: int) -> Iterator[tuple[int, jax.Array, float, jax.Array]]:
    """optax's L-BFGS (zoom line search) on ``loss`` from ``z0``: yields ``(iteration, z, value,
    gradient)`` after each of at most ``max_iter`` steps, the value and gradient those of the
    point the step started from; the caller stops the loop when it is satisfied."""
    optimiser = optax.lbfgs()
    value_and_grad = optax.value_and_grad_from_state(loss)

    @jax.jit
    def step(z, state):
        value, grad = value_and_grad(z, state=state)
        updates, state = optimiser.update(grad, state, z, value=value, grad=grad, value_fn=loss)
        return optax.apply_updates(z, updates), state, value, grad

    z, state = z0, optimiser.init(z0)
    for iteration in range(1, max_iter + 1):
        # optax's L-BFGS mixes int32 and int64 counters: allow that under a caller's strict
        # dtype promotion (the test suite's) too
        with jax.numpy_dtype_promotion("standard"):
            z, state, value, grad = step(z, state)
        yield iteration, z, float(value), grad
