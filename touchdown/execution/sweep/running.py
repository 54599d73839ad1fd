"""Running a design into a dataset: chunks of ``chunk_size`` rows, each run by a job and written
as ``DIR/part-NNNNN.parquet`` whole or not at all (DIR a path or a URI:
:mod:`touchdown.execution.store`), with provenance in the file metadata; shards, engines and
``--resume``.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
import sys
import time
import warnings
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import jax
import numpy as np
import pandas as pd
import pyarrow as pa

from touchdown._version import __version__
from touchdown.core.errors import DamagedPartWarning, InputError, RefusedRowsWarning, StoreError
from touchdown.core.status import Status
from touchdown.execution._progress import human_bytes, human_seconds, progress_bar
from touchdown.execution.batch import (
    axle_positions,
)
from touchdown.execution.engine import Chunk, check_engine, ray_chunks
from touchdown.execution.jobs import SimulateJob, job_settings
from touchdown.execution.options import RunOptions, run_options
from touchdown.execution.runtime import device_kind, use_precision
from touchdown.execution.store import Folder
from touchdown.execution.sweep.datasets import (
    CSV_NAME,
    HISTORY_DIR,
    MANIFEST,
    PARTS,
    _counts,
    _inspect,
    _write_histories,
    merge_dataset,
    read_dataset,
    read_history,
)
from touchdown.execution.sweep.design import (
    LABELS,
    SweepSpec,
    _DesignTables,
    _params_text,
    load_spec,
)
from touchdown.inputs.aircraft import file_text as aircraft_file_text

#: the longest run `--csv` writes whole (a CSV of more is a file no spreadsheet opens)
CSV_MAX_ROWS = 1_000_000


#: job-array schedulers whose array index and size ``--shard auto`` reads: (name, index,
#: first index, last index or None, count or None, step)
SCHEDULERS = (
    ("SLURM", "SLURM_ARRAY_TASK_ID", "SLURM_ARRAY_TASK_MIN", "SLURM_ARRAY_TASK_MAX",
     "SLURM_ARRAY_TASK_COUNT", "SLURM_ARRAY_TASK_STEP"),
    ("Grid Engine", "SGE_TASK_ID", "SGE_TASK_FIRST", "SGE_TASK_LAST", None, "SGE_TASK_STEPSIZE"),
)  # fmt: skip


def shard_from_environment(environ: Mapping[str, str] | None = None) -> tuple[int, int]:
    """``--shard auto``: (I, N) from the job array the process runs in (SLURM or Grid Engine),
    the array's first task being shard 0. Stepped and list arrays are refused: their tasks do
    not number the shards 0..N-1."""
    environ = os.environ if environ is None else environ
    for name, index, first, last, count, step in SCHEDULERS:
        value = environ.get(index)
        if value is None or value == "undefined":  # Grid Engine's outside an array job
            continue
        try:
            task, low = int(value), int(environ[first])
            high = int(environ[last]) if last in environ else None
            size = int(environ[count]) if count and count in environ else None
            stride = int(environ.get(step, "1"))
        except (KeyError, ValueError):
            raise InputError(f"--shard auto: {name}'s array variables ({index}, {first}, "
                             f"{last}) are incomplete or not integers") from None  # fmt: skip
        if stride != 1:
            raise InputError(f"--shard auto: a {name} array with step {stride} is not allowed: "
                             "its tasks must be consecutive (e.g. --array=0-7)")  # fmt: skip
        size = size if size is not None else high - low + 1
        if high is not None and high - low + 1 != size:
            raise InputError(f"--shard auto: a {name} list array ({size} tasks over "
                             f"{low}-{high}) is not allowed: give a range (e.g. --array=0-7)")
        return task - low, size
    names = ", ".join(f"{n} ({i})" for n, i, *_ in SCHEDULERS)
    raise InputError(f"--shard auto: no job array found: set by {names}; give --shard I/N")


def parse_shard(text: str | None) -> tuple[int, int]:
    """``"I/N"`` -> (I, N) with 0 <= I < N; ``"auto"`` -> :func:`shard_from_environment`;
    None -> (0, 1)."""
    if text is None:
        return 0, 1
    if text == "auto":
        return shard_from_environment()
    try:
        index, count = (int(x) for x in text.split("/"))
    except ValueError:
        raise InputError(f"--shard = {text!r}: must be I/N with integers 0 <= I < N") from None
    if not 0 <= index < count:
        raise InputError(f"--shard = {text!r}: must be I/N with integers 0 <= I < N")
    return index, count


def sweep_options(spec: SweepSpec, options: RunOptions | None = None, **run: Any) -> RunOptions:
    """The run options of a sweep: the caller's, with the spec's precision and chunk size where
    the caller left them None, and the spec's ``[fixed]`` values as the overrides (a sweep
    sets every row's values in its file)."""
    options = run_options(options, **run)
    if options.overrides:
        raise InputError("a sweep's fixed values belong in its [fixed] block, not in overrides")
    return options.replace(
        precision=options.precision or spec.precision,
        chunk_size=options.chunk_size or spec.chunk_size,
        overrides=spec.fixed,
    )


