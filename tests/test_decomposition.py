"""The tread rubber's decomposition (docs/model.md §22): energy with the heat of decomposition,
the off switch, the kinetics against their closed form, convergence under refinement, the
derivatives, the criteria and refused inputs."""

import math

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from helpers import check_gradients, scenario, with_value
from jax import lax

import touchdown as td
from touchdown.physics import thermal
from touchdown.physics.decomposition import GAS_CONSTANT, REACTING_DEPTH, ArrheniusDecomposition
from touchdown.physics.model import model_of

ON = {"thermal.decomposition_model": "arrhenius"}


def test_off_decomposes_nothing_and_on_conserves_energy():
    """Off: no rubber decomposes, the rubber lost is the wear. On: the heat into the tread is
    what it stores, what the air takes and what the decomposition absorbs (float64: 1e-9)."""
    off = td.simulate([{}], precision="float64").iloc[0]
    assert off["decomposed_g"] == 0 and off["rubber_lost_g"] == off["wear_g"]
    on = td.simulate([{}], overrides=ON, precision="float64").iloc[0]
    assert on["decomposed_g"] > 1.0 and on["decomposition_heat_j"] > 0
    balance = on["tread_heat_stored_j"] + on["convection_loss_j"] + on["decomposition_heat_j"]
    np.testing.assert_allclose(balance, on["tread_energy_j"], rtol=1e-9)
    assert on["rubber_lost_g"] == pytest.approx(on["wear_g"] + on["decomposed_g"])
    # the heat the rubber absorbs leaves the tread cooler
    assert on["peak_surface_temp_c"] < off["peak_surface_temp_c"]


def test_a_held_temperature_decomposes_as_the_closed_form():
    """A cell held at T loses s_i (1 - exp(-k_i t)) of its compound in each step, whatever the
    thermal step (the update is exact for a held temperature)."""
    params, config = scenario(**ON)
    component = model_of(config).decomposition
    cells = jnp.asarray(thermal.depth_cells(config.n_z, config.depth, config.dz0))
    th = params.thermal
    t_c, total = 450.0, 0.2
    for steps in (1, 50):
        remaining = component.initial(4, jnp.float64(0.0))
        for _ in range(steps):
            field = jnp.full((config.n_z, 4), t_c)  # the temperature held each step
            _, remaining = component.react(
                remaining, field, field, cells, params, total / steps, 1.0
            )
        expected = 0.0
        for e, log_a, share in ((th.decomposition_energy_1, th.decomposition_log10_rate_1,
                                 th.decomposition_share_1),
                                (th.decomposition_energy_2, th.decomposition_log10_rate_2,
                                 th.decomposition_share_2)):  # fmt: skip
            k = 10.0**log_a * math.exp(-e / (GAS_CONSTANT * (t_c + 273.15)))
            expected += share * (1.0 - math.exp(-k * total))
        mass = th.tread_density * float(jnp.sum(cells[: component.cells])) * 4 * expected
        np.testing.assert_allclose(float(remaining.decomposed), mass, rtol=1e-12)


def _column(params, cells, dt, duration, source, uptake=0.0, t0=22.0):
    """One tread column of ``cells`` [m] under the package's stencil and kinetics for
    ``duration`` [s] (surface input ``source - uptake * T_1`` [W/m^2], no air): the decomposed
    mass [kg/m^2]."""
    cells = np.asarray(cells)
    tops = np.concatenate([[0.0], np.cumsum(cells)[:-1]])
    component = ArrheniusDecomposition(int(np.sum(tops < REACTING_DEPTH)))
    params = with_value(params, "thermal.h_air", jnp.float64(0.0))
    grid = jnp.asarray(cells)
    source, uptake = jnp.full((1,), source), jnp.full((1,), uptake)
    zero = jnp.zeros((1,))

    def body(carry, _):
        start, remaining = carry
        field, _, _ = thermal.stencil_step(start, source, uptake, zero, grid, params, dt)
        return component.react(remaining, start, field, grid, params, dt, 1.0), None

    start = (jnp.full((cells.size, 1), t0), component.initial(1, jnp.float64(0.0)))
    (_, remaining), _ = lax.scan(body, start, None, length=round(duration / dt))
    return float(remaining.decomposed)


