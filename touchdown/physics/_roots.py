"""The bracketed root search shared by the minimum pre-spin and the turbine sizing.

Both look, row by row, for the smallest x with g(x) <= 0 where g falls with x (the peak tread
temperature above t_crit falls with the pre-spin; the wheel-speed shortfall falls with the turbine
height). A coarse scan brackets the first crossing, then a safeguarded Newton iteration closes the
bracket [a, b] (g(a) > 0 >= g(b)) from both sides. The answer is always the safe end b.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp

from touchdown.core.status import Status


def first_crossing(grid, scanned, scanned_aux):
    """The bracket of the first safe grid point of each row.

    Args:
        grid: (n_scan,) increasing x values.
        scanned: (rows, n_scan) g at the grid.
        scanned_aux: (rows, n_scan) a value computed with g at the grid (see :func:`search`).

    Returns:
        (lower, upper, g_lower, g_upper, aux_upper, any_safe, safe_at_start), each (rows,): the
        last unsafe and the first safe grid point (both the first one if none is safe), g at
        both, aux at the upper one, whether any grid point is safe, whether the first is.
    """
    safe = scanned <= 0
    first = jnp.argmax(safe, axis=1)  # first safe grid point (0 if none is safe)
    before = jnp.maximum(first - 1, 0)
    rows = jnp.arange(scanned.shape[0])
    return (
        grid[before],
        grid[first],
        scanned[rows, before],
        scanned[rows, first],
        scanned_aux[rows, first],
        jnp.any(safe, axis=1),
        safe[:, 0],
    )


def bracketed_newton(
    g_and_slope, lower, upper, g_lower, g_upper, aux_upper, active, tolerance, max_iter
):
    """Close the brackets [lower, upper] of the ``active`` rows to ``tolerance``.

    ``g_and_slope(x)`` -> (g, dg/dx, aux), each (rows,): ``aux`` is any per-row value computed
    with g (e.g. the status of the touchdown behind it), kept for the safe end like g;
    ``aux_upper`` is its value at ``upper``. The first trial is the chord's zero through the
    bracket's ends (their g known from the scan: no derivative needed yet), then Newton from the
    last trial. A Newton step that leaves the bracket, or a slope that is not negative, falls
    back to the chord's zero of the current bracket, or to bisection where the last step was such
    a fallback already (so a bracket at least halves every two fallbacks). A convex g sends Newton
    from the safe end past the root, and past the bracket when the root lies near its unsafe
    end; the chord lands next to such a root, where bisection took several steps. A trial within
    tolerance/2 of an end probes tolerance/2 inside it, so the bracket closes from both sides.

    Returns:
        (b, g_b, aux_b, iterations, done): the safe end, g and aux there, evaluations of
        ``g_and_slope`` per row, and whether the bracket of the row is closed (inactive rows
        count as done).
    """
    n = lower.shape[0]

    def body(carry):
        a, b, g_a, g_b, aux_b, x, g, slope, fell_back, it, done = carry
        newton = x - g / slope
        # a step onto an end is kept: the clamp below makes it a probe next to that end
        valid = jnp.isfinite(newton) & (slope < 0) & (newton >= a) & (newton <= b)
        chord = b - g_b * (b - a) / (g_b - g_a)
        chord_ok = jnp.isfinite(chord) & (chord >= a) & (chord <= b) & ~fell_back
        trial = jnp.where(valid, newton, jnp.where(chord_ok, chord, 0.5 * (a + b)))
        half = 0.5 * tolerance
        trial = jnp.where(trial > b - half, b - half, trial)
        trial = jnp.where(trial < a + half, a + half, trial)
        g_new, d_new, aux_new = g_and_slope(trial)
        move = ~done
        unsafe = g_new > 0
        a = jnp.where(move & unsafe, trial, a)
        g_a = jnp.where(move & unsafe, g_new, g_a)
        b_new = jnp.where(move & ~unsafe, trial, b)
        g_b = jnp.where(move & ~unsafe, g_new, g_b)
        aux_b = jnp.where(move & ~unsafe, aux_new, aux_b)
        x = jnp.where(move, trial, x)
        g = jnp.where(move, g_new, g)
        slope = jnp.where(move, d_new, slope)
        fell_back = jnp.where(move, ~valid, fell_back)
        it = it + move.astype(it.dtype)
        done = done | (b_new - a <= tolerance)
        return a, b_new, g_a, g_b, aux_b, x, g, slope, fell_back, it, done

    def cond(carry):
        *_, it, done = carry
        return jnp.any(~done) & (jnp.max(it) < max_iter)

    # "Newton" from the safe end with the chord's slope: the first trial is the chord's zero
    chord_slope = (g_upper - g_lower) / (upper - lower)
    done0 = ~active | (upper - lower <= tolerance)
    no = jnp.zeros(n, bool)
    init = (lower, upper, g_lower, g_upper, aux_upper, upper, g_upper, chord_slope, no,
            jnp.zeros(n, jnp.int32), done0)  # fmt: skip
    _, b, _, g_b, aux_b, _, _, _, _, iterations, done = jax.lax.while_loop(cond, body, init)
    return b, g_b, aux_b, iterations, done


def search(g_and_slope, grid, scanned, tolerance, max_iter, scanned_aux=None):
    """The whole search: the first crossing of the scan, then the bracket closed by Newton.

    ``g_and_slope(x)`` -> (g, dg/dx), or (g, dg/dx, aux) where ``scanned_aux`` (rows, n_scan)
    gives aux at the grid: a per-row value computed with g (e.g. the status of the touchdown
    behind it), returned at x so that the caller need not evaluate x again.

    Returns:
        (x, g at x, iterations, status), each (rows,), and aux at x when ``scanned_aux`` is
        given: x is the grid's first point where that is already safe (status SAFE_AT_ZERO),
        its last where none is (UNREACHABLE), else the safe end of the closed bracket (SOLVED,
        or NOT_CONVERGED when ``max_iter`` ran out): codes of :class:`touchdown.core.status.Status`.
    """
    with_aux = scanned_aux is not None
    if not with_aux:
        scanned_aux = jnp.zeros(scanned.shape, jnp.int32)
        bare = g_and_slope

        def g_and_slope(x):
            return *bare(x), jnp.zeros(x.shape, jnp.int32)

    lower, upper, g_lower, g_upper, aux_upper, any_safe, safe_at_start = first_crossing(
        grid, scanned, scanned_aux
    )
    active = any_safe & ~safe_at_start
    b, g_b, aux_b, iterations, done = bracketed_newton(
        g_and_slope, lower, upper, g_lower, g_upper, aux_upper, active, tolerance, max_iter
    )
    x = jnp.where(safe_at_start, grid[0], jnp.where(any_safe, b, grid[-1]))
    g = jnp.where(safe_at_start, scanned[:, 0], jnp.where(any_safe, g_b, scanned[:, -1]))
    aux = jnp.where(any_safe, aux_b, scanned_aux[:, -1])  # b is grid[0] where that is safe
    solved, unconverged = int(Status.SOLVED), int(Status.NOT_CONVERGED)
    status = jnp.where(
        safe_at_start,
        int(Status.SAFE_AT_ZERO),
        jnp.where(any_safe, jnp.where(done, solved, unconverged), int(Status.UNREACHABLE)),
    )
    result = (x, g, iterations, status.astype(jnp.int32))
    return (*result, aux) if with_aux else result