@dataclass(frozen=True)
class SweepRun:
    """How :func:`run_sweep` runs a sweep and what it writes beside the parts, checked when
    made (see its arguments)."""

    resume: bool = False
    shard: tuple[int, int] = (0, 1)
    csv: bool = False
    quiet: bool = False
    history: tuple[int, ...] = ()
    engine: str = "local"
    address: str | None = None

    def __post_init__(self):
        check_engine(self.engine, self.address)


#: :func:`run_sweep`'s setting keywords: :class:`SweepRun`'s fields
SWEEP_SETTINGS = {f: f for f in ("resume", "shard", "csv", "quiet", "history", "engine",
                                 "address")}  # fmt: skip


def run_sweep(
    spec: SweepSpec,
    out: str | Path,
    *,
    job: Callable[[pd.DataFrame, RunOptions], pd.DataFrame] | None = None,
    options: RunOptions | None = None,
    **settings: Any,
) -> dict[str, Any]:
    """Run a sweep into ``out``; returns the manifest (also written as ``_manifest.json``).

    Args:
        spec: the parsed sweep file (:func:`load_spec`).
        out: the dataset folder.
        job: what each chunk runs: ``job(table, options) -> DataFrame`` with a ``kind`` naming it
            in the run hash and metadata (default :class:`touchdown.execution.jobs.SimulateJob`;
            the minimum pre-spin's :class:`touchdown.studies.prespin.MinPrespin`, the approach's
            :class:`touchdown.studies.approach.TurbineJob`). It may return several rows per case
            (one per pre-spin mode), in blocks of the chunk's rows.
        resume: run only the chunks whose part is missing (refused if ``out`` holds parts of
            another run).
        shard: (I, N): run the chunks k with k % N == I only.
        csv: also write ``out/_all.csv``.
        quiet: no progress bar (there is none when stderr is not a terminal).
        history: case ids whose time histories also go to ``out/_history/case-NNNNNN.parquet``
            (see :func:`read_history`).
        engine, address: ``local`` (this process) or ``ray`` (Ray tasks; ``address`` joins a
            cluster).
        options: a :class:`~touchdown.RunOptions` (or its fields as keywords); its precision
            and chunk size default to the spec's, and the spec's ``[fixed]`` are its overrides.

    ``resume`` ... ``address`` are :class:`SweepRun`'s fields (where their defaults live); the
    other keywords are the run's options.

    Each chunk is split over ``options.devices`` local devices; the split moves numbers by
    rounding alone, so it is not part of the run hash that ``resume`` checks. Rows past a
    stability limit are written with status ``unstable`` without running; rows that fail carry
    their status; the sweep always continues.
    """
    job = SimulateJob() if job is None else job
    how, run = job_settings(SweepRun, settings, SWEEP_SETTINGS)
    resume, shard, csv, quiet, history = how.resume, how.shard, how.csv, how.quiet, how.history
    options = sweep_options(spec, options, **run)
    chunk_size, precision = options.rows_per_chunk, options.precision
    dtype = options.dtype
    device = device_kind(options.devices)  # checks `devices` before any work
    n_rows = spec.rows
    tables = _DesignTables(spec, chunk_size, preset=options.preset, params=options.params,
                           overrides=spec.fixed, aircraft=options.aircraft)  # fmt: skip
    try:  # every row against the run's own aircraft, preset and overrides, before any work
        tables.check()
    except InputError as err:
        raise InputError(f"{spec.source}: {err}") from None
    _check_outputs(csv, history, n_rows)
    run_hash = _run_hash(spec, options, job)
    folder = Folder(out)
    folder.make()
    n_chunks = math.ceil(n_rows / chunk_size)
    mine = [k for k in range(n_chunks) if k % shard[1] == shard[0]]
    meta = _part_meta(spec, options, job, run_hash, tables, device)
    existing = _existing_parts(folder, resume, meta)
    todo = [k for k in mine if f"part-{k:05d}.parquet" not in existing]
    started = time.perf_counter()
    chunks = [Chunk(k, slice(k * chunk_size, min((k + 1) * chunk_size, n_rows)),
                    f"part-{k:05d}.parquet") for k in mine]  # fmt: skip
    total_rows = sum(c.rows.stop - c.rows.start for c in chunks)
    chunks = [c for c in chunks if c.index in todo]
    done_rows = total_rows - sum(c.rows.stop - c.rows.start for c in chunks)
    # several parts share one kernel: the short last one is padded (docs/sweeps.md, Start-up)
    state = _PartState(tables, job, options.replace(full_chunks=n_chunks > 1), meta, folder)
    with progress_bar(total_rows, "rows", quiet, initial=done_rows) as bar:
        to_run = None if quiet else total_rows - done_rows
        ran = _run_chunks(state, chunks, how.engine, how.address, bar, to_run)
    histories = _write_histories(folder.sub(HISTORY_DIR), tables, history, dtype, meta)
    wall = time.perf_counter() - started
    manifest = _manifest(spec, folder, run_hash, job, chunk_size, shard, ran, wall)
    manifest.update(precision=precision, device=device, histories=histories)
    folder.write_text(MANIFEST, json.dumps(manifest, indent=2) + "\n")
    if csv:
        folder.write_text(CSV_NAME, read_dataset(folder).to_csv(index=False))
    return manifest


