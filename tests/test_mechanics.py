"""Gear dynamics, wheel spin-up and friction (MODEL.md sections 4-7)."""

import os

import jax
import jax.numpy as jnp
import numpy as np
import pandas as pd
import pytest
from helpers import check_gradients, scenario
from jax import lax

import touchdown as td
from touchdown.gear import GearState, gear_step, initial_gear_state, tyre_load
from touchdown.tyre import G


def _gear_trajectory(params, dt, n, clamped=False):
    def body(state, _):
        new, load = gear_step(state, params, dt, axle_clamped=clamped)
        return new, (new.body, new.axle, load)

    _, out = lax.scan(body, initial_gear_state(params), None, length=n)
    return out


def _clamped_error(params, dt, duration=0.5):
    m = float(params.landing.mass)
    k = float(params.gear.strut_stiffness)
    c = float(params.gear.strut_damping)
    v0 = float(params.landing.sink_rate)
    n = round(duration / dt)
    body, axle, _ = _gear_trajectory(params, dt, n, clamped=True)
    t = dt * np.arange(1, n + 1)
    # m y'' + c y' + k y = m g, y(0) = 0, y'(0) = v0 (overdamped for these constants)
    disc = np.sqrt(c**2 - 4 * k * m)
    r1, r2 = (-c + disc) / (2 * m), (-c - disc) / (2 * m)
    y_static = m * G / k
    b = (v0 + r1 * y_static) / (r2 - r1)
    a = -y_static - b
    exact = y_static + a * np.exp(r1 * t) + b * np.exp(r2 * t)
    assert np.all(np.asarray(axle) == 0)
    return np.max(np.abs(np.asarray(body) - exact)) / np.max(np.abs(exact))


def test_clamped_axle_follows_the_analytic_damped_solution():
    params, _ = scenario()
    coarse, fine = _clamped_error(params, 2e-5), _clamped_error(params, 1e-5)
    assert fine < 3e-5  # relative to the largest displacement
    # semi-implicit Euler is first order: halving dt halves the error
    assert 1.8 < coarse / fine < 2.2


def test_gear_settles_to_static_equilibrium():
    params, _ = scenario()
    dt, n = 2e-4, 150_000  # 30 s: the slow overdamped mode decays as exp(-0.97 t)
    body, axle, load = _gear_trajectory(params, dt, n)
    m = float(params.landing.mass)
    mw = float(params.gear.wheel_mass)
    k = float(params.gear.strut_stiffness)
    kt = float(params.tyre.vertical_stiffness)
    np.testing.assert_allclose(float(load[-1]), (m + mw) * G, rtol=1e-6)
    np.testing.assert_allclose(float(axle[-1]), (m + mw) * G / kt, rtol=1e-6)
    np.testing.assert_allclose(float(body[-1] - axle[-1]), m * G / k, rtol=1e-6)


def test_tyre_never_pulls_and_is_zero_off_the_ground():
    params, _ = scenario()
    lifted = GearState(body=-0.01, body_velocity=0.0, axle=-0.01, axle_velocity=-1.0)
    rebounding = GearState(body=0.0, body_velocity=0.0, axle=1e-4, axle_velocity=-50.0)
    assert float(tyre_load(lifted, params)) == 0.0
    assert float(tyre_load(rebounding, params)) == 0.0


@pytest.mark.parametrize("model", ["constant", "burckhardt"])
@pytest.mark.parametrize(
    "row",
    [
        {"prespin": 0.0, "mu": 0.65},
        {"prespin": 0.3, "mu": 0.4, "mass": 12000.0},
        {"prespin": 0.7, "mu": 0.9, "sink_rate": 1.0},
        {"prespin": 1.4, "mu": 0.65, "mass": 25000.0},
    ],
)
def test_friction_energy_equals_half_inertia_delta_omega_squared(model, row, small):
    """With r_e fixed and no drive torque, the energy dissipated in spin-up is 1/2 I (dw)^2
    whatever mu or F_R(t) do (MODEL.md section 10)."""
    rows = [{**row, "friction.model": model, "tyre.radius_model": "rigid"}]
    out = td.simulate(rows, overrides=small).iloc[0]
    assert out["status"] == "ok"
    omega0 = row["prespin"] * out["speed"] / 0.6223
    expected = 0.5 * 31.4 * (out["final_omega_rad_s"] - omega0) ** 2
    np.testing.assert_allclose(out["friction_energy_j"], expected, rtol=5e-3)


