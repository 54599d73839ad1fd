"""Sweep definitions, the chunked parquet writer, resume and shards."""

import json
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pyarrow.parquet as pq
import pytest
from helpers import SMALL, SMALL_FIXED

import touchdown as td
from touchdown.core import errors
from touchdown.execution import batch
from touchdown.execution.jobs import SimulateJob
from touchdown.execution.sweep import load_spec, read_dataset, run_sweep
from touchdown.interfaces.cli import main
from touchdown.studies.approach import TurbineJob
from touchdown.studies.prespin import MinPrespin

ROOT = Path(__file__).parents[1]


def write(tmp_path, text, name="spec.toml"):
    path = tmp_path / name
    path.write_text(text)
    return path


GRID = (
    SMALL_FIXED
    + """
[axes.sink_rate]
range = [1.0, 3.0, 3]
[axes.prespin]
values = [0.0, 0.5]
"""
)


def test_shipped_sweeps_parse_and_the_default_is_the_envelope():
    default = load_spec(None)
    design = default.design()
    assert len(design) >= 4000
    assert design["sink_rate"].min() == 0.5 and design["sink_rate"].max() == 5.0
    assert design["speed"].min() == 55.0 and design["speed"].max() == 95.0
    assert design["prespin"].min() == 0.0 and design["prespin"].max() == 1.0
    for name in ("thesis_cases", "monte_carlo", "surfaces"):
        spec = load_spec(ROOT / "sweeps" / f"{name}.toml")
        assert len(spec.design()) > 0 and spec.description


def test_grid_samples_random_and_cases_have_the_right_sizes_and_are_deterministic(tmp_path):
    text = (
        SMALL_FIXED
        + """
[axes.speed]
values = [60.0, 80.0]
[sample]
method = "sobol"
count = 8
seed = 3
[sample.bounds]
sink_rate = [0.5, 4.0]
[random]
count = 5
seed = 11
[random.mu]
dist = "truncnormal"
mean = 0.65
std = 0.1
low = 0.4
high = 0.9
"""
    )
    spec = load_spec(write(tmp_path, text))
    design = spec.design()
    assert len(design) == 2 * 8 * 5
    assert design["sink_rate"].between(0.5, 4.0).all() and design["mu"].between(0.4, 0.9).all()
    pd.testing.assert_frame_equal(design, load_spec(write(tmp_path, text, "again.toml")).design())
    lhs = load_spec(write(tmp_path, text.replace('"sobol"', '"lhs"'), "lhs.toml")).design()
    # Latin hypercube: each of the 8 strata of the sampled axis holds exactly one point
    strata = np.floor((lhs["sink_rate"].unique() - 0.5) / (3.5 / 8)).astype(int)
    assert sorted(strata) == list(range(8))


@pytest.mark.parametrize(
    "text, words",
    [
        ("name = 'x'\n[axes.sink_rate]\nvalues = []\n", ["axes.sink_rate.values", "non-empty"]),
        ("[axes.sink_rate]\nrange = [3.0, 1.0, 4]\n", ["axes.sink_rate.range", "reversed"]),
        ("[axes.sink_rate]\nrange = [1.0, 3.0, 1]\n", ["range = [1.0, 3.0, 1]", "count >= 2"]),
        ("[axes.sink_rat]\nvalues = [1.0]\n", ["sink_rat", "sink_rate"]),
        ("[axes.sink_rate]\nvalues = ['fast']\n", ["sink_rate", "fast"]),
        ("[axes.prespin]\nvalues = [0.5, 3.0]\n", ["prespin = 3.0", "[0, 2]"]),
        ("colour = 1\n[axes.prespin]\nvalues = [0.5]\n", ["colour"]),
        ("[random]\ncount = 4\n[random.mu]\ndist = 'cauchy'\n", ["random.mu.dist", "cauchy"]),
        (
            "[sample]\ncount = 4\n[sample.bounds]\nmu = [0.9, 0.1]\n",
            ["sample.bounds.mu", "reversed"],
        ),
        ("[axes.prespin\nvalues = [0.5]\n", ["not valid TOML"]),
        (
            "[sample]\ncount = 100\n[sample.bounds]\nmu = [0.1, 0.9]\n",
            ["sample.count = 100", "power of two (64 or 128)", "lhs"],
        ),
        # one name in two blocks: the axis hid the fixed value, the cross product renamed a pair
        ("[fixed]\nmu = 0.5\n[axes.mu]\nvalues = [0.4, 0.6]\n", ["mu is set in both [fixed]"]),
        (
            "[axes.mu]\nvalues = [0.4]\n[[cases]]\nmu = 0.5\n",
            ["mu is set in both [axes.mu] and [cases]"],
        ),
        ("name = 'x'\n", ["no rows"]),
    ],
)
def test_bad_sweep_files_name_file_key_value(tmp_path, text, words):
    path = write(tmp_path, text)
    with pytest.raises(td.InputError) as err:
        load_spec(path)
    message = str(err.value)
    assert str(path) in message
    for word in words:
        assert word in message, (word, message)


