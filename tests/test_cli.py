"""The `touchdown` command line: refusals, formats, parity with the API."""

import io
import json
from contextlib import redirect_stderr, redirect_stdout

import numpy as np
import pandas as pd
import pytest

import touchdown as td
from touchdown.cli import main

SMALL = ["--set", "numerics.n_theta=32", "--set", "numerics.n_z=8", "--set", "numerics.t_end=0.1"]


def run_cli(*args):
    out, err = io.StringIO(), io.StringIO()
    with redirect_stdout(out), redirect_stderr(err):
        try:
            code = main(list(args))
        except SystemExit as exit_:
            code = exit_.code
    return code, out.getvalue(), err.getvalue()


@pytest.mark.parametrize(
    "args, words",
    [
        (["--speed", "-5"], ["speed", "-5", "(0, 150]"]),
        (["--sink-rate", "0,nan"], ["sink_rate", "nan"]),
        (["--prespin", "2.5"], ["prespin", "2.5", "[0, 2]"]),
        (["--set", "tyre.inertia=0"], ["tyre.inertia", "0", "(0, 10000]"]),
        (["--set", "tyre.inertai=40"], ["tyre.inertai", "tyre.inertia"]),
        (["--surface", "tarmac"], ["surface", "tarmac", "dry_asphalt"]),
        (["--friction", "coulomb"], ["friction.model", "coulomb", "burckhardt"]),
        (["--preset", "a380"], ["preset", "a380", "default"]),
        (["--speed", "60,70", "--prespin", "0,0.5,1"], ["speed has 2", "prespin has 3"]),
        (["--set", "numerics.thermal_every=200"], ["unstable", "must be <="]),
        (["--set", "gear.wheel_mass=2", "--set", "gear.strut_damping=1e6"], ["mechanical step"]),
        (["--precision", "float16"], ["precision", "float16"]),
        (["--set", "numerics.n_theta=inf"], ["numerics.n_theta", "inf", "[8, 8192]"]),
        (["--friction", "burckhardt", "--set", "friction.c3=2"], ["friction.c3", "2", "1.197"]),
    ],
)
def test_bad_input_is_one_clear_line_and_exit_status_2(args, words):
    code, out, err = run_cli("run", *args)
    assert code == 2
    assert out == ""
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("touchdown: error:"), err
    assert "Traceback" not in err
    for word in words:
        assert word in lines[0], (word, lines[0])


@pytest.mark.parametrize(
    "name, values",
    [
        ("speed", [150.0, 60.0, 0.0, 200.0]),
        ("speed", [60, "abc", -1]),
        ("speed", [60.0, "70", True]),
        ("numerics.n_theta", [8, 8192, 64.5, 7]),
        ("numerics.n_theta", [64, float("inf")]),
        ("prespin", [0.5, float("nan")]),
        ("friction.model", ["constant", 3, "coulomb"]),
        ("surface", ["ice", "snow", "tarmac"]),
    ],
)
def test_a_tables_first_bad_row_gets_the_single_value_checks_message(name, values):
    # the table checks whole columns at once; each value checked alone is the reference
    from touchdown.scenarios import check_value

    expected = None
    for i, value in enumerate(values):
        try:
            check_value(name, value)
        except td.InputError as err:
            expected = f"row {i}: {err}"
            break
    if expected is None:
        assert len(td.build_table([{name: v} for v in values])) == len(values)
        return
    with pytest.raises(td.InputError) as err:
        td.build_table([{name: v} for v in values])
    assert str(err.value) == expected


def test_a_missing_cell_is_the_default_and_a_nan_number_is_refused():
    """A key missing from one mapping and a DataFrame's missing cell (pd.NA, None, a text
    column's NaN, as pandas builds from records) leave the row to the lower layers (here the
    override); a NaN in a number column is a value, and refused."""
    records = [{"speed": 60.0, "surface": "ice"}, {"mu": 0.5}]
    frame = pd.DataFrame(
        {
            "speed": pd.array([60.0, None], dtype="Float64"),
            "surface": ["ice", None],
            "mu": pd.Series([pd.NA, 0.5], dtype=object),
        }
    )
    for rows in (records, frame):
        table = td.build_table(rows, overrides={"mu": 0.7})
        assert list(table["speed"]) == [60.0, 75.6] and list(table["mu"]) == [0.7, 0.5]
        assert list(table["surface"]) == ["ice", "dry_concrete"]
    for column in (pd.Series([60.0, np.nan]), pd.Series([60.0, np.nan], dtype=object)):
        with pytest.raises(td.InputError, match="row 1: speed = nan is not allowed"):
            td.build_table(pd.DataFrame({"speed": column}))


