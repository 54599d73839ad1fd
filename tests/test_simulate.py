"""The touchdown scan (docs/model.md §6, §10, §14): the ring wheel's conservation laws, the metrics
and statuses, convergence under refinement, precision, histories, the simulated time."""

import importlib
import math

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from helpers import FE, PHYSICAL, scenario
from jax import lax

import touchdown as td
from touchdown.physics.model import model_of
from touchdown.physics.simulate import block_length
from touchdown.physics.thermal import depth_cells
from touchdown.physics.tyre import rolling_radius

# the module, not not the function touchdown.simulate
sim = importlib.import_module("touchdown.physics.simulate")

RING = {"tyre.wheel_model": "ring"}
I_TOTAL, RIM_SHARE = 33.4, 0.314  # the physical preset's
I_RIM, I_RING = RIM_SHARE * I_TOTAL, (1 - RIM_SHARE) * I_TOTAL
I_EFFECTIVE = I_RIM * I_RING / (I_RIM + I_RING)


def critical_damping(stiffness):
    return 2.0 * math.sqrt(stiffness * I_EFFECTIVE)


# --- the ring wheel -------------------------------------------------------------------------------


def test_ring_with_a_stiff_sidewall_is_the_rigid_wheel(small):
    stiff = {**RING, "tyre.sidewall_stiffness": 1e9, "tyre.sidewall_damping": critical_damping(1e9)}
    rows = [{"prespin": p} for p in (0.0, 0.5)]
    rigid = td.simulate(rows, preset=PHYSICAL, overrides=small)
    ring = td.simulate(rows, preset=PHYSICAL, overrides={**small, **stiff})
    for metric in ("peak_temp_c", "wear_g", "friction_energy_j", "max_omega_rad_s", "skid_time_s"):
        # the twist of a 1e9 N m/rad sidewall lags the ring by microseconds: 0.5 % covers it
        np.testing.assert_allclose(ring[metric], rigid[metric], rtol=5e-3, err_msg=metric)


def _mechanical_run(row, n_steps, **overrides):
    """n mechanical steps of one scenario; per step: ring and rim omega, friction impulse."""
    params, config = scenario(row, preset=PHYSICAL, **overrides)
    cells = jnp.asarray(depth_cells(config.n_z, config.depth, config.dz0))
    model = model_of(config)
    state = sim._initial_state(params, model, cells)

    def body(s, _):
        radius = rolling_radius(s.gear.axle, params, model)
        new = sim._mechanical_step(s, params, model)
        torque_impulse = config.dt * (new.mech.friction_force * radius)
        return new, (new.omega, new.rim_omega, torque_impulse)

    _, (ring, rim, impulse) = lax.scan(body, state, None, length=n_steps)
    omega0, rim0 = state.omega, state.rim_omega
    return params, config, np.asarray(ring), np.asarray(rim), np.asarray(impulse), omega0, rim0


def test_ring_angular_momentum_changes_only_by_the_external_impulse():
    torque = 800.0
    params, config, ring, rim, impulse, omega0, rim0 = _mechanical_run(
        {"prespin": 0.3, "spin_torque": torque}, 5000, **RING, **{"tyre.prespin_mode": "rim_only"}
    )
    momentum = I_RING * ring + I_RIM * rim
    expected = (
        I_RING * omega0
        + I_RIM * rim0
        + np.cumsum(impulse)
        + torque * config.dt * np.arange(1, ring.size + 1)
    )
    # the sidewall torque cancels exactly in the update: only float64 round-off remains
    np.testing.assert_allclose(momentum, expected, rtol=1e-11, atol=1e-9)
    assert np.ptp(rim - ring) > 1.0  # and the two bodies did move apart


