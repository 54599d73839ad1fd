"""Datasets on object storage: a sweep written to an S3 emulator (moto's server on the loopback
address) is the local run's dataset; resume, damaged parts and merge work there as on a disk."""

import json

import pandas as pd
import pytest
from test_sweep import GRID12, write

import touchdown as td
from touchdown.core import errors
from touchdown.execution.store import Folder
from touchdown.execution.sweep import load_spec, merge_dataset, read_dataset, run_sweep
from touchdown.interfaces.cli import main


def objects(uri):
    folder = Folder(uri)
    return folder.names("*")


@pytest.mark.slow  # over 10 s: the fast tier keeps a shorter test of the same module
def test_a_sweep_on_object_storage_is_the_local_dataset(tmp_path, s3, capsys):
    spec_path = write(tmp_path, GRID12)
    spec = load_spec(spec_path)
    local = tmp_path / "local"
    run_sweep(spec, local, chunk_size=4, quiet=True)
    uri = s3("plain")
    assert main(["sweep", str(spec_path), "--out", uri, "--chunk-size", "4", "--quiet",
                 "--no-cache", "--history", "5"]) == 0  # fmt: skip
    manifest = json.loads(capsys.readouterr().out)
    assert manifest["rows_written"] == manifest["rows_ok"] == 12
    pd.testing.assert_frame_equal(read_dataset(uri), read_dataset(local))
    # objects are written straight to their names: no hidden temporary left behind
    assert objects(uri) == ["_manifest.json", "part-00000.parquet", "part-00001.parquet",
                            "part-00002.parquet"]  # fmt: skip
    assert Folder(uri).sub("_history").names("*") == ["case-000005.parquet"]
    assert "testing:testing" not in repr(Folder(uri))  # credentials stay out of messages
    assert json.loads(Folder(uri).fs.open_input_stream(Folder(uri).path("_manifest.json"))
                      .read()) == manifest  # fmt: skip


def test_resume_and_merge_on_object_storage(tmp_path, s3):
    """Shard 0 of 2, a truncated part: resume sets it aside and reruns it, merge counts all."""
    spec = load_spec(write(tmp_path, GRID12))
    local = tmp_path / "local"
    run_sweep(spec, local, chunk_size=4, quiet=True)
    uri = s3("sharded")
    run_sweep(spec, uri, chunk_size=4, quiet=True, shard=(0, 2))
    with pytest.raises(td.InputError, match="1 of 3 chunks are missing.*part-00001"):
        merge_dataset(uri)
    folder = Folder(uri)
    with folder.fs.open_input_stream(folder.path("part-00000.parquet")) as stream:
        head = stream.read(100)
    folder.write_text("part-00000.parquet", head.decode("latin-1"))  # a copy cut short
    with pytest.raises(td.InputError, match="part-00000.parquet is truncated or corrupt"):
        read_dataset(uri)
    with pytest.raises(td.InputError, match="already holds parts"):
        run_sweep(spec, uri, chunk_size=4, quiet=True, shard=(1, 2))
    with pytest.warns(errors.DamagedPartWarning, match="part-00000.parquet"):
        run_sweep(spec, uri, chunk_size=4, quiet=True, shard=(0, 2), resume=True)
    run_sweep(spec, uri, chunk_size=4, quiet=True, shard=(1, 2), resume=True)
    manifest = merge_dataset(uri)
    assert manifest["rows"] == manifest["rows_written"] == manifest["rows_ok"] == 12
    assert ".part-00000.parquet.damaged" in objects(uri)
    pd.testing.assert_frame_equal(read_dataset(uri), read_dataset(local))


def test_an_unknown_scheme_is_one_line():
    with pytest.raises(td.InputError, match=r"--out 'nosuch://x/y': not a folder pyarrow"):
        Folder("nosuch://x/y")
