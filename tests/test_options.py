"""Model options (MODEL.md sections 4, 6, 7): ring wheel, temperature-dependent friction,
polytropic oleo, laboratory rig. Each is checked against a closed form or a conservation law."""

import importlib
import math

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from helpers import scenario, with_value
from jax import lax

import touchdown as td
from touchdown.gear import GearState, gas_spring_force, gear_step
from touchdown.tyre import G, contact_patch, rolling_radius

# the module, not the function touchdown.simulate that shadows it on the package
sim = importlib.import_module("touchdown.simulate")

RING = {"tyre.wheel_model": "ring"}
I_TOTAL, RIM_SHARE = 31.4, 0.27
I_RIM, I_RING = RIM_SHARE * I_TOTAL, (1 - RIM_SHARE) * I_TOTAL
I_EFFECTIVE = I_RIM * I_RING / (I_RIM + I_RING)


def critical_damping(stiffness):
    return 2.0 * math.sqrt(stiffness * I_EFFECTIVE)


# --- ring wheel ---------------------------------------------------------------------------------


def test_ring_with_a_stiff_sidewall_is_the_rigid_wheel(small):
    stiff = {**RING, "tyre.sidewall_stiffness": 1e9, "tyre.sidewall_damping": critical_damping(1e9)}
    rows = [{"prespin": p} for p in (0.0, 0.5)]
    rigid = td.simulate(rows, overrides=small)
    ring = td.simulate(rows, overrides={**small, **stiff})
    for metric in ("peak_temp_c", "wear_g", "friction_energy_j", "max_omega_rad_s", "skid_time_s"):
        # the twist of a 1e9 N m/rad sidewall lags the ring by microseconds: 0.5 % covers it
        np.testing.assert_allclose(ring[metric], rigid[metric], rtol=5e-3, err_msg=metric)


def _mechanical_run(row, n_steps, **overrides):
    """n mechanical steps of one scenario; per step: ring and rim omega, friction impulse."""
    params, config = scenario(row, **overrides)
    cells = jnp.asarray(td.thermal.depth_cells(config.n_z, config.depth, config.dz0))
    state = sim._initial_state(params, config, cells)

    def body(s, _):
        radius = rolling_radius(s.gear.axle, params, config)
        new = sim._mechanical_step(s, params, config)
        torque_impulse = config.dt * (new.heat["friction_force"] * radius)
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
    history = td.simulate_history([row], every=1, overrides={**small, **options})[0]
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
    options = {**RING, "tyre.prespin_mode": "rim_only"}
    out = td.simulate([{"prespin": 1.0}], overrides={**small, **options}).iloc[0]
    assert out["min_omega_ring_rad_s"] == 0.0  # the ring started at rest
    assert out["min_omega_rad_s"] < 0.5 * 75.6 / 0.6223  # the rim gave its momentum away
    assert out["max_slip_ring"] == pytest.approx(1.0)
    assert out["max_slip"] > 0.5


# --- temperature-dependent friction ---------------------------------------------------------------

HOT = {"friction.temperature_model": "exponential"}


def test_friction_factor_of_one_is_constant_friction(small):
    rows = [{"prespin": 0.0}, {"prespin": 0.4, "friction.model": "burckhardt"}]
    plain = td.simulate(rows, overrides=small)
    unity = td.simulate(rows, overrides={**small, **HOT, "friction.temp_floor": 1.0})
    for metric in td.METRICS:
        np.testing.assert_allclose(unity[metric], plain[metric], rtol=1e-12, err_msg=metric)


def test_hot_friction_cuts_a_rig_slide_but_not_a_touchdowns_energy(small):
    slide = [{"rig.load": 1e5, "speed": 10.0}]
    cold = td.simulate_rig(slide, time=0.1, overrides=small).iloc[0]
    hot = td.simulate_rig(slide, time=0.1, overrides={**small, **HOT}).iloc[0]
    assert hot["friction_energy_j"] < 0.8 * cold["friction_energy_j"]
    assert hot["peak_temp_c"] < cold["peak_temp_c"]

    rows = [{"prespin": 0.0, "tyre.radius_model": "rigid"}]
    longer = {**small, "numerics.t_end": 0.2}  # slower friction takes longer to spin the wheel
    landing_cold = td.simulate(rows, overrides=longer).iloc[0]
    landing_hot = td.simulate(rows, overrides={**longer, **HOT}).iloc[0]
    assert landing_hot["status"] == "ok"
    spin_energy = 0.5 * I_TOTAL * landing_hot["final_omega_rad_s"] ** 2
    np.testing.assert_allclose(landing_hot["friction_energy_j"], spin_energy, rtol=0.03)
    assert landing_hot["peak_temp_c"] <= landing_cold["peak_temp_c"] + 1e-9
    assert landing_hot["skid_time_s"] > landing_cold["skid_time_s"]  # the same work, stretched


# --- polytropic oleo ------------------------------------------------------------------------------

POLY = {"gear.strut_model": "polytropic"}


