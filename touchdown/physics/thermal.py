"""Tread temperature: a graded depth grid attached to the tread, the explicit finite-volume
stencil, heat partition with the runway, and the reported temperature (docs/model.md §8).

The grid has ``n_theta`` columns around the circumference (each an arc R dtheta long and a strip
``b`` wide) and ``n_z`` cells in depth, graded geometrically from ``dz0`` at the surface to
``depth``, adiabatic at the bottom. The field is stored depth-major, ``(n_z, n_theta)``, so that
every depth layer is one contiguous vector around the wheel (the stencil then vectorises along
the long axis). Temperatures are in degC (the heat equation is linear, so the
offset from kelvin does not matter).
"""

from __future__ import annotations

import math

import jax
import jax.numpy as jnp
import numpy as np
from jax import lax
from jax.custom_derivatives import SymbolicZero

from touchdown.core.params import Params
from touchdown.physics._component import component
from touchdown.physics._smooth import safe_divide, safe_sqrt
from touchdown.physics.tyre import with_static_footprint

# --- grid (static, host side) ---------------------------------------------------------------------


def depth_cells(n_z: int, depth: float, dz0: float) -> np.ndarray:
    """Cell thicknesses [m], shape (n_z,): dz0 * r**i summing to ``depth`` (r >= 1 by bisection)."""
    if n_z * dz0 > depth * (1 + 1e-12):
        raise ValueError(
            f"numerics.depth = {depth:g} m is thinner than numerics.n_z * numerics.dz0 = "
            f"{n_z * dz0:g} m: must be at least that for a grid graded from the surface"
        )
    target = depth / dz0

    def total(r: float) -> float:
        return float(n_z) if r == 1.0 else (r**n_z - 1.0) / (r - 1.0)

    lo, hi = 1.0, 2.0
    while total(hi) < target:
        hi *= 2.0
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if total(mid) < target else (lo, mid)
    ratio = 0.5 * (lo + hi)
    cells = dz0 * ratio ** np.arange(n_z)
    return cells * (depth / cells.sum())


# --- patch and column geometry -----------------------------------------------------------------


def patch_overlap(rotation, sweep, patch_length, radius, n_theta: int):
    """Overlap o_j [m] of each tread column with the contact patch over a thermal step in which
    the wheel turns from ``rotation`` through ``sweep`` [rad] at a steady rate: its mean over
    the step, shape (n_theta,).

    Column j starts at s_j = R (theta_j + phi) measured from the bottom of the wheel and spans
    the arc a = R dtheta; the patch spans [-h, h], h = L/2, under the axle. The overlap of a
    column at s is o(s) = r(s + a + h) - r(s + a - h) - r(s + h) + r(s - h), r the ramp
    max(x, 0), so its mean over s in [s_0, s_0 + d] (d = R |sweep|) is the same sum of the ramp's
    means, f (r(x) + r(x + d)) / 2 with f = clip((x + d) / d, 0, 1) the share of [x, x + d]
    above 0: exact, the overlap itself where the wheel stands still (d = 0), continuous in phi
    and the sweep, and summing to L while L is shorter than half the circumference (L is
    clamped there). A mean at the step's mean angle instead (the midpoint rule) puts a turning
    wheel's heat in the wrong columns at the patch's edges, first order in the step.
    """
    circumference = 2.0 * jnp.pi * radius
    arc = circumference / n_theta
    half = 0.5 * jnp.minimum(patch_length, 0.5 * circumference)
    travel = jnp.abs(radius * sweep)  # the mean is the same turning either way
    low = jnp.minimum(rotation, rotation + sweep)
    # one scalar remainder, then at most one wrap per column (cheaper than a remainder each)
    offset = jnp.mod(radius * low + 0.5 * circumference, circumference)
    start = offset + arc * jnp.arange(n_theta, dtype=arc.dtype)
    start = jnp.where(start >= circumference, start - circumference, start) - 0.5 * circumference
    scale = jnp.maximum(travel, 1e-30)  # a wheel at rest: f is 0 or 1, its gradient 0

    def ramp_mean(x):
        end = x + travel
        return jnp.clip(end / scale, 0.0, 1.0) * 0.5 * (jnp.maximum(x, 0.0) + jnp.maximum(end, 0.0))

    overlap = (ramp_mean(start + arc + half) - ramp_mean(start + arc - half)
               - ramp_mean(start + half) + ramp_mean(start - half))  # fmt: skip
    # exact where the column stays clear of the patch's edges over the step: the sum of ramps
    # cancels to round-off there, not to 0 and the arc
    clear = (start >= half) | (start + travel + arc <= -half)
    inside = (start >= -half) & (start + travel + arc <= half)
    return jnp.where(clear, 0.0, jnp.where(inside, arc, jnp.maximum(overlap, 0.0)))