@pytest.mark.parametrize("surface", ["dry_asphalt", "cobblestone_dry", "snow", "ice"])
def test_burckhardt_mu_is_held_at_full_slide_past_lambda_one_and_is_never_negative(surface):
    from touchdown.friction import friction_coefficient

    params, config = scenario({"surface": surface, "friction.model": "burckhardt"})
    speed = float(params.landing.speed)
    slip_ratio = np.linspace(0.0, 5.0, 501)  # lambda; > 1: a tread faster than twice the ground
    mu = np.asarray(friction_coefficient(jnp.asarray(speed * slip_ratio), params, config))
    assert mu.min() >= 0.0
    full_slide = mu[slip_ratio == 1.0][0]
    np.testing.assert_array_equal(mu[slip_ratio > 1.0], full_slide)
    assert full_slide > 0.0 and mu[slip_ratio < 1.0].max() >= full_slide  # the curve peaks first


def test_a_drive_torque_friction_cannot_hold_leaves_friction_dissipating(small):
    """Rows a random stress test found: a drive torque of 4e4-9e4 N m at a low ground speed
    drives the tread past twice the ground speed, where the unheld Burckhardt curve went negative
    (friction energy -inf or -1e12 J, or NaN); friction only ever takes energy out."""
    rows = [
        {"speed": 0.42, "sink_rate": 5.1, "prespin": 1.74, "spin_torque": 67364.0},
        {"speed": 2.82, "sink_rate": 3.58, "prespin": 0.88, "spin_torque": -81569.0},
        {"speed": 4.40, "sink_rate": 1.66, "prespin": 0.26, "spin_torque": -64204.0},
        {"speed": 75.6, "sink_rate": 2.5, "prespin": 0.0, "spin_torque": 90000.0},
    ]
    rows = [{**row, "friction.model": "burckhardt"} for row in rows]
    out = td.simulate(rows, overrides=small)
    assert set(out["status"]) <= {"ok", "not_settled"}, list(out["status"])
    assert (out["friction_energy_j"] >= 0.0).all() and np.isfinite(out["wear_g"]).all()


@pytest.mark.parametrize(
    "row, exact",
    [
        ({"gear.wheel_mass": 2.0, "gear.strut_damping": 1e6}, True),  # the damper's, ~2 m / c
        ({"gear.wheel_mass": 0.5, "tyre.vertical_stiffness": 1e10}, True),  # the tyre's, ~2 / w
        # the stop, gas spring and orifice linearised at their ordinary worst: safe, not exact
        (
            {
                "gear.strut_model": "polytropic",
                "gear.wheel_mass": 1.0,
                "gear.strut_orifice_damping": 1e6,
            },
            False,
        ),  # fmt: skip
    ],
)
def test_the_mechanical_step_limit_is_where_the_gear_step_starts_to_grow(row, exact):
    """The explicit gear step's predicted limit (the spectral radius of its linearised step)
    against the integrator itself: 5 % below it the gear settles, 5 % above it blows up (the
    linear strut; the polytropic one's limit is only safe)."""
    from touchdown.scenarios import mechanical_step_limit, mechanically_unstable

    table = td.build_table([row])
    limit = mechanical_step_limit(table)
    assert mechanically_unstable(table)[0] == (table["numerics.dt"].iloc[0] > limit)
    params, config = scenario(row)
    static = float(params.landing.mass) * G / float(params.tyre.vertical_stiffness)
    for factor, grows in ((0.95, False), (1.05, True))[: 2 if exact else 1]:
        dt = factor * limit

        def body(state, _, dt=dt):
            return gear_step(state, params, dt, strut_model=config.strut_model)[0], None

        state, _ = lax.scan(body, initial_gear_state(params), None, length=20_000)
        axle = float(state.axle)
        assert (not np.isfinite(axle) or abs(axle) > 1.0) == grows, (factor, axle, static)


@pytest.mark.calibrated  # the ring wheel, whose sidewall torque is explicit
def test_friction_work_is_never_negative_when_the_slip_changes_sign_within_a_step():
    """A stress-test row cut down to the seven values that matter: a tyre damper of 8.7e7 N s/m
    loads the tread with ~2e8 N at contact and a damped sidewall swings the ring's slip through
    zero within steps. F_x v_s(omega_mid) summed to -4.1e5 J in 20 ms; floored at 0 it is >= 0."""
    row = {
        "mu": 1.97, "gear.wheel_mass": 2326.0, "tyre.radius": 1.73,
        "tyre.vertical_damping": 8.68e7, "tyre.inertia": 295.8,
        "tyre.rim_inertia_fraction": 0.927, "tyre.sidewall_damping": 1.743e6,
        "numerics.t_end": 0.02,
    }  # fmt: skip
    out = td.simulate([row]).iloc[0]
    assert out["friction_energy_j"] >= 0.0 and out["tread_energy_j"] >= 0.0
    assert out["tread_energy_j"] <= out["friction_energy_j"]


