"""Archard wear with temperature-dependent hardness (docs/model.md §9)."""

import jax.numpy as jnp
import numpy as np
from helpers import scenario

import touchdown as td
from touchdown.physics.wear import hardness, shore_hardness


def test_hardness_follows_gents_relation_and_the_shore_scale_is_clamped():
    params, _ = scenario({"wear.shore_20": 70.0, "wear.shore_200": 55.0})
    temperature = jnp.asarray([20.0, 110.0, 200.0, 2000.0, -500.0])
    shore = np.asarray(shore_hardness(temperature, params))
    # linear between the two points, clamped to [40, 80] beyond them
    np.testing.assert_allclose(shore, [70.0, 62.5, 55.0, 40.0, 80.0])
    modulus = 0.0981 * (56.0 + 7.62336 * shore) / (0.137505 * (254.0 - 2.54 * shore))  # MPa
    np.testing.assert_allclose(np.asarray(hardness(temperature, params)), 1e6 * modulus, rtol=1e-14)


def test_wear_is_linear_in_the_archard_coefficient_and_does_not_feed_back(small):
    """Archard: the mass worn is K_e times the slip work over the hardness, and nothing in the
    heat or the mechanics reads it back."""
    rows = [{"prespin": 0.2, "wear.archard_k": k} for k in (1e-4, 3e-4)]
    out = td.simulate(rows, overrides=small)
    np.testing.assert_allclose(out["wear_g"][1], 3.0 * out["wear_g"][0], rtol=1e-12)
    np.testing.assert_allclose(out["peak_wear_rate_g_s"][1], 3.0 * out["peak_wear_rate_g_s"][0],
                               rtol=1e-12)  # fmt: skip
    for metric in ("peak_temp_c", "friction_energy_j", "skid_time_s"):
        assert out[metric][0] == out[metric][1], metric


def test_peak_temperature_and_wear_fall_with_prespin(small):
    """The headline trend, on the default preset: a faster pre-spun rim leaves less slip."""
    out = td.simulate([{"prespin": p} for p in np.linspace(0.0, 1.0, 6)], overrides=small)
    assert out["ok"].all()
    assert np.all(np.diff(out["peak_temp_c"]) < 0)
    assert np.all(np.diff(out["wear_g"]) < 0)