def _body_on_strut(params, n_steps, dt):
    """The body on the strut with the axle held at the runway (gear_step's axle_clamped)."""

    def body(state, _):
        state, _ = gear_step(state, params, dt, axle_clamped=True, strut_model="polytropic")
        return state, state.body

    sink = params.landing.sink_rate
    start = GearState(
        body=0.0 * sink, body_velocity=sink, axle=0.0 * sink, axle_velocity=0.0 * sink
    )
    return np.asarray(lax.scan(body, start, None, length=n_steps)[1])


def test_polytropic_strut_static_compression_matches_the_closed_form():
    params, _ = scenario({"sink_rate": 0.5}, **POLY)
    params = with_value(params, "gear.strut_orifice_damping", jnp.asarray(2e6))
    body = _body_on_strut(params, 400_000, 1e-4)  # 40 s: the quadratic damper creeps to rest
    area, p0, volume, n = 0.015, 3.0e6, 6.3e-3, 1.1
    weight = 18484.0 * G
    closed = volume / area * (1.0 - (area * p0 / weight) ** (1.0 / n))
    np.testing.assert_allclose(body[-20000:].mean(), closed, rtol=2e-3)


def test_polytropic_strut_absorbs_the_integral_of_its_force_law():
    params, _ = scenario({"sink_rate": 2.5}, **POLY)
    params = with_value(params, "gear.strut_orifice_damping", jnp.asarray(0.0))
    dt = 1e-6
    body = _body_on_strut(params, 500_000, dt)
    stroke = body.max()
    area, p0, volume, n = 0.015, 3.0e6, 6.3e-3, 1.1
    gas_energy = (
        p0 * volume**n / (n - 1) * ((volume - area * stroke) ** (1 - n) - volume ** (1 - n))
    )
    # without orifice damping the body's kinetic and potential energy all go into the gas
    delivered = 0.5 * 18484.0 * 2.5**2 + 18484.0 * G * stroke
    np.testing.assert_allclose(gas_energy, delivered, rtol=1e-4)
    # the force law itself, against its closed-form integral by quadrature
    s = np.linspace(0.0, stroke, 20001)
    force = np.asarray(jax.vmap(lambda x: gas_spring_force(x, params))(jnp.asarray(s)))
    np.testing.assert_allclose(np.trapezoid(force, s), gas_energy, rtol=1e-5)  # O(h^2) rule


def test_polytropic_preload_does_not_push_the_wheel_down_at_contact(small):
    params, _ = scenario({"gear.lift_fraction": 1.0}, **POLY)
    start = GearState(body=0.0, body_velocity=0.0, axle=0.0, axle_velocity=0.0)
    new, _ = gear_step(start, params, 1e-5, strut_model="polytropic")
    assert float(new.axle_velocity) == pytest.approx(1e-5 * G)  # gravity only, no preload
    out = td.simulate([{}], overrides={**small, **POLY}).iloc[0]
    assert out["status"] == "ok" and out["peak_load_n"] > 0


# --- laboratory rig -------------------------------------------------------------------------------


def test_locked_rig_surface_follows_the_semi_infinite_solution_and_energy_is_mu_f_v_t():
    load, speed, mu, eta, duration = 1e5, 10.0, 0.65, 0.9, 0.2
    params, _ = scenario({"rig.load": load, "speed": speed})
    _, width, length = (float(x) for x in contact_patch(jnp.asarray(load), params))
    fine = {"numerics.n_theta": 512, "numerics.n_z": 16, "thermal.band_width": width}
    out = td.simulate_rig(
        [{"rig.load": load, "speed": speed, "mu": mu}], time=duration, overrides=fine,
        precision="float64",
    ).iloc[0]  # fmt: skip
    np.testing.assert_allclose(out["friction_energy_j"], mu * load * speed * duration, rtol=1e-9)
    # a column fully under the patch takes eta mu F v spread over its share L x b of the strip
    flux = eta * mu * load * speed / (length * width)
    effusivity = math.sqrt(0.25 * 1125.0 * 1900.0)
    rise = 2.0 * flux * math.sqrt(duration / math.pi) / effusivity
    np.testing.assert_allclose(out["peak_surface_temp_c"] - 22.0, rise, rtol=0.02)
    assert out["status"] == "ok"


def test_rig_command_line_and_bad_length(capsys):
    from touchdown.cli import main

    argv = ["rig", "--load", "1e5", "--speed", "10,20", "--distance", "1", "--format", "json"]
    assert main([*argv, "--set", "numerics.n_theta=64"]) == 0
    import json

    rows = json.loads(capsys.readouterr().out)
    assert [r["rig_distance_m"] for r in rows] == pytest.approx([1.0, 1.0], abs=0.01)
    assert all(r["status"] == "ok" for r in rows)
    assert main(["rig", "--load", "1e5", "--time", "-1"]) == 2
    assert "time = -1.0 is not allowed: must be > 0" in capsys.readouterr().err
    for args, words in [
        (["--speed", "0", "--distance", "10"], "speed = 0.0 is out of range"),  # was 1/0
        (["--speed", "1", "--distance", "1e9"], "takes 1e+09 s: must take at most 10 s"),
        (["--time", "11"], "time = 11 s is too long: must be at most 10 s"),
    ]:
        assert main(["rig", "--load", "1e5", *args]) == 2
        assert words in capsys.readouterr().err