def test_unquoted_dotted_names_are_the_quoted_ones(tmp_path):
    """TOML reads tyre.inertia = 40 and [axes.tyre.radius] as nested tables; every block reads
    them as the dotted names (they were 'unknown parameter tyre'), and both spellings of one
    name are refused."""
    blocks = """
[fixed]
{q}tyre.inertia{q} = 40.0
[axes.{q}tyre.radius{q}]
values = [0.6, 0.65]
[sample]
count = 4
[sample.bounds]
{q}wear.archard_k{q} = [1e-4, 2e-4]
[random]
count = 2
[random.{q}thermal.h_air{q}]
dist = "uniform"
low = 10.0
high = 20.0
[[cases]]
{q}friction.model{q} = "burckhardt"
"""
    quoted = load_spec(write(tmp_path, blocks.format(q='"'), "quoted.toml"))
    plain = load_spec(write(tmp_path, blocks.format(q=""), "plain.toml"))
    assert quoted.fixed == plain.fixed == {"tyre.inertia": 40.0}
    pd.testing.assert_frame_equal(quoted.design(), plain.design())
    names = ["tyre.radius", "wear.archard_k", "thermal.h_air", "friction.model"]
    assert list(plain.design().columns) == names
    twice = '[fixed]\ntyre.inertia = 40.0\n"tyre.inertia" = 50.0\n[axes.speed]\nvalues = [60.0]\n'
    with pytest.raises(td.InputError, match="fixed: tyre.inertia is given twice"):
        load_spec(write(tmp_path, twice, "twice.toml"))


def test_a_case_may_refine_a_fixed_value(tmp_path):
    """[[cases]] on [fixed]: a case that names the parameter has its own value, one that does
    not keeps the fixed one (the row's own column wins, docs/sweeps.md)."""
    text = "[fixed]\nmu = 0.5\n[[cases]]\ncase = 'own'\nmu = 0.7\n[[cases]]\nspeed = 60.0\n"
    spec = load_spec(write(tmp_path, text))
    table = td.build_table(spec.design().drop(columns="case"), overrides=spec.fixed)
    assert list(table["mu"]) == [0.7, 0.5]
    assert list(table["speed"]) == [75.6, 60.0]


#: twelve rows: two chunks of 8 (the last one padded to 8: the kernel the other tests compiled)
GRID12 = GRID.replace("values = [0.0, 0.5]", "values = [0.0, 0.25, 0.5, 0.75]")


def test_parquet_parts_columns_metadata_and_manifest(tmp_path, monkeypatch):
    spec = load_spec(write(tmp_path, GRID12 + '\n[[cases]]\ncase = "a"\nmu = 0.6\n'))
    out = tmp_path / "out"
    sizes = []  # the rows of each kernel call
    kernel_of = batch.batched_kernel

    def spy(config, **settings):
        kernel = kernel_of(config, **settings)
        return lambda params: sizes.append(len(params.landing.speed)) or kernel(params)

    monkeypatch.setattr(batch, "batched_kernel", spy)
    manifest = run_sweep(spec, out, chunk_size=8, quiet=True)
    assert sizes == [8, 8]  # the short last part (4 rows) runs on the full parts' kernel
    parts = sorted(out.glob("part-*.parquet"))
    assert [p.name for p in parts] == ["part-00000.parquet", "part-00001.parquet"]
    table = pq.read_table(out)  # pyarrow reads the directory as one dataset
    assert table.num_rows == 12
    frame = read_dataset(out)
    for column in ("case_id", "case", *td.METRICS, "bounced", "ok", "status", "sink_rate"):
        assert column in frame.columns
    meta = pq.read_schema(parts[1]).metadata
    assert meta[b"touchdown.case_id_range"] == b"8,12"
    assert meta[b"touchdown.spec_hash"].decode() == spec.hash
    assert json.loads(meta[b"touchdown.params"])["numerics.n_theta"] == 64
    assert meta[b"touchdown.chunk_size"] == b"8" and manifest["chunk_size"] == 8
    for key in (b"version", b"jax_version", b"device", b"aircraft"):
        key = b"touchdown." + key
        assert meta[key]
    assert manifest["rows"] == 12
    assert (
        manifest["rows_ok"] == frame["ok"].sum() and manifest["rows_failed"] == (~frame["ok"]).sum()
    )
    assert json.loads((out / "_manifest.json").read_text())["rows_written"] == 12
    # the sweep's numbers are the API's
    prespins = (0.0, 0.25, 0.5, 0.75)
    api = td.simulate(
        [{"sink_rate": s, "prespin": p, "mu": 0.6} for s in (1.0, 2.0, 3.0) for p in prespins],
        overrides=SMALL,
        precision="float32",
    )
    np.testing.assert_allclose(frame["peak_temp_c"], api["peak_temp_c"], rtol=1e-6)
    assert list(frame["status"]) == list(api["status"])


