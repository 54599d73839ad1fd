"""Calibration and validation: recovery of known parameters from synthetic references, gradients
of the fit, bad reference files, the side-by-side table."""

import json
import math

import jax
import jax.numpy as jnp
import numpy as np
import pandas as pd
import pytest

import touchdown as td
from touchdown.calibrate import calibrate, objective, read_reference
from touchdown.cli import main

#: three landings, the reference cases' inputs at a coarse resolution; a fit runs one horizon,
#: so the reference is made over that one too (t_max = t_end: no longer runs)
SMALL = {
    "numerics.n_theta": 64, "numerics.n_z": 12, "numerics.t_end": 0.16, "numerics.t_max": 0.16,
}  # fmt: skip
ROWS = [
    {"case": "static", "speed": 75.6, "sink_rate": 2.5, "prespin": 0.0},
    {"case": "half", "speed": 75.6, "sink_rate": 2.5, "prespin": 0.5},
    {"case": "slow", "speed": 60.0, "sink_rate": 1.5, "prespin": 0.2},
]
TRUE = {"tyre.inertia": 45.0, "thermal.report_depth": 1.5e-3, "wear.archard_k": 3e-4}
METRICS = ["peak_temp_c", "wear_g", "skid_time_s", "max_omega_rad_s"]


@pytest.fixture(scope="module")
def synthetic(tmp_path_factory):
    """A reference file made by the model itself at known parameter values."""
    inputs = [{k: v for k, v in r.items() if k != "case"} for r in ROWS]
    model = td.simulate(inputs, preset="b747-400", overrides={**SMALL, **TRUE}, precision="float64")
    frame = pd.DataFrame(ROWS)
    for metric in METRICS:
        frame[metric] = model[metric]
    frame["note"] = "synthetic"  # carried through
    path = tmp_path_factory.mktemp("ref") / "synthetic.csv"
    frame.to_csv(path, index=False)
    return path


@pytest.fixture(scope="module")
def reference_file(tmp_path_factory):
    """A reference file of the synthetic one's form, its metric values made up: for checks that
    refuse input before any simulation runs."""
    frame = pd.DataFrame(ROWS)
    for i, metric in enumerate(METRICS):
        frame[metric] = [100.0 + i, 90.0 + i, 80.0 + i]
    frame["note"] = "made up"
    path = tmp_path_factory.mktemp("ref") / "made_up.csv"
    frame.to_csv(path, index=False)
    return path


@pytest.mark.parametrize(
    "start",
    [
        {},  # the preset's values: inertia 31.4, d_rep 2 mm, K_e 4.6e-4
        {"tyre.inertia": 80.0, "thermal.report_depth": 0.8e-3, "wear.archard_k": 1e-4},
        {"tyre.inertia": 20.0, "thermal.report_depth": 3e-3, "wear.archard_k": 2e-3},
    ],
    ids=["preset", "high", "low"],
)
@pytest.mark.slow
def test_fit_recovers_known_parameters_from_any_start(synthetic, start, tmp_path):
    result = calibrate(
        synthetic,
        list(TRUE),
        start=start,
        preset="b747-400",
        overrides=SMALL,
        max_iter=40,
        progress=None,
    )
    for name, value in TRUE.items():
        np.testing.assert_allclose(result.values[name], value, rtol=0.02, err_msg=name)
    assert result.loss < 1e-4
    assert list(result.table["note"]) == ["synthetic"] * 3
    path = tmp_path / "fitted.toml"
    path.write_text(result.parameter_file())
    assert "reference_sha256" in path.read_text()
    assert td.load_param_file(path)["tyre.inertia"] == pytest.approx(result.values["tyre.inertia"])


@pytest.mark.slow
@pytest.mark.parametrize("band_weight", [0.0, 30.0])
def test_fit_gradient_matches_finite_differences(synthetic, band_weight):
    obj = objective(
        synthetic, list(TRUE), preset="b747-400", overrides=SMALL, band_weight=band_weight
    )
    z = obj.z0 + jnp.asarray([0.3, -0.2, 0.1])
    if band_weight:  # the penalty is active here: some residual lies beyond 0.9 of its band
        assert float(jnp.max(jnp.abs(obj.residuals(z)))) > 1.0
    grad = np.asarray(jax.grad(obj.loss)(z))  # J^T r with J from forward mode
    loss = jax.jit(obj.loss)
    for i in range(z.size):
        h = 1e-5
        e = jnp.zeros_like(z).at[i].set(h)
        fd = (float(loss(z + e)) - float(loss(z - e))) / (2 * h)
        # central differences of a float64 loss: truncation ~h^2, round-off ~1e-16/h
        np.testing.assert_allclose(grad[i], fd, rtol=1e-4, atol=1e-8)


def test_bad_reference_files_are_named(tmp_path, reference_file):
    frame = pd.read_csv(reference_file)
    misspelt = tmp_path / "misspelt.csv"
    frame.rename(columns={"wear_g": "wear_gr"}).to_csv(misspelt, index=False)
    with pytest.raises(td.InputError, match=r"column 'wear_gr' .* did you mean 'wear_g'"):
        read_reference(misspelt)
    no_metrics = tmp_path / "inputs_only.csv"
    frame[["case", "speed", "prespin"]].to_csv(no_metrics, index=False)
    with pytest.raises(td.InputError, match="no metric columns"):
        read_reference(no_metrics)
    with pytest.raises(td.InputError, match="'min_omega_rad_s' is not a column"):
        calibrate(reference_file, ["tyre.inertia"], metrics=["min_omega_rad_s"], progress=None)
    with pytest.raises(td.InputError, match="did you mean 'tyre.inertia'"):
        calibrate(reference_file, ["tyre.inertai"], progress=None)
    with pytest.raises(td.InputError, match="does not exist"):
        read_reference(tmp_path / "absent.csv")


