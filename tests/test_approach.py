"""The approach phase on tables (docs/approach.md): rotor sizing against brute force, statuses,
the chain to the touchdown, refusals, the command line and sweep files."""

import io
import json

import jax
import jax.numpy as jnp
import numpy as np
import pandas as pd
import pytest
from helpers import FE, SMALL, scenario

import touchdown as td
from touchdown.interfaces.cli import main
from touchdown.physics import turbine
from touchdown.studies import approach as ap


def design(**values):
    params, _ = scenario(values)
    return params


@pytest.mark.slow
def test_sizing_agrees_with_a_brute_force_scan_of_heights():
    rows = [{}, {"turbine.blades": 3, "approach.air_speed": 70.0},
            {"turbine.stages": 2, "turbine.shield": 1, "approach.time": 30.0}]  # fmt: skip
    target = 40.0
    sized = td.size_turbine(rows, target_omega=target, tolerance=1e-5)
    assert (sized["status"] == "solved").all()
    assert (sized["omega_final_rad_s"] >= target).all()  # the safe end of the bracket
    heights = np.linspace(0.0, 2.0, 20_001)  # 1e-4 m apart
    rtol = turbine.default_rtol(np.float64)
    kernel = jax.jit(jax.vmap(lambda p, h: turbine.final_speed(turbine.with_height(p, h), rtol)))
    for i, row in enumerate(rows):
        p = design(**row)
        batch = jax.tree.map(lambda x: jnp.full(heights.size, x), p)
        final = np.asarray(kernel(batch, jnp.asarray(heights))[0])
        brute = heights[np.argmax(final >= target)]
        assert sized["height_m"][i] == pytest.approx(brute, abs=1e-4 + 1e-5)


@pytest.mark.slow
def test_sizing_statuses():
    """Solved; safe at zero (a wheel spun to 50 rad/s loses < 10 rad/s to drag in 1 s); out of
    reach within 1 m of rotor in 1 s."""
    sized = td.size_turbine(
        [{}, {"approach.omega0": 50.0, "approach.time": 1.0}, {"approach.time": 1.0}],
        target_omega=40.0,
        max_height=1.0,
    )
    assert list(sized["status"]) == ["solved", "safe_at_zero", "unreachable"]
    assert sized["height_m"][1] == 0.0
    assert np.isnan(sized["height_m"][2])  # no height, and the tallest rotor falls short
    assert sized["omega_final_rad_s"][2] < 40.0
    # a target above the runaway speed of the rotor is out of reach at any height
    runaway = 1.7 * 80.7 / 0.255
    far = td.size_turbine([{}], target_omega=runaway * 1.01, max_height=5.0)
    assert far["status"][0] == "unreachable"


@pytest.mark.slow
def test_sized_rotor_keeps_the_touchdown_below_t_crit():
    """The chain: minimum pre-spin -> target speed -> height -> touchdown with the rotor's
    torque on: the peak is at or below t_crit + 1 K (the solvers return safe ends). On the
    FE-equivalent wheel, which needs a pre-spin (the physical one is safe at zero)."""
    landings = [
        {},
        {"sink_rate": 3.0, "turbine.blades": 3},
        {"sink_rate": 3.5, "spin_torque": 500.0},
    ]
    frame = td.turbine_for_landing(landings, preset=FE, overrides=SMALL)
    assert (frame["status"] == "ok").all()
    assert (frame["prespin_status"] == "solved").all()
    assert (frame["peak_temp_c"] <= 200.0 + 1.0).all()
    assert (frame["omega_final_rad_s"] >= frame["target_omega_rad_s"]).all()
    assert (frame["spin_torque_n_m"] > 0).all()
    # the rotor's own torque after contact helps: without it the same pre-spin is hotter
    # (the third row's own drive torque stays on in both: the rotor's adds to it)
    torques = [row.get("spin_torque", 0.0) for row in landings]
    without = td.simulate(
        [{"sink_rate": s, "prespin": p, "spin_torque": q}
         for s, p, q in zip(frame["sink_rate"], frame["prespin_final"], torques, strict=True)],
        preset=FE, overrides=SMALL,
    )  # fmt: skip
    assert (without["peak_temp_c"].to_numpy() >= frame["peak_temp_c"].to_numpy() - 1e-3).all()


@pytest.mark.parametrize(
    "row, message",
    [
        (
            {"turbine.diameter": 0.0},
            "turbine.diameter = 0.0 is out of range: must be in (0, 2.5] m",
        ),
        ({"turbine.height": -0.1}, "turbine.height = -0.1 is out of range"),
        ({"turbine.overlap": 0.6}, "turbine.overlap = 0.6 is out of range: must be in [0, 0.5]"),
        ({"turbine.blades": 4}, "turbine.blades = 4 is out of range: must be an integer in [2, 3]"),
        ({"turbine.stages": 1.5}, "turbine.stages = 1.5 is not an integer"),
        ({"approach.time": 0.0}, "approach.time = 0.0 is out of range"),
    ],
)
def test_bad_geometry_is_refused_before_any_work(row, message):
    with pytest.raises(td.InputError, match=message.replace("(", r"\(").replace(")", r"\)")
                       .replace("[", r"\[").replace("]", r"\]")):  # fmt: skip
        td.simulate_turbine([row])