@pytest.mark.slow
def test_history_files_hold_the_time_series_of_the_chosen_cases(tmp_path):
    spec = write(tmp_path, GRID)
    out = tmp_path / "out"
    assert main(["sweep", str(spec), "--out", str(out), "--history", "1,4", "--quiet"]) == 0
    manifest = json.loads((out / "_manifest.json").read_text())
    assert manifest["histories"] == {
        "1": "_history/case-000001.parquet",
        "4": "_history/case-000004.parquet",
    }
    assert len(pd.read_parquet(out)) == 6  # dataset readers skip the _history folder
    frame = read_dataset(out)
    history = td.read_history(out / "_history" / "case-000004.parquet")
    # 500 thermal steps of 0.4 ms (`contact`): every 4th (the first divisor giving <= 200),
    # plus t = 0
    assert history["time_s"].shape == (126,)
    assert history["temperature_c"].shape == (126, 64, 12)
    assert history["reported_temp_c"].shape == (126, 64)
    row = frame.iloc[4]
    np.testing.assert_allclose(
        history["friction_energy_j"][-1], row["friction_energy_j"], rtol=1e-5
    )
    np.testing.assert_allclose(history["wear_g"][-1], row["wear_g"], rtol=1e-5)
    assert history["reported_temp_c"].max() <= row["peak_temp_c"] + 1e-3
    meta = pq.read_schema(out / "_history" / "case-000004.parquet").metadata
    assert meta[b"touchdown.case_id"] == b"4"
    with pytest.raises(td.InputError, match=r"case id 6 is not in the sweep: must be in \[0, 5\]"):
        run_sweep(load_spec(spec), tmp_path / "bad", history=(6,), quiet=True)
    assert not (tmp_path / "bad" / "_history").exists()


def test_unstable_rows_are_marked_and_the_sweep_continues(tmp_path):
    text = SMALL_FIXED + '\n[axes."numerics.thermal_every"]\nvalues = [40, 400]\n'
    out = tmp_path / "out"
    run_sweep(load_spec(write(tmp_path, text)), out, quiet=True)
    frame = read_dataset(out)
    assert list(frame["status"]) == ["ok", "unstable"]
    assert np.isnan(frame["peak_temp_c"][1]) and not frame["ok"][1]
    # the mechanical step too: a 2 kg wheel under a 1e6 N s/m strut damper needs dt < 4 us
    text = (
        SMALL_FIXED
        + '"gear.strut_damping" = 1e6\n[axes."gear.wheel_mass"]\nvalues = [184.4, 2.0]\n'
    )
    spec = load_spec(write(tmp_path, text, "gear.toml"))
    manifest = run_sweep(spec, tmp_path / "gear", history=(1,), quiet=True)
    assert list(read_dataset(tmp_path / "gear")["status"]) == ["ok", "unstable"]
    assert manifest["histories"]["1"].startswith("not run: the thermal or mechanical step")


def test_shard_union_equals_the_full_run(tmp_path):
    spec = load_spec(write(tmp_path, GRID12))
    run_sweep(spec, tmp_path / "full", chunk_size=8, quiet=True)
    for i in range(2):
        run_sweep(spec, tmp_path / "sharded", chunk_size=8, shard=(i, 2), quiet=True, resume=i > 0)
    pd.testing.assert_frame_equal(
        read_dataset(tmp_path / "full"), read_dataset(tmp_path / "sharded")
    )


@pytest.mark.slow
def test_tables_resolved_a_block_at_a_time_give_the_whole_tables_dataset(tmp_path, monkeypatch):
    import touchdown.execution.sweep.design
    import touchdown.execution.sweep.running

    spec = load_spec(write(tmp_path, GRID + '\n[[cases]]\ncase = "a"\nmu = 0.6\n'))
    whole = tmp_path / "whole"
    run_sweep(spec, whole, chunk_size=1, history=(4,), quiet=True)
    # blocks of 2 rows, then one 3-row chunk
    monkeypatch.setattr(touchdown.execution.sweep.design, "TABLE_ROWS", 2)
    for chunk_size in (1, 3):
        blocks = tmp_path / f"blocks_{chunk_size}"
        run_sweep(spec, blocks, chunk_size=chunk_size, history=(4,), quiet=True)
        expected = read_dataset(whole)
        pd.testing.assert_frame_equal(read_dataset(blocks), expected)
        history = td.read_history(blocks / "_history" / "case-000004.parquet")
        np.testing.assert_array_equal(
            history["wear_g"], td.read_history(whole / "_history" / "case-000004.parquet")["wear_g"]
        )
    # a bad row in a later block is named by its case id
    bad = "chunk_size = 1\n" + SMALL_FIXED + "[axes.prespin]\nvalues = [0.0, 0.5]\n"
    bad += "[axes.sink_rate]\nvalues = [1.0, 2.0, -1.0]\n"
    with pytest.raises(td.InputError, match=r"row 2: sink_rate = -1.0 is out of range"):
        load_spec(write(tmp_path, bad, "bad.toml"))