def test_semi_implicit_spin_converges_as_the_slip_scale_shrinks(small):
    scales = [0.1, 0.05, 0.025, 0.0125, 0.00625]
    rows = [{"friction.slip_speed_scale": s} for s in scales]
    out = td.simulate(rows, overrides=small)
    assert (out["status"] == "ok").all()
    for metric in ("friction_energy_j", "skid_time_s", "full_skid_time_s", "slip_distance_m"):
        values = out[metric].to_numpy()
        steps = np.abs(np.diff(values))
        assert np.all(np.isfinite(values)), metric
        # the change per halving shrinks, and the last one is small
        assert steps[-1] <= steps[0], metric
        assert steps[-1] <= 0.01 * abs(values[-1]), metric


def test_metrics_converge_under_time_step_refinement(small):
    rows = [
        {"numerics.dt": 2e-5, "numerics.thermal_every": 5},
        {"numerics.dt": 1e-5, "numerics.thermal_every": 10},
        {"numerics.dt": 5e-6, "numerics.thermal_every": 20},
    ]
    out = td.simulate([{**r, "prespin": p} for p in (0.0, 0.5) for r in rows], overrides=small)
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


def test_batch_equals_rows_one_by_one_and_does_not_recompile(small):
    rows = [{"prespin": p, "sink_rate": s} for p, s in [(0.0, 2.5), (0.4, 1.0), (0.9, 4.0)]]
    batch = td.simulate(rows, overrides=small)
    single = [td.simulate([r], overrides=small).iloc[0] for r in rows]
    for i, one in enumerate(single):
        for metric in td.METRICS:
            np.testing.assert_allclose(batch[metric][i], one[metric], rtol=1e-12, atol=1e-12)
    before = td.batch.TRACE_COUNT["n"]
    td.simulate([{**r, "mu": 0.6} for r in rows], overrides=small)
    assert td.batch.TRACE_COUNT["n"] == before


def test_two_devices_give_the_numbers_of_one(small):
    """A chunk split over both virtual CPU devices (conftest) equals the same chunk on one."""
    assert len(jax.local_devices()) == 2
    rows = [{"prespin": p, "speed": v} for p in (0.0, 0.3, 0.7) for v in (60.0, 90.0)]
    one = td.simulate(rows, overrides=small, devices=1)
    both = td.simulate(rows, overrides=small, devices=2)
    pd.testing.assert_frame_equal(one, both, check_exact=False, rtol=1e-12, atol=1e-12)
    with pytest.raises(td.InputError, match=r"devices = 3 is not allowed: .* \[1, 2\]"):
        td.simulate(rows, overrides=small, devices=3)
    # cache-sized sub-batches per device (lax.map) against the whole batch in one vmap
    table = td.build_table(rows, overrides=small)
    params = td.params_batch(table, jnp.float64)
    config = td.batch.config_from_flat(table.iloc[0][list(td.batch.STATIC_NAMES)].to_dict())
    whole = td.batched_kernel(config, sub_batch=None)(params)[0]
    pieces = td.batched_kernel(config, sub_batch=2)(params)[0]
    for name in td.METRICS:
        np.testing.assert_allclose(whole[name], pieces[name], rtol=1e-12, atol=1e-12)

    # all at once is one vmap: its loops are one scenario's, with no loop over the rows
    # (lax.map(batch_size=None) would scan them one by one, the accelerators' default)
    def loop_lengths(function, *args):
        def walk(jaxpr):
            for eqn in jaxpr.eqns:
                if eqn.primitive.name == "scan":
                    yield eqn.params["length"]
                for value in eqn.params.values():  # inner jaxprs: loop bodies, branches, jit
                    for inner in value if isinstance(value, (tuple, list)) else (value,):
                        inner = getattr(inner, "jaxpr", inner)
                        if hasattr(inner, "eqns"):
                            yield from walk(inner)

        return sorted(walk(jax.make_jaxpr(function)(*args).jaxpr))

    first = jax.tree.map(lambda x: x[0], params)
    alone = loop_lengths(lambda p: td.simulate_scenario(p, config), first)
    assert loop_lengths(td.batched_kernel(config, devices=1, sub_batch=None), params) == alone
    assert 3 in loop_lengths(td.batched_kernel(config, devices=1, sub_batch=2), params)