@jax.custom_jvp
def column_max(values):
    """Largest value of a profile, shape (n,) -> scalar; NaN if any value is NaN (as jnp.max).

    A tree of elementwise maxima: XLA's CPU max-reduction (a NaN-propagating compare and select
    per element) ran about 5x slower than a sum over the same columns (benchmarks/README.md).
    The derivative is jnp.max's (the mean tangent over the columns at the maximum), not the
    tree's, whose levels of selects cost more than the primal saved.
    """
    while values.shape[-1] > 1:
        half = values.shape[-1] // 2
        pairs = jnp.maximum(values[:half], values[half : 2 * half])
        values = jnp.concatenate([pairs, values[2 * half :]])
    return values[0]


@column_max.defjvp
def _column_max_jvp(primals, tangents):
    (values,), (d_values,) = primals, tangents
    peak = column_max(values)
    at_peak = values == peak
    return peak, jnp.sum(jnp.where(at_peak, d_values, 0.0)) / jnp.sum(at_peak, dtype=values.dtype)


#: block length of :func:`prefix_sum`
PREFIX_BLOCK = 16


def prefix_sum(values):
    """Inclusive cumulative sum of a profile, shape (n,).

    Within blocks of 16 as one product with a triangular matrix (highest precision: no
    reduced-precision matmul on a GPU), then the block totals' own cumulative sum. XLA's CPU
    cumsum is a reduce-window that took about 12 % of the whole model (benchmarks/README.md).
    """
    n = values.shape[-1]
    blocks = jnp.pad(values, (0, -n % PREFIX_BLOCK)).reshape(-1, PREFIX_BLOCK)
    upper = jnp.triu(jnp.ones((PREFIX_BLOCK, PREFIX_BLOCK), values.dtype))
    within = jnp.matmul(blocks, upper, precision=lax.Precision.HIGHEST)
    totals = within[:, -1]
    return (within + (jnp.cumsum(totals) - totals)[:, None]).reshape(-1)[:n]


def circular_window_mean(values, half_width):
    """Mean of a piecewise-constant periodic profile over a window centred on each column.

    ``values`` shape (n,) are column values; the window for column j spans
    [j + 1/2 - half_width, j + 1/2 + half_width] in column units, partial columns weighted by
    overlap. Differentiable in ``half_width``.

    Both window ends sit at the same offset from every column, so each end is one whole-column
    shift (a dynamic slice of the doubled profile) plus a fraction: no per-column gather.
    """
    n = values.shape[-1]
    cumulative = prefix_sum(values)  # cumulative[i] = sum of values[0..i]
    total = cumulative[-1]
    column = jnp.arange(n, dtype=jnp.int32)

    def integral(offset):
        # integral of the profile from 0 to j + offset, for every column j
        whole = jnp.floor(offset)
        frac = offset - whole
        shift = jnp.mod(whole, n).astype(jnp.int32)  # column j + whole wraps to (j + shift) % n
        turns = jnp.floor(whole / n) + (column + shift >= n).astype(values.dtype)
        before = jnp.concatenate([jnp.zeros_like(values[:1]), cumulative[:-1]])
        doubled_before = jnp.concatenate([before, before])
        doubled_values = jnp.concatenate([values, values])
        at = lax.dynamic_slice_in_dim(doubled_before, shift, n)
        part = lax.dynamic_slice_in_dim(doubled_values, shift, n)
        return turns * total + at + frac * part

    upper = integral(0.5 + half_width)
    lower = integral(0.5 - half_width)
    return (upper - lower) / (2.0 * half_width)


def window_weights(column, half_width, n: int):
    """Weight (n,) of every column in the window mean at ``column`` (a whole index): the
    window's overlap with the column, all its periodic copies counted, over the window's length
    2 ``half_width`` (in column units; sums to 1). A row of :func:`circular_window_mean`'s
    linear map, in closed form."""
    centre = jnp.asarray(column, half_width.dtype) + 0.5
    k = jnp.arange(n, dtype=half_width.dtype)

    def covered(x):  # length of the copies of column k in [0, x], for every k
        turns = jnp.floor(x / n)
        return turns + jnp.clip(x - n * turns - k, 0.0, 1.0)

    return (covered(centre + half_width) - covered(centre - half_width)) / (2.0 * half_width)