def _run_chunks(state: _PartState, chunks: list[Chunk], engine: str, address: str | None, bar,
                to_run: int | None) -> int:  # fmt: skip
    """Compute and write each chunk's part (``engine``: here, or as Ray tasks); the rows run.
    ``to_run``: the rows left, to announce the run's size after the second chunk (None: quiet)."""
    ran = 0

    def done(chunk: Chunk, rows: int) -> None:
        nonlocal ran
        ran += rows
        bar.update(rows)

    try:
        if engine == "ray":  # Ray tasks, each computing and writing its chunk's part
            ray_chunks(_worker_part, state, chunks, address, done)
        for chunk in chunks if engine == "local" else ():
            chunk_started = time.perf_counter()
            done(chunk, _make_part(state, chunk))
            if chunk is chunks[min(1, len(chunks) - 1)] and len(chunks) > 2 and to_run is not None:
                # the second chunk's rate: the first one's time is mostly compiling
                _announce(to_run, len(chunks), state.folder.size(chunk.part), chunk.rows,
                          time.perf_counter() - chunk_started)  # fmt: skip
    except StoreError as err:  # one line: what failed, what stays, how to go on
        folder = state.folder
        raise StoreError(f"{err}; the {len(folder.names(PARTS))} whole part(s) written stay in "
                         f"{folder!r}: make room and run the same sweep again with --resume "
                         "(resume=True) to run only the rest") from None  # fmt: skip
    return ran


def _check_outputs(csv: bool, history: tuple[int, ...], n_rows: int) -> None:
    """``--csv`` for a run small enough, ``--history``'s case ids each an integer case of it."""
    if csv and n_rows > CSV_MAX_ROWS:
        raise InputError(f"--csv: the run has {n_rows} rows: a CSV is written up to "
                         f"{CSV_MAX_ROWS} (read the parquet dataset instead: "
                         "pandas.read_parquet(DIR))")  # fmt: skip
    for case in history:
        if isinstance(case, bool) or not isinstance(case, (int, np.integer)):
            raise InputError(f"--history: case id {case!r} is not an integer")
        if not 0 <= case < n_rows:
            raise InputError(
                f"--history: case id {case} is not in the sweep: must be in [0, {n_rows - 1}]"
            )


def _run_hash(spec: SweepSpec, options: RunOptions, job) -> str:
    """The hash of what decides a run's numbers, which ``--resume`` checks its parts against:
    the sweep, precision, chunk size, preset, parameter file, job and each aircraft file's text
    (an edited user file cannot be resumed into the old run)."""
    planes = {options.aircraft, spec.fixed.get("aircraft", options.aircraft)}
    for block in spec.blocks:
        if "aircraft" in block.columns:
            planes |= set(pd.unique(block["aircraft"].dropna()))
    hardware = {key: aircraft_file_text(key) for key in sorted(planes)}
    settings = [spec.hash, options.precision, options.rows_per_chunk, options.preset,
                _params_text(options.params), job.kind, hardware]  # fmt: skip
    return hashlib.sha256(json.dumps(settings, sort_keys=True).encode()).hexdigest()