def test_the_command_line_s_scenario_options_join_the_sweep_s_fixed(tmp_path, capsys):
    """`touchdown sweep --water-depth 0.003 --set NAME=VALUE`: one value for every row, as if in
    the file's [fixed]; a name the rows set is refused in one line; the values are part of the
    run's definition, so a resume with others is refused."""
    spec = write(tmp_path, GRID.replace("values = [0.0, 0.5]", "values = [0.0]"))
    out = tmp_path / "wet"
    assert main(["sweep", str(spec), "--out", str(out), "--water-depth", "0.003", "--set",
                 "tyre.inertia=40", "--quiet"]) == 0  # fmt: skip
    frame = read_dataset(out)
    assert (frame["water_depth"] == 0.003).all() and (frame["tyre.inertia"] == 40.0).all()
    api = td.simulate([{"sink_rate": s, "prespin": 0.0} for s in (1.0, 2.0, 3.0)],
                      overrides={**SMALL, "water_depth": 0.003, "tyre.inertia": 40.0})  # fmt: skip
    np.testing.assert_allclose(frame["peak_temp_c"], api["peak_temp_c"], rtol=1e-6)
    capsys.readouterr()
    assert main(["sweep", str(spec), "--out", str(tmp_path / "x"), "--sink-rate", "2"]) == 2
    assert "sink_rate is set by the rows of" in capsys.readouterr().err
    assert main(["sweep", str(spec), "--out", str(tmp_path / "x"), "--mu", "0.5,0.6"]) == 2
    assert "one value in sweep mode" in capsys.readouterr().err
    assert main(["sweep", str(spec), "--out", str(out), "--water-depth", "0.004", "--set",
                 "tyre.inertia=40", "--resume", "--quiet"]) == 2  # fmt: skip
    assert "another sweep definition" in capsys.readouterr().err
    # the pre-spin solver's sweep refuses a pre-spin it would ignore, from the file or not
    no_axis = write(tmp_path, SMALL_FIXED + "[axes.sink_rate]\nvalues = [2.0]\n", "p.toml")
    assert main(["prespin", str(no_axis), "--out", str(tmp_path / "p"), "--set",
                 "prespin=0.5"]) == 2  # fmt: skip
    assert "remove prespin" in capsys.readouterr().err


def test_resume_refuses_a_changed_spec(tmp_path):
    out = tmp_path / "out"
    run_sweep(load_spec(write(tmp_path, GRID)), out, chunk_size=3, quiet=True)
    with pytest.raises(td.InputError, match="already holds parts"):
        run_sweep(load_spec(write(tmp_path, GRID)), out, chunk_size=3, quiet=True)
    changed = load_spec(write(tmp_path, GRID.replace("[0.0, 0.5]", "[0.0, 0.6]"), "b.toml"))
    with pytest.raises(td.InputError, match="another sweep definition"):
        run_sweep(changed, out, chunk_size=3, quiet=True, resume=True)
    # the setting that differs is named, with both values
    with pytest.raises(td.InputError, match=r"another --chunk-size \(3\) than this run's \(2\)"):
        run_sweep(load_spec(write(tmp_path, GRID)), out, chunk_size=2, quiet=True, resume=True)
    with pytest.raises(td.InputError, match=r"another --precision \(float32\) than this run's"):
        run_sweep(load_spec(write(tmp_path, GRID)), out, chunk_size=3, quiet=True, resume=True,
                  precision="float64")  # fmt: skip