@jax.custom_jvp
def window_max(values, half_width):
    """Largest window mean of a periodic profile: ``column_max(circular_window_mean(...))``.

    Its derivative is the window weights of the first column at the maximum against the
    profile's tangent (one pass over n columns), not the tangent of every window mean, of which
    the maximum reads one (a prefix sum, shifts and the maxima's masks). At a tie this takes the
    first column's tangent (jnp.max would take the mean over the tied columns): a choice among
    the one-sided derivatives, on a set of measure zero.
    """
    return column_max(circular_window_mean(values, half_width))


def _window_max_jvp(primals, tangents):
    (values, half_width), (d_values, d_half_width) = primals, tangents
    n = values.shape[-1]
    means = circular_window_mean(values, half_width)
    peak = column_max(means)
    # an int32 min-reduce: XLA:CPU vectorises it (a float one, NaN-aware, took 4x as long; an
    # int64 one, under x64, longer still)
    first = jnp.min(jnp.where(means == peak, jnp.arange(n, dtype=jnp.int32), n))
    d_peak = jnp.zeros_like(peak)
    if not isinstance(d_values, SymbolicZero):
        d_peak = d_peak + jnp.sum(window_weights(first, half_width, n) * d_values)
    if not isinstance(d_half_width, SymbolicZero):
        # the window's length moves too (a fit of l_rep or of the radius): the first column's
        # mean differentiated in it
        def at_first(h):
            return circular_window_mean(values, h)[first]

        d_peak = d_peak + jax.jvp(at_first, (half_width,), (d_half_width,))[1]
    return peak, d_peak


# symbolic zeros: a jvp in the pre-spin alone skips the half-width term
window_max.defjvp(_window_max_jvp, symbolic_zeros=True)


def depth_weights(cells, report_depth):
    """Weights (n_z,) of the volume mean over [0, d_rep]; partial cells by overlap; sum to 1."""
    tops = jnp.concatenate([jnp.zeros_like(cells[:1]), jnp.cumsum(cells)[:-1]])
    return jnp.clip(report_depth - tops, 0.0, cells) / report_depth


def reported_temperature(temperature, cells, params: Params, arc):
    """T_rep [degC] per column, shape (n_theta,): volume mean d_rep deep and l_rep long."""
    return circular_window_mean(*_depth_mean(temperature, cells, params, arc))


def reported_and_hottest(temperature, cells, params: Params, arc):
    """(T_rep per column, its maximum T_hot) [degC]; the maximum through :func:`window_max`,
    whose tangent costs one pass over the columns."""
    column_mean, half_width = _depth_mean(temperature, cells, params, arc)
    return circular_window_mean(column_mean, half_width), window_max(column_mean, half_width)


def _depth_mean(temperature, cells, params: Params, arc):
    """The field's mean over d_rep per column (n_theta,), and the window's half-length in
    columns."""
    weights = depth_weights(cells, params.thermal.report_depth)
    # a contraction, not a broadcast product and sum: the XLA:CPU of JAX 0.11 and 0.12 hands that
    # pattern to YNNPACK with the weights materialised across the field (the model 1.4-1.5x
    # slower; on 0.12 the pre-spin solver's memory grew without bound); the dot is as fast as
    # 0.10's sum on all three (benchmarks/README.md, JAX versions)
    column_mean = jnp.matmul(weights, temperature, precision=lax.Precision.HIGHEST)
    return column_mean, 0.5 * params.thermal.report_length / arc


# --- heat partition and the stencil -------------------------------------------------------------


#: liquid water at 20 degC: conductivity [W/(m K)], density [kg/m^3], specific heat [J/(kg K)]
#: (the runway's water in the patch, docs/model.md §18)
WATER = (0.598, 998.0, 4182.0)


def effusivity(conductivity, density, specific_heat):
    """Thermal effusivity e = sqrt(k rho c) [J/(m^2 K s^0.5)]."""
    return jnp.sqrt(conductivity * density * specific_heat)


def _no_uptake(contact_fraction):
    # no uptake as a constant, not as 0 * contact_fraction: its tangent is then a symbolic zero,
    # and a jvp skips the implicit surface cell's quotient rule (same primal, bit for bit)
    return jnp.zeros_like(contact_fraction)