def test_sizing_options_are_checked():
    """Each message names the argument as the caller spelled it."""
    with pytest.raises(td.InputError, match="max_height = 0"):
        td.size_turbine([{}], target_omega=40.0, max_height=0.0)
    with pytest.raises(td.InputError, match=r"^tolerance = 0 is not allowed: must be in \(0, 0.1"):
        td.size_turbine([{}], target_omega=40.0, tolerance=0)
    with pytest.raises(td.InputError, match=r"^height_tolerance = 0.5 is not allowed"):
        td.turbine_for_landing([{}], height_tolerance=0.5)
    with pytest.raises(td.InputError, match="target_omega"):
        td.size_turbine([{}], target_omega=-1.0)
    with pytest.raises(td.InputError, match="needs target_omega or target_prespin"):
        td.size_turbine([{}])


def test_cli_turbine_modes(capsys):
    argv = ["turbine", "--height", "0.3,0.6", "--format", "json", "--precision", "float64"]
    assert main(argv) == 0
    rows = json.loads(capsys.readouterr().out)
    assert [r["turbine.height"] for r in rows] == [0.3, 0.6]
    assert rows[1]["omega_final_rad_s"] > rows[0]["omega_final_rad_s"]
    api = td.simulate_turbine([{"turbine.height": 0.3}, {"turbine.height": 0.6}])
    assert rows[0]["omega_final_rad_s"] == pytest.approx(api["omega_final_rad_s"][0], rel=1e-12)

    assert main(["turbine", "--shield", "maybe"]) == 2
    assert "--shield = 'maybe' is not allowed: must be yes or no" in capsys.readouterr().err
    assert main(["turbine", "--target-prespin", "min", "--height", "0.3"]) == 2
    assert "leave out --height" in capsys.readouterr().err
    assert main(["turbine", "--target-prespin", "min", "--p-max", "2.5"]) == 2
    assert "p_max = 2.5 is not allowed: must be in (0, 2]" in capsys.readouterr().err


@pytest.mark.slow
def test_cli_turbine_sizes_the_height_for_a_target(capsys):
    assert main(["turbine", "--target-prespin", "0.3", "--blades", "2,3", "--shield", "no,yes",
                 "--format", "csv"]) == 0  # fmt: skip
    sized = pd.read_csv(io.StringIO(capsys.readouterr().out))
    assert list(sized["status"]) == ["solved", "solved"]
    assert {"omega_final_rad_s", "time_to_target_s", "height_m", "cp_mean",
            "torque_mean_n_m"} <= set(sized.columns)  # fmt: skip
    target = 0.3 * 75.6 / 0.6223
    assert sized["target_omega_rad_s"][0] == pytest.approx(target)


@pytest.mark.slow
def test_turbine_sweep_file_writes_parquet(tmp_path, capsys):
    spec = tmp_path / "turbines.toml"
    spec.write_text(
        'name = "turbines"\n[axes]\n"turbine.blades" = {values = [2, 3]}\n'
        '"approach.air_speed" = {values = [70, 90]}\n'
    )
    out = tmp_path / "out"
    assert main(["turbine", str(spec), "--out", str(out), "--target-omega", "30",
                 "--quiet"]) == 0  # fmt: skip
    capsys.readouterr()
    frame = td.read_dataset(out)
    assert len(frame) == 4 and frame["ok"].all()
    expected = td.size_turbine(
        [{"turbine.blades": b, "approach.air_speed": u} for b in (2, 3) for u in (70, 90)],
        target_omega=30.0,
        precision="float32",
    )
    np.testing.assert_allclose(frame["height_m"], expected["height_m"], rtol=1e-5)
    # heights in the file: those rotors are simulated, the target only times them
    spec.write_text('name = "rotors"\n[axes]\n"turbine.height" = {values = [0.05, 0.8]}\n')
    out = tmp_path / "simulated"
    assert main(["turbine", str(spec), "--out", str(out), "--target-omega", "30",
                 "--quiet"]) == 0  # fmt: skip
    capsys.readouterr()
    simulated = td.read_dataset(out)
    assert list(simulated["turbine.height"]) == [0.05, 0.8]
    assert list(simulated["reached_target"]) == [False, True]


@pytest.mark.slow
def test_history_spans_the_budget_and_ends_where_the_spin_up_does():
    history = ap.turbine_history([{}, {"turbine.height": 0.6}], samples=46)
    assert history["omega_rad_s"].shape == (2, 46) and list(history["status"]) == ["ok", "ok"]
    assert history["omega_rad_s"][0, 0] == 0.0
    np.testing.assert_allclose(history["time_s"][:, -1], [45.0, 45.0])
    spun = td.simulate_turbine([{}, {"turbine.height": 0.6}])
    np.testing.assert_allclose(history["omega_rad_s"][:, -1], spun["omega_final_rad_s"], rtol=1e-7)