def _existing_parts(folder: Folder, resume: bool, this_run: dict[str, str]) -> dict[str, dict]:
    """The parts ``folder`` holds (name -> metadata); with ``resume`` a damaged one is set
    aside (its rows run again). Refused: parts without ``resume``, or parts of another run (the
    message names the setting that differs from this run's part metadata ``this_run``)."""
    existing = {}
    for name in folder.names(PARTS):
        problem, meta = _inspect(folder, name)
        if problem is not None and resume:  # set aside, its rows run again
            warnings.warn(f"{name} in {folder!r} {problem}: moved to .{name}.damaged and its "
                          "rows run again", DamagedPartWarning, stacklevel=3)  # fmt: skip
            folder.move(name, f".{name}.damaged")
            continue
        existing[name] = meta
    if existing and not resume:
        raise InputError(
            f"--out {folder!r} already holds parts: pass --resume to continue that run, or "
            "choose an empty directory"
        )
    run_hash = this_run["touchdown.run_hash"].encode()
    stale = sorted(name for name, m in existing.items() if m.get(b"touchdown.run_hash") != run_hash)
    if stale:
        raise InputError(
            f"--resume: {stale[0]} in {folder!r} was written with another "
            f"{_what_differs(existing[stale[0]], this_run)}: resume with the settings of that "
            "run, or choose another directory"
        )
    return existing


#: what a part's metadata records of the settings a resumed run must share, and their names
_SETTINGS_NAMED = {
    "touchdown.spec_hash": "sweep definition (the file's text, with any command-line [fixed])",
    "touchdown.precision": "--precision",
    "touchdown.chunk_size": "--chunk-size",
    "touchdown.preset": "--preset",
    "touchdown.aircraft": "--aircraft",
    "touchdown.kind": "job or solver setting (--t-crit, --modes, ...)",
}


def _what_differs(old: dict, new: dict[str, str]) -> str:
    """The first setting in which a part's metadata ``old`` differs from this run's ``new``,
    named with both values."""
    for key, what in _SETTINGS_NAMED.items():
        was, now = old.get(key.encode(), b"").decode(), new[key]
        if was != now:
            shown = ("", "") if key == "touchdown.spec_hash" else (f" ({was})", f" ({now})")
            return f"{what}{shown[0]} than this run's{shown[1]}"
    try:
        was = json.loads(old.get(b"touchdown.params", b"{}"))
    except ValueError:
        was = {}
    now = json.loads(new["touchdown.params"])
    changed = [k for k in now if k in was and was[k] != now[k]]
    if changed:  # a parameter file or an --set the sweep does not hold (a resolution, ...)
        k = changed[0]
        return f"{k} ({was[k]}) than this run's ({now[k]})"
    return "parameter file or aircraft file than this run's (their text changed)"


def _part_meta(spec: SweepSpec, options: RunOptions, job, run_hash: str, tables, device: str):
    """The metadata every part of the run carries."""
    base = {k: _json_safe(v) for k, v in tables.rows(slice(0, 1)).iloc[0].items()}
    return {
        "touchdown.version": __version__,
        "touchdown.spec_name": spec.name,
        "touchdown.spec_description": spec.description,
        "touchdown.spec_text": spec.text,
        "touchdown.spec_hash": spec.hash,
        "touchdown.run_hash": run_hash,
        "touchdown.kind": job.kind,
        "touchdown.params": json.dumps(base),
        "touchdown.preset": options.preset,
        "touchdown.aircraft": options.aircraft,
        "touchdown.precision": options.precision,
        "touchdown.chunk_size": str(options.rows_per_chunk),
        "touchdown.jax_version": jax.__version__,
        "touchdown.device": device,
    }


def _manifest(spec: SweepSpec, folder: Folder, run_hash: str, job, chunk_size: int,
              shard: tuple[int, int], ran: int, wall: float) -> dict:  # fmt: skip
    """The run's manifest, counting the rows the folder's parts hold."""
    written, ok = _counts(folder)
    n_chunks = math.ceil(spec.rows / chunk_size)
    return {
        "name": spec.name,
        "description": spec.description,
        "spec_hash": spec.hash,
        "run_hash": run_hash,
        "kind": job.kind,
        "rows": int(spec.rows),
        "rows_written": written,
        "rows_ok": ok,
        "rows_failed": written - ok,
        "chunks": n_chunks,
        "chunk_size": chunk_size,
        "shard": f"{shard[0]}/{shard[1]}",
        "rows_run_now": int(ran),
        "wall_s": round(wall, 3),
        "rows_per_s": round(ran / wall, 1) if wall > 0 and ran else None,
    }


@dataclass(frozen=True)
class _PartState:
    """What every chunk of a run shares (a Ray task gets it once, from the object store)."""

    tables: _DesignTables
    job: Callable[[pd.DataFrame, RunOptions], pd.DataFrame]
    options: RunOptions
    meta: dict[str, str]
    folder: Folder


