"""The bracketed root search shared by the pre-spin and the rotor-sizing solvers
(touchdown.physics._roots), on functions with known roots."""

import jax
import jax.numpy as jnp
import numpy as np

from touchdown.core.status import Status
from touchdown.physics import _roots

GRID = jnp.linspace(0.0, 1.0, 6)


def test_bracketed_search_on_an_analytic_function():
    """g(x) = c - x^2 per row: the safe end of a closed bracket within the tolerance above
    sqrt(c), and the three other statuses."""
    c = jnp.asarray([0.3, 0.0, 2.0, 0.7])  # solved, safe at the start, unreachable, solved

    def g_and_slope(x):
        return c - x**2, -2.0 * x

    scanned = c[:, None] - GRID[None, :] ** 2
    x, g, iterations, status = jax.jit(lambda s: _roots.search(g_and_slope, GRID, s, 1e-6, 30))(
        scanned
    )
    assert status.tolist() == [Status.SOLVED, Status.SAFE_AT_ZERO, Status.UNREACHABLE,
                               Status.SOLVED]  # fmt: skip
    for i in (0, 3):
        root = float(jnp.sqrt(c[i]))
        assert root <= float(x[i]) <= root + 1e-6  # the safe end, within the tolerance
        assert float(g[i]) <= 0.0
    assert float(x[1]) == 0.0 and float(x[2]) == 1.0
    assert int(iterations.max()) < 30


def test_bracketed_search_returns_the_aux_value_of_its_answer():
    """The value carried beside g (the pre-spin solver's touchdown status) is the one computed at
    the returned x, for every status: here aux(x) = 10 x, so a value kept from an unsafe trial, or
    a scan point other than the answer, shows as a mismatch."""
    c = jnp.asarray([0.3, 0.0, 2.0, 0.7, 0.04])  # solved, at the start, unreachable, solved x 2

    def g_slope_aux(x):
        return c - x**2, -2.0 * x, 10.0 * x

    scanned = c[:, None] - GRID[None, :] ** 2
    aux_grid = jnp.broadcast_to(10.0 * GRID, scanned.shape)
    x, g, _, status, aux = jax.jit(
        lambda s, a: _roots.search(g_slope_aux, GRID, s, 1e-6, 30, a)
    )(scanned, aux_grid)
    assert status.tolist()[:3] == [Status.SOLVED, Status.SAFE_AT_ZERO, Status.UNREACHABLE]
    np.testing.assert_array_equal(aux, 10.0 * x)
    bare = jax.jit(lambda s: _roots.search(lambda x: g_slope_aux(x)[:2], GRID, s, 1e-6, 30))(
        scanned
    )
    for with_aux, without in zip((x, g, status), (bare[0], bare[1], bare[3]), strict=True):
        np.testing.assert_array_equal(with_aux, without)  # carrying aux changes nothing else


def test_bracketed_search_on_a_convex_function_with_roots_next_to_grid_points():
    """g(x) = exp(-5 x) - c, convex like the peak temperature in the pre-spin: Newton from the
    safe end overshoots past the bracket where the root lies just above a grid point. The chord
    through the scanned ends lands next to it; bisection fallbacks took 7-11 evaluations here."""
    roots = jnp.asarray([0.2003, 0.35, 0.6 + 1e-5, 0.9999])
    c = jnp.exp(-5.0 * roots)

    def g_and_slope(x):
        return jnp.exp(-5.0 * x) - c, -5.0 * jnp.exp(-5.0 * x)

    scanned = jnp.exp(-5.0 * GRID[None, :]) - c[:, None]
    x, g, iterations, status = jax.jit(lambda s: _roots.search(g_and_slope, GRID, s, 1e-6, 30))(
        scanned
    )
    assert (status == Status.SOLVED).all()
    assert (g <= 0.0).all()
    # the safe end within the tolerance above each root (float32: a few ulps of slack)
    assert ((x >= roots - 1e-7) & (x <= roots + 1e-6 + 1e-7)).all(), x
    assert int(iterations.max()) <= 5, iterations
