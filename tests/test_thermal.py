"""Tread heat (docs/model.md §8): conservation, the semi-infinite slab, the column geometry, the
reported temperature's window and maximum, the partitions, convergence, gradients."""

import math

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from helpers import PHYSICAL, SMALL, TINY, check_gradients, scenario, with_value
from jax import lax

import touchdown as td
from touchdown.physics import thermal


def test_heat_is_conserved_and_matches_the_mechanics(small):
    rows = [{"prespin": p, "thermal.partition": "fixed"} for p in (0.0, 0.5)] + [{}]
    out = td.simulate(rows, overrides=small)
    # stored + lost = put in, to round-off (the stencil is conservative)
    np.testing.assert_allclose(
        out["tread_heat_stored_j"] + out["convection_loss_j"], out["tread_energy_j"], rtol=1e-9
    )
    # `fixed`: what enters the tread is eta times the friction work of the mechanics
    fixed = out.iloc[:2]
    np.testing.assert_allclose(fixed["tread_energy_j"], 0.9 * fixed["friction_energy_j"], rtol=1e-9)
    # `contact` (the default): the runway takes a share, so the tread gets less than all of it
    assert 0 < out["tread_energy_j"][2] < out["friction_energy_j"][2]


def _slab_surface(flux, duration, dt, params):
    cells = jnp.asarray(thermal.depth_cells(16, 4e-3, 1e-5))
    temperature = jnp.zeros((cells.size, 1))  # depth-major (n_z, n_theta)
    source = jnp.full((1,), flux)
    zero = jnp.zeros((1,))
    no_air = with_value(params, "thermal.h_air", jnp.asarray(0.0))

    def body(t, _):
        t, heat, _ = thermal.stencil_step(t, source, zero, zero, cells, no_air, dt)
        return t, thermal.surface_face_temperature(t, heat, cells, no_air)[0]

    _, surface = lax.scan(body, temperature, None, length=round(duration / dt))
    return np.asarray(surface)


def test_semi_infinite_slab_under_constant_flux():
    params, _ = scenario()
    flux, dt, duration = 2e6, 1e-4, 0.2
    surface = _slab_surface(flux, duration, dt, params)
    k, rho, c = 0.25, 1125.0, 1900.0
    t = dt * np.arange(1, surface.size + 1)
    exact = 2 * flux * np.sqrt(t / math.pi) / math.sqrt(k * rho * c)
    late = t > 0.01  # after the first few steps have resolved the surface cell
    np.testing.assert_allclose(surface[late], exact[late], rtol=0.02)


def test_rolling_wheel_heats_every_column_alike_and_a_skid_only_the_patch():
    """Steps of a turning wheel's column means (each over its step's sweep) that make up one
    turn heat every column exactly alike: their sum is the overlap's integral over the turn (a
    mean at each step's mid angle left up to 5 % between columns). A still wheel heats the
    patch's columns only."""
    params, _ = scenario()
    n_theta, length, steps = 256, 0.5, 519  # 0.0121 rad a step: 0.4 ms at 30 rad/s
    dphi = 2 * math.pi / steps
    turns = np.arange(steps) * dphi
    share = jax.vmap(lambda phi: thermal.column_weights(phi, dphi, length, params, n_theta)[0])(
        turns
    )
    per_column = np.asarray(jnp.sum(share, axis=0)) / steps
    np.testing.assert_allclose(per_column, 1.0 / n_theta, rtol=1e-9)
    still, _, arc = thermal.column_weights(jnp.asarray(0.3), 0.0, length, params, n_theta)
    heated = np.flatnonzero(np.asarray(still) > 0)
    assert heated.size <= math.ceil(length / float(arc)) + 1
    np.testing.assert_allclose(float(jnp.sum(still)), 1.0, rtol=1e-12)