def test_cpu_sub_batches_hold_the_field_bytes_in_powers_of_two_from_8_to_64_rows():
    def rows(n_theta, n_z, dtype, field_bytes=td.batch.CPU_FIELD_BYTES_IN_L2):
        config = td.batch.config_from_flat(
            td.build_table([{}], overrides={"numerics.n_theta": n_theta, "numerics.n_z": n_z})
            .iloc[0][list(td.batch.STATIC_NAMES)]
            .to_dict()
        )
        return td.batch.cpu_sub_batch(config, dtype, field_bytes)

    assert rows(256, 16, jnp.float32) == 32  # 16 KiB a row
    assert rows(256, 16, jnp.float64) == 16
    assert rows(512, 16, jnp.float64) == 8
    assert rows(384, 16, jnp.float32) == 16  # 24 KiB a row: 21 rows fit, the power of two below
    assert rows(8, 2, jnp.float32) == 64  # the cap
    assert rows(8192, 16, jnp.float64) == 8  # the floor (1 MiB a row)
    in_l3 = td.batch.CPU_FIELD_BYTES_IN_L3
    assert rows(256, 16, jnp.float32, in_l3) == 64 and rows(256, 16, jnp.float64, in_l3) == 32


@pytest.mark.parametrize(
    ("l2", "field_bytes"),
    [("2048K", 2**19), ("2M", 2**19), ("1280K", 2**20), ("512K", 2**20), (None, 2**19)],
)
def test_cpu_field_bytes_follow_the_l2_cache_that_sysfs_reports(tmp_path, l2, field_bytes):
    caches = [("1", "Data", "48K"), ("1", "Instruction", "32K"), ("3", "Unified", "32768K")]
    if l2 is not None:
        caches.insert(2, ("2", "Unified", l2))
    for i, (level, kind, size) in enumerate(caches):
        index = tmp_path / f"index{i}"
        index.mkdir()
        for name, text in (("level", level), ("type", kind), ("size", size)):
            (index / name).write_text(text + "\n")
    assert td.batch.cpu_field_bytes(tmp_path) == field_bytes
    assert td.batch.cpu_field_bytes(tmp_path / "absent") == td.batch.CPU_FIELD_BYTES_IN_L2


def test_the_small_loop_option_joins_xla_flags_once_and_a_users_own_options_stand():
    environ = {"XLA_FLAGS": "--xla_dump_to=/tmp/x"}
    assert td.batch.compile_small_loops_whole(environ)
    assert environ["XLA_FLAGS"] == (
        "--xla_dump_to=/tmp/x --xla_backend_extra_options="
        f"xla_cpu_small_while_loop_byte_threshold={td.batch.SMALL_LOOP_BYTES}"
    )
    assert not td.batch.compile_small_loops_whole(environ)  # already there: unchanged
    own = {"XLA_FLAGS": "--xla_backend_extra_options=xla_cpu_small_while_loop_byte_threshold=1024"}
    assert not td.batch.compile_small_loops_whole(own)
    assert own["XLA_FLAGS"].endswith("=1024")


@pytest.mark.skipif(jax.__version_info__ < (0, 7, 1), reason="XLA:CPU hoists loops from JAX 0.7.1")
def test_the_mechanical_sub_steps_compile_to_one_kernel():
    """conftest raised the small-loop size after importing JAX, as the command line does: the
    mechanical sub-step loop then runs as one XLA:CPU call (benchmarks/README.md)."""
    if jax.default_backend() != "cpu":
        pytest.skip("an XLA:CPU option")
    if f"threshold={td.batch.SMALL_LOOP_BYTES}" not in os.environ.get("XLA_FLAGS", ""):
        pytest.skip("XLA_FLAGS sets backend options of its own")
    table = td.build_table([{}], overrides={"numerics.n_theta": 16, "numerics.n_z": 4})
    config = td.batch.config_from_flat(table.iloc[0][list(td.batch.STATIC_NAMES)].to_dict())
    params = td.params_batch(table, jnp.float32)
    compiled = jax.jit(td.batched_kernel(config, devices=1)).lower(params).compile()
    assert "xla_cpu_small_call" in compiled.as_text()


def _gradient_case():
    params, config = scenario(
        {"prespin": 0.3},
        **{"numerics.n_theta": 32, "numerics.n_z": 8, "numerics.t_end": 0.1},
    )
    return params, config


@pytest.mark.parametrize("name", ["prespin", "tyre.inertia", "mu"])
def test_mechanical_gradients_match_finite_differences(name):
    params, config = _gradient_case()
    metrics = ("friction_energy_j", "slip_distance_m", "smooth_skid_time_s")

    x0 = float(td.params_to_flat(params)[name])
    check_gradients(params, config, name, metrics, step=1e-5 * max(abs(x0), 1.0), rtol=1e-4)