def test_rim_only_prespin_settles_to_the_momentum_share(small):
    k = 2e7  # omega_n = 1800 rad/s: critically damped, settled to 0.1 % after 5 ms
    row = {"prespin": 1.0}
    options = {
        **RING,
        "tyre.prespin_mode": "rim_only",
        "tyre.sidewall_stiffness": k,
        "tyre.sidewall_damping": critical_damping(k),
    }
    history = td.simulate_history([row], every=1, preset=PHYSICAL, overrides={**small, **options})
    history = history[0]
    omega0 = 75.6 / 0.6223
    share = I_RIM * omega0 / (I_RIM + I_RING)
    t = history["time_s"]
    at = np.searchsorted(t, 0.005)
    np.testing.assert_allclose(history["omega_rad_s"][at], share, rtol=0.05)
    np.testing.assert_allclose(history["ring_omega_rad_s"][at], share, rtol=0.05)
    assert history["omega_rad_s"][0] == pytest.approx(omega0)
    assert history["ring_omega_rad_s"][0] == 0.0


def test_free_torsional_mode_has_the_two_body_frequency():
    k = 5e6
    row = {"prespin": 0.5, "mu": 0.0}
    options = {
        **RING,
        "tyre.prespin_mode": "rim_only",
        "tyre.sidewall_stiffness": k,
        "tyre.sidewall_damping": 0.0,
    }
    _, config, ring, rim, _, _, _ = _mechanical_run(row, 10000, **options)
    relative = rim - ring
    t = config.dt * np.arange(1, relative.size + 1)
    up = np.flatnonzero((relative[:-1] < 0) & (relative[1:] >= 0))
    crossings = t[up] + config.dt * relative[up] / (relative[up] - relative[up + 1])
    measured = 2 * math.pi / np.mean(np.diff(crossings))
    expected = math.sqrt(k * (1 / I_RING + 1 / I_RIM))
    # symplectic Euler shifts the frequency by (omega dt)^2 / 24 ~ 3e-6
    np.testing.assert_allclose(measured, expected, rtol=1e-4)
    # and keeps the amplitude: no numerical growth or decay over 0.1 s
    first, last = relative[: relative.size // 10], relative[-relative.size // 10 :]
    np.testing.assert_allclose(np.ptp(last), np.ptp(first), rtol=1e-3)


def test_ring_metrics_report_the_rim_with_the_ring_beside_it(small):
    """The FE-equivalent preset: the ring wheel, pre-spun on the rim only."""
    out = td.simulate([{"prespin": 1.0}], preset=FE, overrides=small).iloc[0]
    omega0 = 75.6 / 0.6223
    assert out["min_omega_ring_rad_s"] == 0.0  # the ring started at rest
    assert out["max_omega_rad_s"] >= omega0 > out["min_omega_rad_s"]  # the rim gave momentum
    assert out["min_omega_rad_s"] < 0.5 * omega0
    assert out["max_slip_ring"] == pytest.approx(1.0)
    assert out["max_slip"] > 0.5


# --- metrics, refinement, precision ---------------------------------------------------------------


@pytest.mark.slow
def test_metrics_converge_under_time_step_refinement(small):
    rows = [
        {"numerics.dt": 2e-5, "numerics.thermal_every": 5},
        {"numerics.dt": 1e-5, "numerics.thermal_every": 10},
        {"numerics.dt": 5e-6, "numerics.thermal_every": 20},
    ]
    rows = [{**r, "prespin": p} for p in (0.0, 0.5) for r in rows]
    out = td.simulate(rows, preset=PHYSICAL, overrides=small)
    for metric, rtol in [
        ("friction_energy_j", 2e-3),
        ("peak_load_n", 1e-3),
        ("skid_time_s", 1e-2),
        ("full_skid_time_s", 1e-2),
        ("max_omega_rad_s", 1e-4),
    ]:
        values = out[metric].to_numpy().reshape(2, 3)
        for line in values:
            # first-order scheme: successive differences roughly halve, finest pair is close
            np.testing.assert_allclose(line[1], line[2], rtol=rtol, atol=1e-9, err_msg=metric)


def test_float32_agrees_with_float64(small):
    """The float32 fast path against float64 on the default preset: the mechanics to float32
    round-off accumulated over 12 000 steps, the reported temperature within 1 K, wear 1 %."""
    rows = [{"prespin": p} for p in (0.0, 0.5, 1.0)]
    f64 = td.simulate(rows, overrides=small, precision="float64")
    f32 = td.simulate(rows, overrides=small, precision="float32")
    for metric, rtol, atol in [
        ("friction_energy_j", 1e-3, 1.0),
        ("peak_load_n", 1e-4, 0.0),
        ("skid_time_s", 1e-3, 1e-4),
        ("max_omega_rad_s", 1e-4, 0.0),
        ("peak_temp_c", 0.0, 1.0),
        ("wear_g", 1e-2, 1e-3),
    ]:
        np.testing.assert_allclose(f32[metric], f64[metric], rtol=rtol, atol=atol, err_msg=metric)


@pytest.mark.slow
def test_history_is_consistent_with_the_metrics(small):
    rows = [{"prespin": 0.0}]
    history = td.simulate_history(rows, every=5, overrides=small)[0]
    metrics = td.simulate(rows, overrides=small).iloc[0]
    assert metrics["simulated_time_s"] == 0.2  # settled: the history's horizon is the run's
    # 500 thermal steps (0.4 ms: the default `contact` partition's) recorded every 5, plus the
    # initial state
    assert history["time_s"].shape == (101,)
    assert history["temperature_c"].shape == (101, 64, 12)
    assert history["reported_temp_c"].shape == (101, 64)
    np.testing.assert_allclose(history["time_s"][-1], 0.2, rtol=1e-9)
    np.testing.assert_allclose(history["friction_energy_j"][-1], metrics["friction_energy_j"])
    np.testing.assert_allclose(history["wear_g"][-1], metrics["wear_g"])
    assert np.max(history["reported_temp_c"]) <= metrics["peak_temp_c"] + 1e-9
    assert np.max(history["load_n"]) <= metrics["peak_load_n"] + 1e-9
    with pytest.raises(td.InputError, match="must divide"):
        td.simulate_history(rows, every=7, overrides=small)


@pytest.mark.slow
def test_a_touchdown_still_slipping_at_t_end_runs_again_for_longer(small):
    """A light landing of the FE-equivalent preset's heavy wheel still skids at 0.2 s: held to it
    (t_max = t_end) it is `not_settled` with no skid time; by default it runs again for twice as
    long until it settles, and then holds exactly the numbers of a run that long from the
    start. A row that never settles stops at t_max, rounded down to whole thermal steps."""
    light = {"speed": 90.0, "sink_rate": 0.5}
    held = td.simulate([light], preset=FE, overrides={**small, "numerics.t_max": 0.2}).iloc[0]
    assert held["status"] == "not_settled" and np.isnan(held["skid_time_s"])
    assert held["simulated_time_s"] == 0.2
    rows = [light, {"prespin": 0.0}]
    out = td.simulate(rows, preset=FE, overrides=small)
    assert list(out["status"]) == ["ok", "ok"]
    longer = out["simulated_time_s"][0]
    assert longer in (0.4, 0.8) and out["skid_time_s"][0] < longer
    assert out["simulated_time_s"][1] == 0.2  # settled rows keep their time
    direct = td.simulate([{**light, "numerics.t_end": longer}], preset=FE, overrides=small).iloc[0]
    for metric in td.METRICS:
        assert out[metric][0] == direct[metric] or (
            np.isnan(out[metric][0]) and np.isnan(direct[metric])
        ), metric


@pytest.mark.slow
def test_a_touchdown_that_never_settles_stops_at_t_max(small):
    """A brake torque friction cannot hold keeps the tread sliding (the FE-equivalent wheel:
    the torque on its rim): 0.2 -> 0.4 -> 0.5 s (0.5 of t_max 0.5002: whole 0.4 ms thermal
    steps), then `not_settled`."""
    braked = {"spin_torque": -9e4, "numerics.t_max": 0.5002}
    stuck = td.simulate([braked], preset=FE, overrides=small).iloc[0]
    assert stuck["status"] == "not_settled" and stuck["simulated_time_s"] == pytest.approx(0.5)


@pytest.mark.slow
def test_differentiate_gives_the_named_metrics_their_derivatives_and_the_rest_none():
    """A kernel told which metrics are differentiated gives those the tangent of the full
    kernel (float64, same operations: to rounding) and every other output a zero one. One
    metric at a time for those the package differentiates (a summary missing from one's
    dependencies would then show), the rest as one group."""
    from touchdown.physics.metrics import SUMMARIES_OF
    from touchdown.studies.calibrate import DEFAULT_METRICS

    params, config = scenario(
        {"prespin": 0.0}, preset=PHYSICAL, **{"numerics.n_theta": 32, "numerics.n_z": 8}
    )
    names = list(SUMMARIES_OF)
    flat = td.params_to_flat(params)
    # one direction that moves every metric: pre-spin, sink rate, speed and the footprint
    direction = {"prespin": 1.0, "sink_rate": 0.5, "speed": 2.0, "thermal.report_length": 0.1}

    def tangents(differentiate):
        def f(scale):
            moved = {k: v + scale * direction.get(k, 0.0) for k, v in flat.items()}
            out, _ = td.simulate_scenario(
                td.params_from_flat(moved), config, differentiate=differentiate
            )
            return jnp.stack([out[m] for m in names])

        return np.asarray(jax.jit(lambda x: jax.jvp(f, (x,), (jnp.ones_like(x),))[1])(0.0))

    full = tangents(None)
    alone = ("peak_temp_c",) + DEFAULT_METRICS
    for group in [(m,) for m in dict.fromkeys(alone)] + [tuple(m for m in names if m not in alone)]:
        got = tangents(group)
        asked = np.isin(names, group)
        np.testing.assert_allclose(got[asked], full[asked], rtol=1e-9, atol=1e-12)
        assert np.all(got[~asked] == 0), group
    # the check is not vacuous: all but the four event times (peak temperature, vertical load,
    # drag and spring-back) move (and the water's, the crab's, the bogie's, the elastic gear's
    # and the decomposition's metrics, 0 on a dry, straight landing on one rigid axle with the
    # rubber only heating), and every metric is finite
    still = {"hydroplaning_time_s", "peak_side_force_n", "lateral_friction_energy_j",
             "contact_time_s", "max_fore_aft_deflection_m", "decomposed_g",
             "max_decomposed_depth_um", "decomposition_heat_j"}  # fmt: skip
    assert np.all(full[np.isin(names, list(still))] == 0)
    assert np.count_nonzero(full) == len(names) - 4 - len(still) and np.all(np.isfinite(full))

    with pytest.raises(td.InputError, match=r"differentiate = \('peak_temp',\) is not allowed"):
        td.batched_kernel(config, differentiate=("peak_temp",))


@pytest.mark.slow
def test_reverse_mode_over_64_rows_fits_in_two_gigabytes():
    """Checkpointed blocks keep the memory of a reverse pass bounded (compiled, not run)."""
    table = td.build_table([{"prespin": 0.2}] * 64)
    params = td.params_batch(table, jnp.float64)
    kernel = td.batched_kernel(td.Config())

    def loss(p):
        return jnp.sum(kernel(p)[0]["wear_g"])

    compiled = jax.jit(jax.grad(loss)).lower(params).compile()
    memory = compiled.memory_analysis()
    total = memory.temp_size_in_bytes + memory.argument_size_in_bytes + memory.output_size_in_bytes
    assert total < 2 * 1024**3, total


@pytest.mark.parametrize(("n_steps", "expected"), [(500, 20), (750, 30), (1000, 40), (7, 1)])
def test_checkpoint_blocks_store_the_fewest_carries_and_pair_up(n_steps, expected):
    """Blocks of d steps store n / d + d carries in reverse mode; among the divisors that store
    the fewest, an even d runs the pairs of steps without an odd one left over."""
    fewest = min(n_steps // d + d for d in range(1, n_steps + 1) if n_steps % d == 0)
    got = block_length(n_steps)
    assert n_steps % got == 0 and n_steps // got + got == fewest
    assert got == expected  # 750: 25 and 30 store 55 carries each; 30 is even