def test_a_failed_write_is_one_line_naming_the_folder_the_parts_and_resume(tmp_path, monkeypatch,
                                                                           capsys):  # fmt: skip
    """A full disk (ENOSPC on the third part): the error names the file, the folder, the whole
    parts that stay and --resume; no partial file is left; resuming completes the dataset."""
    import errno

    from touchdown.core.errors import StoreError
    from touchdown.execution.store import Folder

    spec = load_spec(write(tmp_path, GRID12))
    out = tmp_path / "out"
    opened = Folder._open
    calls = []

    def full_disk(self, path):
        calls.append(path)
        if "part-00002" in path:
            raise OSError(errno.ENOSPC, "No space left on device")
        return opened(self, path)

    monkeypatch.setattr(Folder, "_open", full_disk)
    with pytest.raises(StoreError) as caught:
        run_sweep(spec, out, chunk_size=4, quiet=True)
    message = str(caught.value)
    assert "part-00002.parquet" in message and str(out) in message
    assert "No space left on device" in message and "2 whole part(s)" in message
    assert "--resume" in message and "\n" not in message
    assert sorted(p.name for p in out.iterdir()) == ["part-00000.parquet", "part-00001.parquet"]
    # the command line: that one line and exit status 1, no traceback
    from touchdown.interfaces.cli import main

    assert main(["sweep", str(tmp_path / "spec.toml"), "--out", str(tmp_path / "cli"),
                 "--chunk-size", "4", "--quiet"]) == 1  # fmt: skip
    err = capsys.readouterr().err.strip()
    assert err.startswith("touchdown: error: could not write part-00002.parquet"), err
    assert "\n" not in err
    monkeypatch.setattr(Folder, "_open", opened)
    manifest = run_sweep(spec, out, chunk_size=4, quiet=True, resume=True)
    assert manifest["rows_written"] == 12 and manifest["rows_run_now"] == 4


@pytest.mark.slow
def test_kill_and_resume_matches_an_uninterrupted_run(tmp_path):
    text = SMALL_FIXED + "\n[axes.sink_rate]\nrange = [0.5, 4.0, 16]\n"
    spec_path = write(tmp_path, text)
    command = [sys.executable, "-m", "touchdown", "sweep", str(spec_path), "--chunk-size", "2"]
    out = tmp_path / "killed"
    process = subprocess.Popen([*command, "--out", str(out), "--quiet"], start_new_session=True)
    deadline = time.time() + 120
    while time.time() < deadline and len(list(out.glob("part-*.parquet"))) < 2:
        time.sleep(0.05)
    os.killpg(process.pid, signal.SIGKILL)
    process.wait()
    written = len(list(out.glob("part-*.parquet")))
    assert 2 <= written < 8, written
    for part in out.glob("part-*.parquet"):
        pq.read_table(part)  # every visible part is whole
    subprocess.run([*command, "--out", str(out), "--resume", "--quiet"], check=True)
    full = tmp_path / "full"
    subprocess.run([*command, "--out", str(full), "--quiet"], check=True)
    pd.testing.assert_frame_equal(read_dataset(out), read_dataset(full))


def test_ctrl_c_is_one_line_that_counts_the_parts_and_says_resume(tmp_path, monkeypatch, capsys):
    import touchdown.execution.batch

    real, calls = touchdown.execution.batch.run_table, []

    def interrupted_at_the_third_chunk(*args, **kwargs):
        calls.append(1)
        if len(calls) == 3:
            raise KeyboardInterrupt
        return real(*args, **kwargs)

    monkeypatch.setattr(touchdown.execution.batch, "run_table", interrupted_at_the_third_chunk)
    args = ["sweep", str(write(tmp_path, GRID)), "--out", str(tmp_path / "out"), "--quiet"]
    assert main([*args, "--chunk-size", "2"]) == 130
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "Traceback" not in err
    assert "interrupted; 2 whole part(s)" in err and "--resume" in err
    assert main([*args, "--chunk-size", "2", "--resume"]) == 0
    manifest = json.loads(capsys.readouterr().out)
    assert manifest["rows_run_now"] == 2 and manifest["rows_written"] == 6


#: what each shipped file is run with (the rest: a sweep's simulation)
SHIPPED_JOBS = {"prespin_map": MinPrespin(), "turbine": TurbineJob.choose(target_prespin="min")}


@pytest.mark.slow
@pytest.mark.parametrize("name", sorted(p.stem for p in (ROOT / "sweeps").glob("*.toml")))
def test_every_shipped_sweep_runs_with_every_row_ok(name):
    """Each shipped file's hardest rows (the lightest, fastest landings: the slowest to settle;
    the hardest, hottest one), with the file's own settings at the coarse resolution, all ok."""
    spec = load_spec(ROOT / "sweeps" / f"{name}.toml")
    design = spec.design().drop(columns="case", errors="ignore")
    order = list(range(len(design)))
    if "sink_rate" in design:
        speed = design["speed"] if "speed" in design else 0.0
        order = list(design.assign(_s=-speed).sort_values(["sink_rate", "_s"]).index)
    rows = design.iloc[sorted({order[0], order[1], order[-1]})]
    options = td.RunOptions(overrides={**spec.fixed, "numerics.n_theta": 64, "numerics.n_z": 12})
    job = SHIPPED_JOBS.get(name, SimulateJob())
    frame = job(options.table(rows), options)
    assert frame["ok"].all(), frame[["status"]].assign(**rows.reset_index(drop=True))