@pytest.mark.parametrize("sweep", [0.05, -0.04, 0.2, 1e-9])
def test_a_columns_overlap_is_its_mean_over_the_steps_turn(sweep):
    """The closed form of the mean overlap over a step's sweep against a 4001-point quadrature
    of the still wheel's overlap (its error, 1e-6 m, is the quadrature's), summing to L; its
    derivative in the sweep is finite where the wheel stands still."""
    radius, length, n = jnp.asarray(0.65), jnp.asarray(0.5), 256
    mean = thermal.patch_overlap(jnp.asarray(1.7), jnp.asarray(sweep), length, radius, n)
    quadrature = np.mean([np.asarray(thermal.patch_overlap(jnp.asarray(1.7 + f * sweep), 0.0,
                                                             length, radius, n))
                          for f in np.linspace(0.0, 1.0, 4001)], axis=0)  # fmt: skip
    np.testing.assert_allclose(mean, quadrature, atol=2e-6)
    np.testing.assert_allclose(float(jnp.sum(mean)), 0.5, rtol=1e-12)
    slope = jax.grad(lambda d: thermal.patch_overlap(1.7, d, length, radius, n)[100])(0.0)
    assert np.isfinite(slope)


@pytest.mark.parametrize("n", [pytest.param(8, marks=pytest.mark.slow), 17,
                               pytest.param(256, marks=pytest.mark.slow)])  # fmt: skip