def _runway_effusivity(params: Params, water_share):
    """The counter-face's effusivity: the runway's, or on water (``water_share``, the share of
    the patch where water holds the tread off the runway; None: no water) (1 - s) e_r + s e_w,
    the water film (:data:`WATER`, at t_runway) under that share (both faces see the same dwell
    time)."""
    th = params.thermal
    runway_e = effusivity(th.runway_conductivity, th.runway_density, th.runway_specific_heat)
    if water_share is not None:
        runway_e = (1.0 - water_share) * runway_e + water_share * effusivity(*WATER)
    return runway_e


# The heat partition (option ``thermal.partition``). Each component's ``heating`` gives the
# linearised heat input at the surface face of each column: the areal flux into column j's face
# is ``source - uptake * (T_1 + T_1_new) / 2`` [W/m^2], where ``contact_fraction`` (n_theta,)
# is the share of the column's area under the patch and ``flux`` [W/m^2] the mean friction flux
# over the patch. ``uptake_bound`` is the largest uptake a row's column can see [W/(m^2 K)], for
# the thermal step's stability limit (NumPy, per row).


@component("thermal.partition", "fixed")
class FixedPartition:
    """q_tread = eta q; no uptake."""

    def uptake_bound(self, params: Params, cells, model):
        return np.zeros_like(np.asarray(params.thermal.tread_conductivity, dtype=float))

    def heating(self, flux, contact_fraction, patch_length, cells, params: Params,
                water_share=None):  # fmt: skip
        return contact_fraction * params.thermal.eta * flux, _no_uptake(contact_fraction)


@component("thermal.partition", "effusivity")
class EffusivityPartition:
    """q_tread = eta q with eta = e_t / (e_t + e_r) (:func:`_runway_effusivity`); no uptake."""

    def uptake_bound(self, params: Params, cells, model):
        return np.zeros_like(np.asarray(params.thermal.tread_conductivity, dtype=float))

    def heating(self, flux, contact_fraction, patch_length, cells, params: Params,
                water_share=None):  # fmt: skip
        th = params.thermal
        runway_e = _runway_effusivity(params, water_share)
        tread_e = effusivity(th.tread_conductivity, th.tread_density, th.tread_specific_heat)
        return (
            contact_fraction * flux * tread_e / (tread_e + runway_e),
            _no_uptake(contact_fraction),
        )


@component("thermal.partition", "contact")
class ContactPartition:
    """The runway is a sink at t_runway through h_r = (sqrt(pi)/2) e_r / sqrt(L / v), in series
    with the half surface cell (T_s = T_1 + q dz_1 / (2k)), taken at the step's mean T_1
    (:func:`stencil_step`)."""

    def heating(self, flux, contact_fraction, patch_length, cells, params: Params,
                water_share=None):  # fmt: skip
        th = params.thermal
        runway_e = _runway_effusivity(params, water_share)
        dwell = patch_length / params.landing.speed
        runway_resistance = safe_sqrt(dwell) / (0.5 * math.sqrt(math.pi) * runway_e)  # 1 / h_r
        half_cell = cells[0] / (2.0 * th.tread_conductivity)
        conductance = 1.0 / (runway_resistance + half_cell)
        source = contact_fraction * conductance * (
            flux * runway_resistance + params.landing.t_runway
        )
        return source, contact_fraction * conductance

    def uptake_bound(self, params: Params, cells, model):
        """The uptake of a fully covered column at the load whose footprint just reaches the
        tyre's width (below it the patch's width, and so its share of the strip, grows faster
        than its runway resistance; above it only the resistance grows), against the more
        effusive of the runway and water (on a wet row the water's share is between)."""
        th, tyre = params.thermal, params.tyre
        runway_e = np.maximum(
            np.asarray(effusivity(th.runway_conductivity, th.runway_density,
                                  th.runway_specific_heat), dtype=float),
            float(effusivity(*WATER)),
        )  # fmt: skip
        width = np.asarray(tyre.width, dtype=float)
        dwell = np.asarray(tyre.footprint_ratio, dtype=float) * width / np.asarray(
            params.landing.speed, dtype=float)  # fmt: skip
        band = np.asarray(with_static_footprint(params, model).thermal.band_width, dtype=float)
        share = 0.25 * math.pi * width / band  # A_c / (L b) of the elliptic footprint
        resistance = np.sqrt(dwell) / (0.5 * math.sqrt(math.pi) * runway_e)
        half_cell = cells[0] / (2.0 * np.asarray(th.tread_conductivity, dtype=float))
        return share / (resistance + half_cell)