def test_a_series_is_one_row_and_a_row_that_is_no_mapping_is_named():
    """A Series (a row of another table) raised TypeError 'float object is not iterable', a
    list holding a number 'int object is not iterable'."""
    table = td.build_table(pd.Series({"speed": 60.0, "prespin": 0.5}))
    assert (len(table), table["speed"][0], table["prespin"][0]) == (1, 60.0, 0.5)
    with pytest.raises(td.InputError, match=r"scenarios: row 1 = 2 is not allowed: each row"):
        td.build_table([{"speed": 60.0}, 2])
    with pytest.raises(td.InputError, match="scenarios = str is not allowed"):
        td.build_table("speed")


def test_parameter_file_errors_name_the_file_and_key(tmp_path):
    bad_type = tmp_path / "bad_type.toml"
    bad_type.write_text('[tyre]\ninertia = "heavy"\n')
    code, _, err = run_cli("run", "--params", str(bad_type))
    assert code == 2 and "bad_type.toml" in err and "tyre.inertia" in err and "heavy" in err
    unknown = tmp_path / "unknown.toml"
    unknown.write_text("[tyre]\ncolour = 3\n")
    code, _, err = run_cli("run", "--params", str(unknown))
    assert code == 2 and "tyre.colour" in err
    good = tmp_path / "good.toml"
    good.write_text("speed = 70.0\n[tyre]\ninertia = 60.0\n")
    code, out, _ = run_cli("run", "--params", str(good), "--format", "json", *SMALL)
    assert code == 0 and json.loads(out)[0]["speed"] == 70.0


def test_json_and_csv_parse_back_to_the_api_numbers():
    args = ["--prespin", "0,0.5", "--sink-rate", "2.5", "--per-aircraft", *SMALL]
    code, text, _ = run_cli("run", *args, "--format", "json")
    assert code == 0
    rows = json.loads(text)
    code, csv_text, _ = run_cli("run", *args, "--format", "csv")
    assert code == 0
    from_csv = pd.read_csv(io.StringIO(csv_text))
    api = td.simulate(
        [{"prespin": 0.0}, {"prespin": 0.5}],
        overrides={"numerics.n_theta": 32, "numerics.n_z": 8, "numerics.t_end": 0.1},
        precision="float32",
        per_aircraft=True,
    )
    for metric in td.METRICS + ("aircraft_wear_g",):
        expected = api[metric].to_numpy()
        got_json = np.array([np.nan if r[metric] is None else r[metric] for r in rows])
        np.testing.assert_allclose(got_json, expected, rtol=1e-6, err_msg=metric)
        np.testing.assert_allclose(from_csv[metric], expected, rtol=1e-6, err_msg=metric)
    assert [r["status"] for r in rows] == list(api["status"])


def test_json_writes_nan_as_null():
    # t_end too short for the wheel to settle: skid_time_s is NaN, status not_settled
    code, text, _ = run_cli("run", "--set", "numerics.t_end=0.01", "--format", "json")
    row = json.loads(text)[0]
    assert code == 0 and row["skid_time_s"] is None and row["status"] == "not_settled"
    assert row["ok"] is False


def test_help_explains_options_with_units():
    code, out, _ = run_cli("run", "--help")
    assert code == 0
    for word in ("--speed", "[m/s]", "--sink-rate", "--prespin", "--set", "--per-aircraft"):
        assert word in out


def test_docs_list_every_parameter():
    from pathlib import Path

    text = (Path(__file__).parents[1] / "docs" / "model.md").read_text()
    missing = [name for name in td.REGISTRY if f"`{name}`" not in text]
    assert not missing