@pytest.mark.slow
def test_prespin_sweep_writes_a_dataset_with_both_modes(tmp_path):
    spec = write(tmp_path, SMALL_FIXED + "[axes.sink_rate]\nvalues = [1.5, 3.0]\n", "map.toml")
    out = tmp_path / "out"
    argv = ["prespin", str(spec), "--out", str(out), "--t-crit", "150", "--quiet",
            "--preset", "b747-400-fe"]  # rim_only needs its tread-ring wheel  # fmt: skip
    assert main([*argv, "--modes", "whole,rim_only"]) == 0
    frame = read_dataset(out)
    assert len(frame) == 4 and sorted(frame["case_id"]) == [0, 0, 1, 1]
    assert set(frame["tyre.prespin_mode"]) == {"whole", "rim_only"}
    assert frame["ok"].all()
    manifest = json.loads((out / "_manifest.json").read_text())
    assert manifest["kind"].startswith("min_prespin") and '"t_crit": 150.0' in manifest["kind"]
    bad = write(tmp_path, "[axes.prespin]\nvalues = [0.0, 0.5]\n", "with_prespin.toml")
    assert main(["prespin", str(bad), "--out", str(tmp_path / "bad")]) == 2


@pytest.mark.parametrize(
    "environ, expected",
    [
        ({"SLURM_ARRAY_TASK_ID": "5", "SLURM_ARRAY_TASK_MIN": "4", "SLURM_ARRAY_TASK_MAX": "7",
          "SLURM_ARRAY_TASK_COUNT": "4", "SLURM_ARRAY_TASK_STEP": "1"}, (1, 4)),
        ({"SGE_TASK_ID": "3", "SGE_TASK_FIRST": "1", "SGE_TASK_LAST": "8",
          "SGE_TASK_STEPSIZE": "1"}, (2, 8)),
        ({"SLURM_ARRAY_TASK_ID": "2", "SLURM_ARRAY_TASK_MIN": "0", "SLURM_ARRAY_TASK_MAX": "6",
          "SLURM_ARRAY_TASK_COUNT": "4", "SLURM_ARRAY_TASK_STEP": "2"}, "with step 2"),
        ({"SLURM_ARRAY_TASK_ID": "2", "SLURM_ARRAY_TASK_MIN": "0", "SLURM_ARRAY_TASK_MAX": "9",
          "SLURM_ARRAY_TASK_COUNT": "3"}, "list array"),
        ({"SGE_TASK_ID": "undefined"}, "no job array found"),
        ({}, "no job array found: set by SLURM"),
    ],
)  # fmt: skip
def test_shard_auto_reads_the_job_arrays_index_and_size(environ, expected):
    from touchdown.execution.sweep import shard_from_environment

    if isinstance(expected, tuple):
        assert shard_from_environment(environ) == expected
    else:
        with pytest.raises(td.InputError, match=expected):
            shard_from_environment(environ)


def test_a_damaged_part_is_named_and_resume_runs_its_rows_again(tmp_path, capsys):
    """A part truncated to 100 bytes (a disk that filled) and one cut to half its rows: a read
    names the file in one line; --resume sets them aside, says so, and gives the whole run."""
    spec = load_spec(write(tmp_path, GRID12))
    out, full = tmp_path / "out", tmp_path / "full"
    run_sweep(spec, full, chunk_size=4, quiet=True)
    run_sweep(spec, out, chunk_size=4, quiet=True)
    first = out / "part-00000.parquet"
    first.write_bytes(first.read_bytes()[:100])
    second = out / "part-00001.parquet"
    table = pq.read_table(second)
    pq.write_table(table.slice(0, 2).replace_schema_metadata(table.schema.metadata), second)
    with pytest.raises(td.InputError, match=r"part-00000.parquet is truncated or corrupt"):
        read_dataset(out)
    spec_path = tmp_path / "spec.toml"
    code = main(["sweep", str(spec_path), "--out", str(out), "--resume", "--chunk-size", "4",
                 "--quiet"])  # fmt: skip
    assert code == 0  # --quiet silences the notes; the Python call warns
    pd.testing.assert_frame_equal(read_dataset(out), read_dataset(full))
    assert {p.name for p in out.glob(".*.damaged")} == {".part-00000.parquet.damaged",
                                                        ".part-00001.parquet.damaged"}  # fmt: skip
    third = out / "part-00002.parquet"
    third.write_bytes(b"not parquet")
    with pytest.warns(errors.DamagedPartWarning, match="part-00002.parquet .* its rows run"):
        run_sweep(spec, out, chunk_size=4, quiet=True, resume=True)


