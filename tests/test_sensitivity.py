"""Global sensitivity (touchdown.studies.sensitivity): Sobol indices that see what each input can
and
cannot change, and the specs the analysis refuses."""

import io

import pandas as pd
import pytest
from helpers import SMALL_FIXED

import touchdown as td
from touchdown.execution.sweep import load_spec, read_dataset
from touchdown.interfaces.cli import main
from touchdown.studies.sensitivity import run_sensitivity


def write(tmp_path, text, name="spec.toml"):
    path = tmp_path / name
    path.write_text(text)
    return path


SOBOL = (
    SMALL_FIXED
    + """
[sample]
count = 8
seed = 3
[sample.bounds]
prespin = [0.0, 1.0]
"wear.archard_k" = [2e-4, 8e-4]
"""
)


def test_sobol_indices_see_what_each_input_can_and_cannot_change(tmp_path, capsys):
    out = tmp_path / "sobol"
    # chunks of 8 rows: the coarse kernel the other tests compiled
    args = ["sensitivity", str(write(tmp_path, SOBOL)), "--out", str(out), "--quiet",
            "--chunk-size", "8"]  # fmt: skip
    assert main([*args, "--metrics", "peak_temp_c,wear_g", "--format", "csv"]) == 0
    indices = pd.read_csv(out / "_sobol.csv").set_index(["metric", "input"])
    printed = pd.read_csv(io.StringIO(capsys.readouterr().out))
    assert len(printed) == 4
    assert len(read_dataset(out)) == 8 * (2 + 2)  # Saltelli: N (D + 2) rows
    # wear does not feed back into the heat: the Archard coefficient cannot move the temperature
    assert abs(indices.loc[("peak_temp_c", "wear.archard_k"), "ST"]) < 1e-12
    assert indices.loc[("peak_temp_c", "prespin"), "ST"] > 0.5
    # wear is linear in it, so it has a share there
    assert indices.loc[("wear_g", "wear.archard_k"), "ST"] > 0.01


@pytest.mark.parametrize(
    "extra, words",
    [
        ("[axes.mu]\nvalues = [0.6, 0.7]\n", r"only varying block is \[sample\]"),
        ("", "needs a power of two"),
    ],
)
def test_sensitivity_refuses_specs_it_cannot_analyse(tmp_path, extra, words):
    # a Sobol sweep of 12 rows is refused by load_spec already; Saltelli ignores the method
    count = "count = 8" if extra else 'method = "lhs"\ncount = 12'
    text = SOBOL.replace("count = 8", count) + extra
    with pytest.raises(td.InputError, match=words):
        run_sensitivity(load_spec(write(tmp_path, text)), tmp_path / "out", quiet=True)
    assert not (tmp_path / "out").exists()