def _make_part(state: _PartState, chunk: Chunk) -> int:
    """Compute one chunk's rows and write its part; returns its case count. A part already
    whole and of this run (a Ray task retried after its worker wrote it) is kept."""
    folder = state.folder
    if folder.exists(chunk.part):
        problem, meta = _inspect(folder, chunk.part)
        if problem is None and meta.get(b"touchdown.run_hash") == \
                state.meta["touchdown.run_hash"].encode():  # fmt: skip
            return chunk.rows.stop - chunk.rows.start
    rows = chunk.rows
    table = state.tables.rows(rows)
    frame = state.job(table, state.options)
    # the chunk position of each row: a job's rows come in blocks (e.g. one per pre-spin mode)
    # of a bogie's axle rows (batch.axle_positions)
    each = axle_positions(table)
    positions = np.tile(each, len(frame) // each.size)
    if table.attrs["refused"]:
        _mark_refused(frame, table.attrs["refused"], state.tables.spec.design_rows(
            rows.start, rows.stop), rows, positions)  # fmt: skip
    part_meta = {**state.meta, "touchdown.case_id_range": f"{rows.start},{rows.stop}",
                 "touchdown.rows": str(len(frame))}  # fmt: skip
    _write_part(folder, chunk.part, frame, state.tables.labels(rows), rows.start + positions,
                positions, part_meta)  # fmt: skip
    return rows.stop - rows.start


def _worker_part(state: _PartState, chunk: Chunk) -> int:
    """:func:`_make_part` in a Ray worker: first the driver's precision (a worker process starts
    as JAX does, in 32-bit mode)."""
    use_precision(state.options.precision)
    return _make_part(state, chunk)


def _mark_refused(frame: pd.DataFrame, refused: dict[int, str], design: pd.DataFrame,
                  rows: slice, positions: np.ndarray) -> None:  # fmt: skip
    """Give a chunk's refused rows (chunk position -> message; ``positions``: each frame row's)
    their own inputs, status ``refused``, ok false and no results (NaN numbers, false flags, 0
    counts), in place."""
    bad = np.isin(positions, sorted(refused))
    at = frame.index[bad]
    for name in frame.columns:
        column = frame[name]
        if name in design.columns:
            frame.loc[at, name] = design[name].to_numpy()[positions[bad]]
        elif pd.api.types.is_bool_dtype(column):
            frame.loc[at, name] = False
        elif pd.api.types.is_float_dtype(column):
            frame.loc[at, name] = np.nan
        elif pd.api.types.is_integer_dtype(column) and name != "axle":
            frame.loc[at, name] = 0
    frame.loc[at, "status"] = Status.REFUSED.label
    warnings.warn(f"{len(refused)} rows of case ids {rows.start}-{rows.stop - 1} are refused and "
                  f"not run (status refused); the first: {refused[min(refused)]}",
                  RefusedRowsWarning, stacklevel=3)  # fmt: skip


def _announce(rows: int, parts: int, part_bytes: int, done: slice, seconds: float) -> None:
    """The size of a run, once its second chunk is written: rows, parts, disk and time."""
    per_row = part_bytes / (done.stop - done.start)
    rate = (done.stop - done.start) / max(seconds, 1e-9)
    print(f"touchdown: {rows} rows in {parts} parts to write, about "
          f"{human_bytes(rows * per_row)} on disk; at the second chunk's {rate:.0f} rows/s about "
          f"{human_seconds(rows / rate)}", file=sys.stderr)  # fmt: skip


def _write_part(folder: Folder, name: str, frame: pd.DataFrame, labels: pd.DataFrame,
                case_ids: np.ndarray, positions: np.ndarray,
                meta: dict[str, str]) -> None:  # fmt: skip
    """One chunk's rows as a parquet part, with their case ids (each row's; ``positions`` its
    chunk position, for the labels) and the run's metadata, a case's rows together, written
    whole or not at all (:class:`~touchdown.execution.store.Folder`)."""
    frame.insert(0, "case_id", case_ids.astype(np.int64))
    for label in LABELS:
        if label in labels.columns:
            frame.insert(1, label, labels[label].to_numpy()[positions])
    order = np.argsort(case_ids, kind="stable")
    frame = frame.iloc[order].reset_index(drop=True)
    arrow = pa.Table.from_pandas(frame, preserve_index=False)
    arrow = arrow.replace_schema_metadata({**(arrow.schema.metadata or {}), **meta})
    folder.write_table(name, arrow)


def _json_safe(value: Any) -> Any:
    if isinstance(value, np.generic):
        value = value.item()
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


__all__ = ["SweepSpec", "load_spec", "merge_dataset", "read_dataset", "read_history", "run_sweep"]