def test_merge_checks_every_shards_parts_and_writes_the_whole_manifest(tmp_path, capsys):
    spec = load_spec(write(tmp_path, GRID12))
    out = tmp_path / "sharded"
    run_sweep(spec, out, chunk_size=4, shard=(0, 2), quiet=True)
    assert main(["merge", str(out)]) == 2
    err = capsys.readouterr().err
    assert "1 of 3 chunks are missing" in err and "part-00001" in err and len(err.splitlines()) == 1
    run_sweep(spec, out, chunk_size=4, shard=(1, 2), quiet=True, resume=True)
    assert main(["merge", str(out)]) == 0
    manifest = json.loads(capsys.readouterr().out)
    assert manifest["rows"] == manifest["rows_written"] == manifest["rows_ok"] == 12
    assert manifest["chunks"] == 3 and manifest["shard"] == "merged"
    assert json.loads((out / "_manifest.json").read_text()) == manifest


def test_a_chunks_rows_are_decoded_from_the_spec_without_the_whole_design(tmp_path, monkeypatch):
    """design_rows(a, b) is design()[a:b] for every kind of block; a design longer than the
    full check has each block checked alone and runs the same dataset."""
    import touchdown.execution.sweep.design
    import touchdown.execution.sweep.running

    text = GRID + '[sample]\nmethod = "sobol"\ncount = 4\nseed = 3\n'
    text += "[sample.bounds]\nmu = [0.5, 0.7]\n"
    text += '[[cases]]\ncase = "a"\nt_runway = 10.0\n[[cases]]\ncase = "b"\nt_runway = 30.0\n'
    spec = load_spec(write(tmp_path, text))
    whole = spec.design()
    assert spec.rows == len(whole) == 6 * 4 * 2 and spec.columns == list(whole.columns)
    for start, stop in ((0, 48), (5, 17), (47, 48)):
        pd.testing.assert_frame_equal(spec.design_rows(start, stop),
                                      whole.iloc[start:stop].reset_index(drop=True))  # fmt: skip
    run_sweep(spec, tmp_path / "checked", chunk_size=16, quiet=True)
    monkeypatch.setattr(touchdown.execution.sweep.design, "FULL_CHECK_ROWS", 10)
    run_sweep(load_spec(write(tmp_path, text, "long.toml")), tmp_path / "long", chunk_size=16,
              quiet=True)  # fmt: skip
    pd.testing.assert_frame_equal(read_dataset(tmp_path / "checked"),
                                  read_dataset(tmp_path / "long"))  # fmt: skip
    bad = text.replace("values = [0.0, 0.5]", "values = [0.0, -0.5]")
    with pytest.raises(td.InputError, match=r"long-bad.toml: the block of prespin: row 1: "
                                         r"prespin = -0.5"):  # fmt: skip
        load_spec(write(tmp_path, bad, "long-bad.toml"))  # a block's value, checked alone
    with pytest.raises(td.InputError, match=r"sample.count = 20000000: a Latin hypercube is held"):
        load_spec(write(tmp_path, '[sample]\nmethod = "lhs"\ncount = 20000000\n[sample.bounds]\n'
                        "mu = [0.5, 0.7]\n", "huge.toml"))  # fmt: skip
    monkeypatch.setattr(touchdown.execution.sweep.running, "CSV_MAX_ROWS", 20)
    with pytest.raises(td.InputError, match="--csv: the run has 48 rows"):
        run_sweep(spec, tmp_path / "csv", chunk_size=16, quiet=True, csv=True)


DRAWS = """
[random]
count = COUNT
seed = 11
[random.sink_rate]
dist = "lognormal"
median = 0.6
sigma = 0.5
[random.speed]
dist = "truncnormal"
mean = 75.6
std = 3.0
low = 65.0
high = 86.0
"""