def test_window_mean_prefix_sum_and_max_against_direct_sums(n):
    rng = np.random.default_rng(n)
    values = rng.normal(100.0, 30.0, n)
    np.testing.assert_allclose(
        thermal.prefix_sum(jnp.asarray(values)), np.cumsum(values), rtol=1e-13
    )
    for half in (0.3, 2.75, 0.5 * n - 0.2, 1.3 * n):  # less than a column to more than a turn
        direct = []
        for j in range(n):
            lo, hi = j + 0.5 - half, j + 0.5 + half
            ks = np.arange(math.floor(lo), math.ceil(hi))
            overlap = np.minimum(ks + 1, hi) - np.maximum(ks, lo)
            direct.append(np.sum(values[ks % n] * overlap) / (hi - lo))
        window = thermal.circular_window_mean(jnp.asarray(values), jnp.asarray(half))
        np.testing.assert_allclose(window, direct, rtol=1e-12)
    assert float(thermal.column_max(jnp.asarray(values))) == values.max()
    # its derivative is jnp.max's, ties included (the mean tangent over the maxima)
    tangent = jnp.asarray(rng.normal(size=n))
    for profile in (jnp.asarray(values), jnp.ones(n)):
        got = jax.jvp(thermal.column_max, (profile,), (tangent,))[1]
        np.testing.assert_allclose(got, jax.jvp(jnp.max, (profile,), (tangent,))[1], rtol=1e-14)
    values[n // 3] = np.nan
    assert np.isnan(float(thermal.column_max(jnp.asarray(values))))


@pytest.mark.slow
@pytest.mark.parametrize("n", [8, 17, 256])
def test_window_max_and_its_tangent_against_the_window_means(n):
    """window_max is the largest window mean; its tangent, from the closed-form weights of the
    first column at the maximum, is that column's window mean differentiated, in the profile
    and in the window's length, for windows from under a column to more than a turn."""
    rng = np.random.default_rng(n)
    values = jnp.asarray(rng.normal(100.0, 30.0, n))
    d_values = jnp.asarray(rng.normal(size=n))
    for half in (0.3, 2.75, 0.5 * n - 0.2, 1.3 * n):
        half = jnp.asarray(half)
        means = thermal.circular_window_mean(values, half)
        rows = jax.jacfwd(thermal.circular_window_mean)(values, half)  # the window's linear map
        weights = jnp.stack([thermal.window_weights(jnp.asarray(j), half, n) for j in range(n)])
        np.testing.assert_allclose(weights, rows, atol=1e-13)
        top = int(jnp.argmax(means))

        def top_mean(v, h, top=top):
            return thermal.circular_window_mean(v, h)[top]

        assert float(thermal.window_max(values, half)) == float(jnp.max(means))
        for d_half in (0.0, 0.37):  # a zero tangent in the length is a symbolic zero inside
            args, tangents = (values, half), (d_values, jnp.asarray(d_half))
            got = jax.jvp(thermal.window_max, args, tangents)[1]
            np.testing.assert_allclose(got, jax.jvp(top_mean, args, tangents)[1], rtol=1e-12)
        got = jax.jvp(lambda h: thermal.window_max(values, h), (half,), (jnp.asarray(1.0),))[1]
        # (atol: past a turn the mean hardly moves with the length, ~1e-13 K per column)
        expected = jax.grad(top_mean, argnums=1)(values, half)
        np.testing.assert_allclose(got, expected, rtol=1e-12, atol=1e-11)


@pytest.mark.slow
def test_partition_options_agree_with_each_other(small):
    e_t = math.sqrt(0.25 * 1125 * 1900)
    e_r = math.sqrt(1.4 * 2300 * 880)
    rows = [
        {"thermal.partition": "effusivity"},
        {"thermal.partition": "fixed", "thermal.eta": e_t / (e_t + e_r)},
        {"thermal.partition": "contact", "thermal.runway_conductivity": 1e-12},
        {"thermal.partition": "fixed", "thermal.eta": 1.0},
    ]
    out = td.simulate(rows, overrides=small)
    for metric in ("peak_temp_c", "wear_g", "tread_energy_j"):
        np.testing.assert_allclose(out[metric][0], out[metric][1], rtol=1e-9)
        np.testing.assert_allclose(out[metric][2], out[metric][3], rtol=1e-4)


def test_contact_partition_feels_the_runway(small):
    contact = {"thermal.partition": "contact"}
    out = td.simulate(
        [{**contact, "t_runway": 10.0}, {**contact, "t_runway": 60.0}], overrides=small
    )
    assert out["peak_temp_c"][1] > out["peak_temp_c"][0]
    # a tread hotter than the runway, rolling with almost no slip (the whole wheel pre-spun),
    # cools in contact
    hot = td.simulate([{**contact, "prespin": 1.0, "t_tread0": 120.0}], preset=PHYSICAL,
                      overrides=small)  # fmt: skip
    assert hot["tread_energy_j"][0] < 0
    assert hot["tread_heat_stored_j"][0] < 0


#: refinements of the default resolution (40 sub-steps of 10 us, a 0.4 ms thermal step)
CONVERGENCE = {
    "base": {},
    "substep": {"numerics.thermal_every": 5},
    "dt": {"numerics.dt": 5e-6, "numerics.thermal_every": 80},
    "n_theta": {"numerics.n_theta": 512},
    "n_z": {"numerics.n_z": 24},
}
#: the surface cell halved and halved again (a thinner cell lowers the stable thermal step too)
SURFACE_CELLS = [
    {},
    {"numerics.dz0": 5e-6, "numerics.n_z": 20, "numerics.thermal_every": 10},
    {"numerics.dz0": 2.5e-6, "numerics.n_z": 24, "numerics.thermal_every": 2},
]


@pytest.mark.slow
def test_default_resolution_is_converged():
    """Each refinement of the default resolution but the surface cell's (below) changes the
    headline metrics by less than the stated tolerances: 1 % peak reported temperature rise, 3 %
    peak surface rise, 1 % wear."""
    rows = [{**r, "prespin": p} for p in (0.0, 0.5) for r in CONVERGENCE.values()]
    out = td.simulate(rows)
    n = len(CONVERGENCE)
    for start in (0, n):
        for i, name in enumerate(CONVERGENCE, start=start):
            _assert_converged(out.iloc[start], out.iloc[i], name)


@pytest.mark.slow
def test_the_surface_cell_converges_at_first_order_under_runway_contact():
    """The `contact` coupling reads the surface face through the surface cell, and that is where
    the default resolution is coarsest: halving dz0 (10, 5, 2.5 um) moves the peak reported rise
    by 1.83 and then 0.93 K at the nominal landing, first order (a ratio near 2), so the default
    under-states the refined rise by 3.7 K (6 %) for the static wheel and 1.2 K (9 % of a 13.9 K
    rise) half pre-spun (docs/model.md §8). Guarded here: the order stays between 1.5 and 2.5,
    and the default's error against the Richardson extrapolation below 12 % of the rise and
    5 K."""
    rows = [{**r, "prespin": p} for p in (0.0, 0.5) for r in SURFACE_CELLS]
    out = td.simulate(rows, precision="float64")
    for start in (0, 3):
        coarse, medium, fine = (out["peak_temp_c"][start + k] - 22.0 for k in range(3))
        ratio = (medium - coarse) / (fine - medium)
        assert 1.5 < ratio < 2.5, (start, coarse, medium, fine)
        limit = fine + (fine - medium) / (ratio - 1.0)
        assert 0 < limit - coarse < min(0.12 * limit, 5.0), (start, coarse, limit)


def test_every_partition_takes_the_same_thermal_step_and_a_given_one_wins():
    """`contact` (the default) takes the 40 sub-steps of the others: its runway uptake at the
    step's mean surface temperature needs no shorter step (docs/model.md §8)."""
    rows = [{}, {"numerics.thermal_every": 5}, {"thermal.partition": "fixed"},
            {"thermal.partition": "effusivity", "numerics.thermal_every": 50}]  # fmt: skip
    assert td.build_table(rows)["numerics.thermal_every"].tolist() == [40, 5, 40, 50]


def _assert_converged(base, fine, name):
    for metric, rtol in [("peak_temp_c", 0.01), ("peak_surface_temp_c", 0.03)]:
        rise, rise_fine = base[metric] - 22.0, fine[metric] - 22.0
        assert abs(rise - rise_fine) <= rtol * rise_fine, (name, metric, rise, rise_fine)
    assert abs(base["wear_g"] - fine["wear_g"]) <= 0.01 * fine["wear_g"], name


@pytest.mark.slow
def test_float32_reported_temperature_and_wear_agree_with_float64():
    """At the default resolution (the coarse grid's check: test_simulate)."""
    rows = [{"prespin": p} for p in (0.0, 0.5)]
    f64 = td.simulate(rows, precision="float64")
    f32 = td.simulate(rows, precision="float32")
    np.testing.assert_allclose(f32["peak_temp_c"], f64["peak_temp_c"], atol=1.0)
    np.testing.assert_allclose(f32["wear_g"], f64["wear_g"], rtol=0.01)


@pytest.mark.slow
@pytest.mark.parametrize("name", ["prespin", "tyre.inertia", "thermal.report_depth"])
def test_thermal_gradients_match_finite_differences(name):
    """Forward mode against central differences and reverse mode against forward mode, for the
    exact peak, its smooth form and the wear, on the physical preset's rigid wheel."""
    params, config = scenario({"prespin": 0.3}, preset=PHYSICAL, **SMALL)
    metrics = ("peak_temp_c", "smooth_peak_temp_c", "wear_g")

    x0 = float(td.params_to_flat(params)[name])
    check_gradients(params, config, name, metrics, step=1e-6 * max(abs(x0), 1e-3), rtol=1e-3)


@pytest.mark.slow  # over 10 s: the fast tier keeps a shorter test of the same module
def test_forward_mode_derivatives_in_the_prespin_match_finite_differences():
    """The fast tier's derivative check: the tangent of the peak, its smooth form and the wear
    in the pre-spin against central differences (float64, a coarse grid and a short horizon;
    the three parameters and reverse mode are the full suite's)."""
    params, config = scenario({"prespin": 0.3}, preset=PHYSICAL, **TINY)
    metrics = ("peak_temp_c", "smooth_peak_temp_c", "wear_g")

    def f(x):
        out, _ = td.simulate_scenario(with_value(params, "prespin", x), config)
        return jnp.stack([out[m] for m in metrics])

    x0, h = jnp.asarray(0.3), 1e-6
    fd = (f(x0 + h) - f(x0 - h)) / (2 * h)
    forward = jax.jvp(f, (x0,), (jnp.ones_like(x0),))[1]
    assert np.all(np.abs(np.asarray(fd)) > 0)
    np.testing.assert_allclose(forward, fd, rtol=1e-3)


def _runway_1d(alpha, capacity, tau, *, flux=None, rise=None, cells=2000, steps=4000):
    """A semi-infinite runway's 1-D transient over ``tau`` [s] (Crank-Nicolson on 1 mm, far
    deeper than sqrt(alpha tau) ~ 70 um): under a surface ``flux`` [W/m^2], the surface rise at
    each step's end [K]; held at a surface ``rise`` [K], the heat taken in [J/m^2]."""
    from scipy.linalg import solve_banded

    dz, dt = 1e-3 / cells, tau / steps
    r = alpha * dt / dz**2
    n = cells
    # finite volumes, adiabatic bottom; a held surface is a fixed value half a cell above
    diag = np.full(n, 2.0 * r)
    diag[-1] = r
    diag[0] = 3.0 * r if rise is not None else r
    lower, upper = np.full(n, -r), np.full(n, -r)
    ab = np.zeros((3, n))
    ab[0, 1:], ab[1], ab[2, :-1] = 0.5 * upper[:-1], 1.0 + 0.5 * diag, 0.5 * lower[1:]
    temperature, surface = np.zeros(n), []
    for _ in range(steps):
        rhs = temperature - 0.5 * diag * temperature
        rhs[1:] += 0.5 * r * temperature[:-1]
        rhs[:-1] += 0.5 * r * temperature[1:]
        if rise is not None:
            rhs[0] += 2.0 * r * rise  # both halves of the step at the held value
        else:
            rhs[0] += flux * dt / (capacity * dz)
        temperature = solve_banded((1, 1), ab, rhs)
        surface.append(temperature[0] + (0.5 * flux * dz / (alpha * capacity) if flux else 0.0))
    return np.asarray(surface) if rise is None else capacity * dz * temperature.sum()


def test_the_runway_conductance_against_jaegers_moving_source():
    """The runway side of `contact` (docs/model.md §8): at a touchdown's speeds the runway's
    Peclet number v L / (4 alpha) is above 1e5, so a runway point under the patch is a 1-D
    transient over its dwell tau = L / v (Jaeger's fast moving source). A fine 1-D runway gives:
    under a uniform flux q, the trailing edge's rise 2 q sqrt(tau / pi) / e = q / h_r, the law's
    (within 1 %), and a patch-mean rise 2/3 of it; held at a uniform rise, the mean flux over the
    patch 2 e dT / sqrt(pi tau) = (4 / pi) h_r dT (within 1 %): the law's conductance matches the
    flash temperature's maximum and is pi / 4 = 0.785 of a uniform surface temperature's."""
    params, _ = scenario()
    th = params.thermal
    k, rho, c = (float(x) for x in (th.runway_conductivity, th.runway_density,
                                    th.runway_specific_heat))  # fmt: skip
    alpha, capacity, e = k / (rho * c), rho * c, math.sqrt(k * rho * c)
    assert min(v * length / (4 * alpha) for v in (20.0, 90.0) for length in (0.1, 0.6)) > 1e5
    length, speed = 0.5, 75.6
    tau = length / speed
    params = with_value(params, "speed", jnp.float64(speed))
    _, uptake = thermal.ContactPartition().heating(
        jnp.float64(0.0), jnp.float64(1.0), jnp.float64(length), jnp.asarray([1e-15]), params
    )
    h_r = float(uptake)  # the law's runway conductance (the half cell made negligible)
    q = 1e7  # W/m^2
    surface = _runway_1d(alpha, capacity, tau, flux=q)
    np.testing.assert_allclose(surface[-1], 2 * q * math.sqrt(tau / math.pi) / e, rtol=1e-2)
    np.testing.assert_allclose(surface[-1], q / h_r, rtol=1e-2)
    np.testing.assert_allclose(surface.mean() / surface[-1], 2 / 3, rtol=1e-2)
    taken = _runway_1d(alpha, capacity, tau, rise=1000.0)
    np.testing.assert_allclose(taken / tau, 2 * e * 1000.0 / math.sqrt(math.pi * tau), rtol=1e-2)
    np.testing.assert_allclose(taken / tau / 1000.0, 4 / math.pi * h_r, rtol=1e-2)