def _reference_column(params, flux, duration, t0=22.0, dz=0.5e-6, depth=0.6e-3):
    """An independent 1-D slab under a surface flux: explicit finite volumes of ``dz`` [m] at
    0.4 of the stable step, the two steps' exact update in every cell each step, their heat
    taken from the cell: the decomposed mass [kg/m^2]."""
    th = params.thermal
    k, rho, c = (float(v) for v in (th.tread_conductivity, th.tread_density,
                                    th.tread_specific_heat))  # fmt: skip
    heat = float(th.decomposition_heat)
    energy = np.array([float(th.decomposition_energy_1), float(th.decomposition_energy_2)])
    rate = 10.0 ** np.array([float(th.decomposition_log10_rate_1),
                             float(th.decomposition_log10_rate_2)])[:, None]  # fmt: skip
    share = np.array([float(th.decomposition_share_1), float(th.decomposition_share_2)])
    n = round(depth / dz)
    steps = math.ceil(duration / (0.4 * dz * dz * rho * c / k))
    dt = duration / steps
    temperature, remaining, mass = np.full(n, t0), np.ones((2, n)), 0.0
    for _ in range(steps):
        down = np.concatenate([[flux], k * (temperature[:-1] - temperature[1:]) / dz, [0.0]])
        temperature = temperature + dt * (down[:-1] - down[1:]) / (rho * c * dz)
        kelvin = temperature + 273.15
        after = remaining * np.exp(-rate * np.exp(-energy[:, None] / (GAS_CONSTANT * kelvin)) * dt)
        lost = (share[:, None] * (remaining - after)).sum(axis=0)
        remaining, temperature = after, temperature - heat * lost / c
        mass += rho * dz * lost.sum()
    return mass


def test_a_slab_under_constant_flux_decomposes_as_a_refined_reference():
    """5 MW/m^2 for 20 ms (the surface near 1 100 degC): the package's stencil and kinetics on a
    1 um grid give the decomposed mass of an independent refined slab (0.5 um, every cell
    reacting) within 0.1 % (measured 3e-5), and on the default grid and thermal step (10 um
    graded, 0.4 ms) within 5 %, the issue's tolerance (measured 1.2 %; 5.4 % with the rate at the
    step's end temperature)."""
    params, _ = scenario(**ON)
    flux, duration = 5e6, 0.02
    reference = _reference_column(params, flux, duration)
    fine = _column(params, np.full(600, 1e-6), 2e-6, duration, flux)
    np.testing.assert_allclose(fine, reference, rtol=1e-3)
    default = _column(params, thermal.depth_cells(16, 4e-3, 1e-5), 4e-4, duration, flux)
    np.testing.assert_allclose(default, reference, rtol=5e-2)


def test_fast_kinetics_under_a_held_surface_decompose_as_the_stefan_front():
    """The fast-reaction limit: one step so steep (E = 2 000 kJ/mol, k = 1e4 / s at 400 degC: it
    goes from nothing to instant within ~2 K) that the rubber decomposes at a fixed temperature
    T_d = 400 degC, absorbing s dh, with the surface held at 800 degC. The closed form is
    Neumann's solution of the Stefan problem (equal properties on both sides, the char conducting
    as the rubber): a front at X = 2 lambda sqrt(alpha t), lambda from lambda sqrt(pi) =
    (c / L) exp(-lambda^2) ((T_s - T_d) / erf(lambda) - (T_d - T_0) / erfc(lambda)), L = s dh,
    the mass rho s X. On a 1 um grid the package is within 3 % (measured 2.0 %, 1.3 % on 0.5 um:
    first order, the held value sits on the first cell's centre)."""
    from scipy.optimize import brentq
    from scipy.special import erf, erfc

    t_s, t_d, t_0, duration, share, energy = 800.0, 400.0, 22.0, 0.02, 0.5, 2.0e6
    log_rate = 4.0 + energy / (GAS_CONSTANT * (t_d + 273.15) * math.log(10.0))
    params, _ = scenario(**ON)
    for name, value in (("thermal.decomposition_energy_1", energy),
                        ("thermal.decomposition_log10_rate_1", log_rate),
                        ("thermal.decomposition_share_1", share),
                        ("thermal.decomposition_share_2", 0.0)):  # fmt: skip
        params = with_value(params, name, jnp.float64(value))
    th = params.thermal
    k, rho, c = (float(v) for v in (th.tread_conductivity, th.tread_density,
                                    th.tread_specific_heat))  # fmt: skip
    alpha, latent = k / (rho * c), share * float(th.decomposition_heat)

    def stefan(lam):
        hot = (t_s - t_d) / erf(lam) - (t_d - t_0) / erfc(lam)
        return (c / latent) * math.exp(-(lam**2)) * hot - lam * math.sqrt(math.pi)

    front = 2 * brentq(stefan, 1e-6, 5.0) * math.sqrt(alpha * duration)  # about 44 um
    held = 1e9  # W/(m^2 K): the surface cell held at t_s
    mass = _column(params, np.full(300, 1e-6), 2e-6, duration, held * t_s, held, t_0)
    np.testing.assert_allclose(mass, rho * share * front, rtol=3e-2)


