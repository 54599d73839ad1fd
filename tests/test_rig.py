"""The laboratory rig (docs/model.md §6, Rig): a locked slide against the semi-infinite solution,
the command line and its refusals."""

import json
import math

import jax.numpy as jnp
import numpy as np
import pytest
from helpers import SMALL_ARGS, scenario

import touchdown as td
from touchdown.interfaces.cli import main
from touchdown.physics.tyre import contact_patch


def test_locked_rig_surface_follows_the_semi_infinite_solution_and_energy_is_mu_f_v_t():
    load, speed, mu, eta, duration = 1e5, 10.0, 0.65, 0.9, 0.2
    params, _ = scenario({"rig.load": load, "speed": speed})
    _, width, length = (float(x) for x in contact_patch(jnp.asarray(load), params))
    # the fixed share eta of the heat; the strip is the rig load's footprint width by default
    fine = {"numerics.n_theta": 512, "numerics.n_z": 16, "thermal.partition": "fixed"}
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
    assert out["status"] == "ok" and out["rig_time_s"] == duration


def test_rig_command_line_and_bad_length(capsys):
    argv = ["rig", "--load", "1e5,2e5", "--speed", "10", "--distance", "1", "--format", "json"]
    assert main([*argv, *SMALL_ARGS]) == 0
    rows = json.loads(capsys.readouterr().out)
    assert [r["rig_distance_m"] for r in rows] == pytest.approx([1.0, 1.0], abs=0.01)
    assert all(r["status"] == "ok" for r in rows)
    assert rows[1]["friction_energy_j"] == pytest.approx(2 * rows[0]["friction_energy_j"])
    assert main(["rig", "--load", "1e5", "--time", "-1"]) == 2
    assert "time = -1.0 is not allowed: must be > 0" in capsys.readouterr().err
    for args, words in [
        (["--speed", "0", "--distance", "10"], "speed = 0.0 is out of range"),  # was 1/0
        (["--speed", "1", "--distance", "1e9"], "takes 1e+09 s: must take at most 10 s"),
        (["--time", "11"], "time = 11 s is too long: must be at most 10 s"),
    ]:
        assert main(["rig", "--load", "1e5", *args]) == 2
        assert words in capsys.readouterr().err