def stencil_step(temperature, source, uptake, air_fraction, cells, params: Params, dt,
                 outside=None):  # fmt: skip
    """One explicit finite-volume step of the tread grid.

    Args:
        temperature: [degC], shape (n_z, n_theta).
        source, uptake: surface heat input ``source - uptake * (T_1 + T_1_new) / 2`` [W/m^2],
            (n_theta,).
        air_fraction: share of each column's area outside the patch, (n_theta,).
        cells: cell thicknesses [m], (n_z,).
        dt: thermal step [s].
        outside: (conductance [W/(m^2 K)] from the surface cell's centre, sink temperature
            [degC]) of the tread outside the patch (:func:`film_conductance`); None: air,
            ``thermal.h_air`` at ``t_air`` from the surface cell (its Biot number h dz_1 / 2k
            is about 0.001, so the half cell's resistance is left out).

    Returns:
        (new temperature, net areal heat input into the tread through the surface [W/m^2] split as
        (friction/runway input, convection loss), each (n_theta,)).
    """
    th = params.thermal
    capacity = th.tread_density * th.tread_specific_heat * cells
    link = th.tread_conductivity / (0.5 * (cells[:-1] + cells[1:]))
    down = link[:, None] * (temperature[:-1] - temperature[1:])  # flux from cell i to i + 1
    zero = jnp.zeros_like(temperature[:1])
    into_cell = jnp.concatenate([zero, down]) - jnp.concatenate([down, zero])
    h_out, t_out = (th.h_air, params.landing.t_air) if outside is None else outside
    convection = h_out * air_fraction * (temperature[0] - t_out)
    # the surface cell's explicit value, from the field itself: the new field is then one fused
    # elementwise pass over the old one
    explicit_top = temperature[0] - dt * down[0] / capacity[0]
    # the runway's uptake at the step's mean surface-cell temperature (trapezoidal): the
    # implicit end alone (backward Euler) under-heated the tread by a first-order error that
    # set the thermal step under `contact` (docs/model.md §8, Thermal sub-stepping)
    half_uptake = 0.5 * uptake
    gain = source - convection - half_uptake * temperature[0]
    top = (explicit_top + dt * gain / capacity[0]) / (1.0 + dt * half_uptake / capacity[0])
    heat_input = source - half_uptake * (temperature[0] + top)
    # padded onto the surface row, not selected there: a fused update then evaluates the surface
    # input once per column (pad's branch), not per cell (a select evaluates both sides), when
    # nothing else reads it (e.g. a tangent whose other uses are pruned; benchmarks/README.md)
    below_surface = temperature.shape[0] - 1
    into_cell = into_cell + jnp.pad((heat_input - convection)[None], ((0, below_surface), (0, 0)))
    # a reciprocal per depth row and a multiply per cell: XLA:CPU keeps a divide per cell as
    # written, and each of a jvp's field updates took 7-9 us longer for it
    return temperature + into_cell * (dt / capacity)[:, None], heat_input, convection


def film_conductance(h, cells, params: Params):
    """A surface coefficient ``h`` [W/(m^2 K)] in series with the half surface cell, from the
    cell's centre [W/(m^2 K)]: a water film's h makes the half cell's Biot number 0.04 or more."""
    return h / (1.0 + h * cells[0] / (2.0 * params.thermal.tread_conductivity))


def surface_face_temperature(temperature, net_flux, cells, params: Params):
    """Resolved surface temperature T_1 + q dz_1 / (2k) [degC], (n_theta,)."""
    return temperature[0] + net_flux * cells[0] / (2.0 * params.thermal.tread_conductivity)


def column_weights(rotation, sweep, patch_length, params: Params, n_theta: int):
    """Share of the patch heat each column takes, o_j / L (sums to 1), and o_j / (R dtheta),
    over a step that turns the wheel from ``rotation`` through ``sweep`` [rad]
    (:func:`patch_overlap`)."""
    radius = params.tyre.radius
    arc = 2.0 * jnp.pi * radius / n_theta
    # materialised once: XLA otherwise recomputes it (a remainder and selects per column)
    # inside each of its three consumers
    overlap = patch_overlap(rotation, sweep, patch_length, radius, n_theta)
    overlap = lax.optimization_barrier(overlap)
    return safe_divide(overlap, jnp.sum(overlap)), overlap / arc, arc