def test_only_the_top_cells_react():
    config = td.build_table([{}], overrides=ON)
    component = model_of(td.inputs.design.config_of(config)).decomposition
    assert isinstance(component, ArrheniusDecomposition) and 1 <= component.cells < 16


def test_decomposed_mass_converges_under_refinement():
    """The default grid's decomposed mass within 5 % of a refined run's (the issue's tolerance;
    measured 2.7 % against a 2.5 um surface cell), each halving of the surface cell moving it by
    less than 2 % (measured 1.4 and 1.4 %: the surface's first-order grid error, docs/model.md
    §8, sets the rate), and the thermal step alone, 40 against 5 sub-steps, by less than 1 %
    (measured 0.24 %)."""
    grids = [
        {},
        {"numerics.dz0": 5e-6, "numerics.thermal_every": 10},
        {"numerics.dz0": 2.5e-6, "numerics.thermal_every": 5},
        {"numerics.thermal_every": 5},
    ]
    out = td.simulate([{**ON, **g} for g in grids])
    default, half, quarter, steps = out["decomposed_g"]
    assert default == pytest.approx(quarter, rel=0.05)
    assert half == pytest.approx(default, rel=0.02) and quarter == pytest.approx(half, rel=0.02)
    assert default == pytest.approx(steps, rel=0.01)


@pytest.mark.slow
def test_decomposition_derivatives_match_finite_differences():
    """d decomposed / d pre-spin and d / d E_1 by forward mode against central differences,
    reverse against forward (float64)."""
    params, config = scenario(prespin=0.3, **ON)
    metrics = ("decomposed_g", "rubber_lost_g", "decomposition_heat_j")
    check_gradients(params, config, "prespin", metrics, 1e-4, rtol=1e-2)
    check_gradients(params, config, "thermal.decomposition_energy_1", metrics, 10.0, rtol=1e-2)


def test_smoke_and_surface_criteria_find_a_prespin():
    """The smoke criterion's answer decomposes at most its limit and a little less pre-spin
    more; the surface criterion's answer keeps the resolved surface below t_crit."""
    smoke = td.min_prespin([{}], overrides=ON, criterion="smoke", smoke_limit=1.0).iloc[0]
    assert smoke["status"] == "solved" and smoke["decomposed_g_at_min"] <= 1.0
    below = td.simulate([{"prespin": smoke["min_prespin"] - 0.01}], overrides=ON).iloc[0]
    assert below["decomposed_g"] > 1.0
    surface = td.min_prespin([{}], criterion="surface").iloc[0]
    assert surface["status"] == "solved" and surface["peak_surface_temp_at_min_c"] <= 200.0


def test_refused_inputs_name_the_parameter():
    with pytest.raises(td.InputError, match=r"thermal\.decomposition_energy_1 = -1"):
        td.build_table([{}], overrides={**ON, "thermal.decomposition_energy_1": -1.0})
    with pytest.raises(td.InputError, match=r"thermal\.decomposition_heat = 0"):
        td.build_table([{}], overrides={**ON, "thermal.decomposition_heat": 0.0})
    with pytest.raises(td.InputError, match=r"criterion = 'smoke' needs"):
        td.min_prespin([{}], criterion="smoke")


def test_kinetics_are_drawn_only_where_they_are_read():
    on = td.simulate([{}], overrides=ON, uncertainty=4)
    assert on["decomposed_g_q95"].iloc[0] > on["decomposed_g_q05"].iloc[0]
    jax.clear_caches()