def test_monte_carlo_draws_are_counter_based_and_follow_their_distributions(tmp_path):
    """Draw i depends on (seed, name, i) alone: any row range is the whole design's, the
    first rows do not depend on the count nor on the other columns, a draw 10^10 rows in is
    computed alone; 20 000 draws pass a Kolmogorov-Smirnov test against their distribution."""
    from scipy import stats

    axis = "[axes.prespin]\nvalues = [0.0, 0.5, 1.0]\n"
    spec = load_spec(write(tmp_path, DRAWS.replace("COUNT", "20000") + axis))
    whole = spec.design()
    for start, stop in ((0, 7), (5, 1000), (59_990, 60_000)):
        pd.testing.assert_frame_equal(spec.design_rows(start, stop),
                                      whole.iloc[start:stop].reset_index(drop=True))  # fmt: skip
    draws = whole.iloc[:20000]  # the first pre-spin (axes are the outer blocks)
    # a fixed seed: each p-value is one fixed number; the bound fails on a wrong distribution
    lognormal = stats.lognorm(s=0.5, scale=0.6).cdf
    truncated = stats.truncnorm((65 - 75.6) / 3, (86 - 75.6) / 3, loc=75.6, scale=3).cdf
    assert stats.kstest(draws["sink_rate"], lognormal).pvalue > 0.01
    assert stats.kstest(draws["speed"], truncated).pvalue > 0.01
    wrong = stats.lognorm(s=0.55, scale=0.6).cdf  # sigma 10 % off: the test has the power
    assert stats.kstest(draws["sink_rate"], wrong).pvalue < 1e-4
    short = load_spec(write(tmp_path, DRAWS.replace("COUNT", "10"), "short.toml")).design()
    pd.testing.assert_frame_equal(short, draws[short.columns].head(10).reset_index(drop=True))
    alone = DRAWS.replace("COUNT", "10").split("[random.speed]")[0]
    one = load_spec(write(tmp_path, alone, "one.toml")).design()
    np.testing.assert_array_equal(one["sink_rate"], short["sink_rate"])
    huge = load_spec(write(tmp_path, DRAWS.replace("COUNT", "100000000000"), "huge.toml"))
    far = huge.design_rows(10**10, 10**10 + 64)
    assert far["speed"].between(65, 86).all() and (far["sink_rate"] > 0).all()
    assert far["speed"].nunique() == 64


def test_a_sobol_sample_is_scipys_sequence_skipped_ahead(tmp_path):
    from scipy.stats import qmc

    text = '[sample]\ncount = 1024\nseed = 3\n[sample.bounds]\nmu = [0.5, 0.7]\n'
    spec = load_spec(write(tmp_path, text + 't_runway = [0.0, 50.0]\n'))
    reference = qmc.scale(qmc.Sobol(2, scramble=True, seed=3).random(1024), [0.5, 0], [0.7, 50])
    np.testing.assert_array_equal(spec.design()[["mu", "t_runway"]].to_numpy(), reference)
    np.testing.assert_array_equal(spec.design_rows(700, 705).to_numpy(), reference[700:705])


@pytest.mark.slow
def test_a_long_designs_refused_combinations_are_rows_not_a_stop(tmp_path, monkeypatch):
    """C1 = 0.6 and C3 = 0.9 are each allowed (with the other's default) but not together: a
    design short enough to check whole is refused before any work; a long one (past the full
    check) writes those rows with status refused, the rest as they run alone."""
    import touchdown.execution.sweep.design
    import touchdown.execution.sweep.running

    text = SMALL_FIXED + """"friction.model" = "burckhardt"
[axes.sink_rate]
values = [1.0, 2.0, 3.0]
[axes."friction.c1"]
values = [1.1973, 0.6]
[axes."friction.c3"]
values = [0.5373, 0.9]
"""
    path = write(tmp_path, text)
    with pytest.raises(td.InputError, match=r"row 3: friction.c3 = 0.9 makes the Burckhardt"):
        load_spec(path)
    monkeypatch.setattr(touchdown.execution.sweep.design, "FULL_CHECK_ROWS", 10)
    spec = load_spec(path)
    with pytest.warns(errors.RefusedRowsWarning, match="rows of case ids .* refused"):
        manifest = run_sweep(spec, tmp_path / "out", chunk_size=4, quiet=True, history=(3, 4))
    frame = read_dataset(tmp_path / "out")
    refused = (frame["friction.c1"] == 0.6) & (frame["friction.c3"] == 0.9)
    assert list(frame.loc[refused, "case_id"]) == [3, 7, 11]
    assert (frame.loc[refused, "status"] == "refused").all() and not frame.loc[refused, "ok"].any()
    assert frame.loc[refused, "peak_temp_c"].isna().all()
    assert frame.loc[~refused, "ok"].all()
    assert manifest["rows_written"] == 12 and manifest["rows_ok"] == 9
    assert manifest["histories"]["3"].startswith("not run: refused: row 3")
    alone = td.simulate(spec.design()[~refused.to_numpy()], overrides=spec.fixed)
    np.testing.assert_allclose(frame.loc[~refused, "peak_temp_c"], alone["peak_temp_c"],
                               rtol=1e-6)  # fmt: skip


def test_a_run_of_several_chunks_says_its_size_after_its_second(tmp_path, capsys):
    spec = load_spec(write(tmp_path, GRID12))
    run_sweep(spec, tmp_path / "out", chunk_size=4)
    err = capsys.readouterr().err
    assert "touchdown: 12 rows in 3 parts to write, about" in err and "rows/s about" in err
    assert re.search(r"about \d[\d.]* (bytes|kB|MB|GB) on disk", err), err  # a person's units
    assert re.search(r"rows/s about \d[\d.e+]* (s|min|h)$", err.strip()), err
    run_sweep(spec, tmp_path / "quiet", chunk_size=4, quiet=True)
    assert "parts to write" not in capsys.readouterr().err
