"""The fits' machinery (touchdown.studies._optimise): the forward-mode loss's gradient, and L-BFGS
on
functions with known minima."""

import jax
import jax.numpy as jnp
import numpy as np

from touchdown.studies._optimise import forward_mode_loss, lbfgs

A = jnp.asarray([[3.0, 1.0], [1.0, 2.0], [0.5, -1.0]])
B = jnp.asarray([1.0, -2.0, 0.5])


def residuals(z):
    """A nonlinear map R^2 -> R^3, as the simulator is to a fit."""
    return jnp.tanh(A @ z) - 0.5 * B


def outer(r):
    return jnp.sum(r**2) + 0.3 * jnp.sum(jax.nn.relu(jnp.abs(r) - 0.2) ** 2)


def test_the_forward_mode_loss_has_the_gradient_of_the_composition():
    """Its custom VJP (the Jacobian of the inner map from forward mode, the outer's gradient from
    reverse mode) is the gradient of outer(inner(z)), for a vector and for a scalar z."""
    loss = forward_mode_loss(residuals, outer)
    for z in (jnp.asarray([0.3, -0.7]), jnp.asarray([-1.2, 0.4])):
        np.testing.assert_allclose(loss(z), outer(residuals(z)), rtol=1e-14)
        expected = jax.grad(lambda x: outer(residuals(x)))(z)
        np.testing.assert_allclose(jax.grad(loss)(z), expected, rtol=1e-12)
    scalar = forward_mode_loss(lambda x: jnp.sin(x) * x, lambda v: (v - 0.2) ** 2)
    x = jnp.asarray(0.9)
    expected = jax.grad(lambda x: (jnp.sin(x) * x - 0.2) ** 2)(x)
    np.testing.assert_allclose(jax.grad(scalar)(x), expected, rtol=1e-12)


def test_lbfgs_finds_the_minimum_of_a_least_squares_problem():
    """Linear least squares through the forward-mode loss: the normal equations' solution."""
    loss = forward_mode_loss(lambda z: A @ z - B, lambda r: jnp.sum(r**2))
    exact = jnp.linalg.solve(A.T @ A, A.T @ B)
    values, steps = [], list(lbfgs(loss, jnp.zeros(2), 50))
    for _, _, value, grad in steps:
        values.append(value)
        if float(jnp.linalg.norm(grad)) < 1e-10:
            break
    np.testing.assert_allclose(steps[-1][1], exact, rtol=1e-8, atol=1e-10)
    assert all(b <= a + 1e-15 for a, b in zip(values, values[1:], strict=False))  # descends
    assert values[-1] < 1e-12 + float(jnp.sum((A @ exact - B) ** 2))