def test_a_fit_that_diverged_writes_no_parameter_file(reference_file, tmp_path, monkeypatch,
                                                     capsys):  # fmt: skip
    import types

    diverged = types.SimpleNamespace(
        values={"tyre.inertia": math.nan}, loss=math.nan, iterations=43
    )
    monkeypatch.setattr("touchdown.cli.calibrate", lambda *a, **k: diverged)
    out = tmp_path / "fit.toml"
    argv = ["calibrate", str(reference_file), "--fit", "tyre.inertia", "--out", str(out)]
    assert main(argv) == 2
    assert "the fit diverged (loss nan after 43 iterations" in capsys.readouterr().err
    assert not out.exists()


def test_ctrl_c_in_a_fit_says_how_to_go_on(reference_file, tmp_path, monkeypatch, capsys):
    """An interrupted fit writes no parameter file and points to its progress lines and --start:
    one line on stderr (after the iterations' lines), status 130."""
    def interrupted(*args, progress, **kwargs):
        progress("iteration   1  loss 0.5  tyre.inertia = 40  (1.0 s)")
        raise KeyboardInterrupt

    monkeypatch.setattr("touchdown.cli.calibrate", interrupted)
    out = tmp_path / "fit.toml"
    argv = ["calibrate", str(reference_file), "--fit", "tyre.inertia", "--out", str(out)]
    assert main(argv) == 130
    progress, message = capsys.readouterr().err.splitlines()
    assert progress.startswith("iteration   1")
    assert message.startswith(f"touchdown: interrupted; {out} not written") and "--start" in message
    assert not out.exists()


@pytest.mark.parametrize(
    "options, words",
    [  # each used to run the whole fit: a NaN loss, or a start or weight silently dropped
        ({"weights": {"peak_temp_c": -1.0}}, r"--weights peak_temp_c = -1.0 is not allowed"),
        ({"weights": {"peak_tmp": 1.0}}, r"'peak_tmp' is not a fitted metric"),
        ({"metrics": ["peak_temp_c"], "weights": {"peak_temp_c": 0.0}}, "every weight is 0"),
        ({"start": {"tyre.inertia": 1e9}}, r"--start tyre.inertia = 1000000000.0 .* \[10, 200\]"),
        ({"start": {"tyre.radius": 0.6}}, r"'tyre.radius' is not a fitted parameter"),
    ],
)
def test_fit_options_are_refused_before_any_work(reference_file, options, words):
    with pytest.raises(td.InputError, match=words):
        calibrate(reference_file, ["tyre.inertia"], progress=None, **options)


def test_validate_json_has_reference_model_and_errors(capsys):
    argv = ["validate", "--format", "json"]
    assert main([*argv, "--set", "numerics.n_theta=64", "--set", "numerics.n_z=12"]) == 0
    rows = json.loads(capsys.readouterr().out)
    assert [r["case"] for r in rows] == ["static", "prespin_50", "prespin_100"]
    first = rows[0]
    for key in ("peak_temp_c_ref", "peak_temp_c_model", "peak_temp_c_error", "omega0_thesis_rad_s"):
        assert key in first
    assert first["peak_temp_c_rel_error"] == pytest.approx(
        first["peak_temp_c_error"] / first["peak_temp_c_ref"]
    )
    assert first["min_omega_rad_s_rel_error"] is None  # reference 0: no relative error


TARGETS = [  # (metric, kind, tolerance) of the calibration issue, on every reference row
    ("peak_temp_c", "rise", 0.10),
    ("wear_g", "rel", 0.10),
    ("max_omega_rad_s", "rel", 0.05),
    ("min_omega_rad_s", "abs", 5.0),
    ("full_skid_time_s", "abs", 0.01),
    ("skid_time_s", "abs", 0.03),
]


@pytest.fixture(scope="module")
def calibrated_table():
    return td.validate(preset="b747-400-calibrated", precision="float64")


def _misses(table):
    misses = []
    for metric, kind, tol in TARGETS:
        ref, model = table[f"{metric}_ref"], table[f"{metric}_model"]
        if kind == "rise":
            error = (model - 22.0) / (ref - 22.0) - 1.0
        elif kind == "rel":
            error = model / ref - 1.0
        else:
            error = model - ref
        for case, e in zip(table["case"], error, strict=True):
            if abs(e) > tol:
                misses.append((case, metric, round(float(e), 4)))
    return misses


def test_calibrated_preset_meets_every_target(calibrated_table):
    """The shipped fit (docs/validation.md): every target on every row, and the ordering
    static > 50 % > 100 % of peak temperature and wear. The 50 % row's peak rise is the tightest
    (+9.1 % against +-10 %): the fit's band penalty holds it inside its band."""
    assert _misses(calibrated_table) == []
    for metric in ("peak_temp_c", "wear_g"):  # the ordering static > 50 % > 100 %
        values = calibrated_table[f"{metric}_model"].to_numpy()
        assert values[0] > values[1] > values[2], metric


def test_default_preset_is_the_calibrated_one():
    default = td.build_table([{}]).iloc[0]
    assert default["tyre.wheel_model"] == "ring" and default["tyre.prespin_mode"] == "rim_only"
    physical = td.build_table([{}], preset="b747-400").iloc[0]
    assert physical["tyre.inertia"] == 31.4 and physical["tyre.wheel_model"] == "rigid"
