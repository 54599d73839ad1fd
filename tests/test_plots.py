"""Plots on a tiny sweep, `touchdown plot` with failed rows, and every notebook end to end at
small size (TOUCHDOWN_SMALL=1)."""

import os
import subprocess
import sys
from pathlib import Path

import pytest

import touchdown as td
from touchdown import plot

ROOT = Path(__file__).parents[1]
TINY = """
[fixed]
"numerics.n_theta" = 32
"numerics.n_z" = 8
"numerics.t_end" = 0.1
[axes.sink_rate]
values = [1.0, 3.0]
[axes.speed]
values = [60.0, 90.0]
[axes."numerics.thermal_every"]
values = [20, 400]
"""


@pytest.fixture(scope="module")
def tiny_sweep(tmp_path_factory):
    folder = tmp_path_factory.mktemp("sweep")
    (folder / "tiny.toml").write_text(TINY)
    # module scope runs before the per-test preset fixture: name the preset
    td.run_sweep(td.load_spec(folder / "tiny.toml"), folder / "out", preset="b747-400", quiet=True)
    return folder / "out"


def test_sweep_figures_have_labelled_axes_and_files(tiny_sweep, tmp_path):
    frame = td.read_dataset(tiny_sweep)
    figure, left_out = plot.map_figure(frame, "speed", "sink_rate", ["peak_temp_c", "wear_g"])
    not_ok = int((~frame["ok"]).sum())
    assert not_ok >= 4 and left_out == not_ok  # the unstable half of the rows, and any unsettled
    first = figure.axes[0]
    assert first.get_xlabel() == "ground speed [m/s]" and first.get_ylabel() == "sink rate [m/s]"
    assert any("[°C]" in ax.get_ylabel() for ax in figure.axes)  # the colour bar
    paths = plot.save(figure, tmp_path / "maps")
    assert [p.suffix for p in paths] == [".png", ".svg"] and all(
        p.stat().st_size > 0 for p in paths
    )
    history = td.simulate_history([{}], every=25, overrides={"numerics.n_theta": 32})
    landing = plot.landing_figure(history, ["static"])
    assert landing.axes[-1].get_xlabel() == "time after first contact [s]"
    assert plot.tread_figure(history[0]).axes[0].get_ylabel().startswith("tread position")


def test_plot_command_counts_the_rows_it_left_out(tiny_sweep, tmp_path, capsys):
    from touchdown.cli import main

    assert main(["plot", str(tiny_sweep), "--out", str(tmp_path / "figs")]) == 0
    out = capsys.readouterr().out
    not_ok = int((~td.read_dataset(tiny_sweep)["ok"]).sum())
    assert f"left out {not_ok} rows that are not ok" in out
    assert (tmp_path / "figs" / "peak_temp_and_wear_map.png").is_file()
    assert (tmp_path / "figs" / "peak_temp_distribution.svg").is_file()
    assert main(["plot", str(tmp_path / "absent"), "--out", str(tmp_path)]) == 2


@pytest.mark.slow
@pytest.mark.parametrize("notebook", sorted(p.name for p in (ROOT / "notebooks").glob("0*.py")))
def test_notebook_runs_at_small_size(notebook, tmp_path):
    env = {
        **os.environ,
        "TOUCHDOWN_SMALL": "1",
        "TOUCHDOWN_FIGURES": str(tmp_path),
        "MPLBACKEND": "Agg",
    }
    result = subprocess.run(
        [sys.executable, notebook],
        cwd=ROOT / "notebooks",
        env=env,
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert result.returncode == 0, result.stderr[-3000:]
    assert list(tmp_path.glob("*.png")), "the notebook wrote no figure"
