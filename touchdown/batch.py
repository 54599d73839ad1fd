"""Batches of scenarios: one jitted, vmapped kernel per static configuration, run in chunks.

:func:`simulate` is the public entry: it resolves and validates the design table
(:mod:`touchdown.scenarios`), refuses thermally unstable rows, runs every group of rows that shares
a static :class:`~touchdown.params.Config` through :func:`batched_kernel` in fixed-size chunks
(padded, so a second batch of the same size does not recompile) and returns a DataFrame.
"""

from __future__ import annotations

import functools
import os
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import jax
import jax.numpy as jnp
import numpy as np
import pandas as pd

from touchdown.params import (
    INPUT_NAMES,
    STATIC_NAMES,
    TRACED_NAMES,
    Config,
    Params,
    config_from_flat,
    params_from_flat,
)
from touchdown.scenarios import InputError, build_table, stability_error, unstable_rows
from touchdown.simulate import (
    EXTRA_METRICS,
    METRICS,
    STATUS_NAMES,
    UNSTABLE,
    held_summaries,
    simulate_scenario,
)

#: how many times a batched kernel has been traced (a test guards against recompiles)
TRACE_COUNT = {"n": 0}

PRECISIONS = ("float32", "float64")


def resolve_dtype(precision: str | None):
    """The float dtype for ``precision``; None picks float64 when x64 is enabled, else float32.

    The library never enables x64 itself: float64 needs ``jax.config.update("jax_enable_x64",
    True)`` first (the CLI does this for ``--precision float64``).
    """
    x64 = jax.config.jax_enable_x64
    if precision is None:
        return jnp.float64 if x64 else jnp.float32
    if precision not in PRECISIONS:
        raise InputError(
            f"precision = {precision!r} is not allowed: must be one of float32, float64"
        )
    if precision == "float64" and not x64:
        raise InputError(
            "precision = 'float64' needs 64-bit JAX: call "
            "jax.config.update('jax_enable_x64', True) before simulating"
        )
    return jnp.dtype(precision)


#: tread-field bytes of one device's sub-batch on a CPU whose core's L2 cache holds four of them
#: (the field, its update and a jvp's two): they stay there (a Xeon with 2 MiB of L2)
CPU_FIELD_BYTES_IN_L2 = 2**19
#: ... and on one whose L2 holds fewer: the fields live in L3 anyway, and larger sub-batches spread
#: each step's fixed costs over more rows (an AMD EPYC with 512 KiB of L2; benchmarks/README.md)
CPU_FIELD_BYTES_IN_L3 = 2**20


@functools.cache  # sysfs is read once per process
def cpu_field_bytes(cache_dir: str | Path = "/sys/devices/system/cpu/cpu0/cache") -> int:
    """Tread-field bytes per CPU sub-batch for this machine, by its L2 cache as Linux reports it:
    :data:`CPU_FIELD_BYTES_IN_L2` where the L2 holds four such fields or where the size is not
    reported, else :data:`CPU_FIELD_BYTES_IN_L3`."""
    l2 = _l2_bytes(Path(cache_dir))
    if l2 is None or l2 >= 4 * CPU_FIELD_BYTES_IN_L2:
        return CPU_FIELD_BYTES_IN_L2
    return CPU_FIELD_BYTES_IN_L3


def _l2_bytes(cache_dir: Path) -> int | None:
    """One core's level-2 data cache [bytes] from sysfs (``index*/level``, ``type``, ``size`` as
    "2048K"), or None where it is not there."""
    for index in sorted(cache_dir.glob("index*")):
        try:
            if (index / "level").read_text().strip() != "2":
                continue
            if (index / "type").read_text().strip() == "Instruction":
                continue
            size = (index / "size").read_text().strip().upper()
        except OSError:
            continue
        digits, unit = (size[:-1], size[-1]) if size[-1:] in "KMG" else (size, "")
        if digits.isdigit():
            return int(digits) * {"K": 2**10, "M": 2**20, "G": 2**30, "": 1}[unit]
    return None


def cpu_sub_batch(config: Config, dtype, field_bytes: int | None = None) -> int:
    """Rows per sub-batch on a CPU device: the power of two, from 8 to 64, whose tread fields
    fill ``field_bytes`` (None: :func:`cpu_field_bytes`; with 512 KiB, 32 rows of the default
    256 x 16 grid in float32 and 16 in float64; with 1 MiB, 64 and 32). The cap keeps grids whose
    field costs nothing from taking thousands of rows, and the mechanical sub-step loop well
    inside :data:`SMALL_LOOP_BYTES`."""
    row_bytes = config.n_theta * config.n_z * jnp.dtype(dtype).itemsize
    rows = max((field_bytes or cpu_field_bytes()) // row_bytes, 1)
    return min(max(1 << (rows.bit_length() - 1), 8), 64)


#: XLA:CPU compiles a while loop whose buffers total fewer bytes than this into one kernel,
#: instead of dispatching each of its operations on every iteration (XLA's default is 1 KiB).
#: 1 MiB takes in the mechanical sub-steps of sub-batches up to 64 rows, primal and jvp; the loops
#: over the tread field are larger and hold a matmul kernel, which keeps them out
#: (benchmarks/README.md)
SMALL_LOOP_BYTES = 2**20
_SMALL_LOOP_OPTION = "xla_cpu_small_while_loop_byte_threshold"


def compile_small_loops_whole(environ=os.environ) -> bool:
    """Before JAX starts: raise XLA:CPU's small-loop size to :data:`SMALL_LOOP_BYTES` (through
    ``XLA_FLAGS``, which JAX reads once, when it starts). Returns whether it changed anything.

    A ``XLA_FLAGS`` that already sets ``--xla_backend_extra_options`` is left as it is: the user's
    options stand (``...=xla_cpu_small_while_loop_byte_threshold=1024`` restores XLA's default).
    The command line calls this; in Python call it before the first computation. It changes how
    the loops are compiled, not what they compute (results agree to rounding).
    """
    flags = environ.get("XLA_FLAGS", "")
    if "xla_backend_extra_options" in flags:
        return False
    option = f"--xla_backend_extra_options={_SMALL_LOOP_OPTION}={SMALL_LOOP_BYTES}"
    environ["XLA_FLAGS"] = f"{flags} {option}".strip()
    return True


def local_devices(count: int | None = None) -> list:
    """The first ``count`` local devices of JAX's default backend (None: all of them).

    On a CPU, JAX shows one device unless told otherwise before it starts: the command line does
    this (``--devices``, default one per core); in Python call
    ``jax.config.update("jax_num_cpu_devices", N)`` right after ``import jax``.
    """
    devices = jax.local_devices()
    if count is None:
        return devices
    if isinstance(count, bool) or not isinstance(count, int) or not 1 <= count <= len(devices):
        raise InputError(
            f"devices = {count!r} is not allowed: must be an integer in [1, {len(devices)}] "
            f"(the local {devices[0].platform} devices; on a CPU set jax_num_cpu_devices before "
            "JAX starts for more)"
        )
    return devices[:count]


def _row_sharding(devices: list):
    """Split the leading (row) axis of every leaf evenly over ``devices``."""
    mesh = jax.sharding.Mesh(np.asarray(devices), ("rows",))
    return jax.sharding.NamedSharding(mesh, jax.sharding.PartitionSpec("rows"))


def batched_kernel(
    config: Config,
    history_every: int | None = None,
    devices: int | None = None,
    sub_batch: int | None = -1,
    differentiate=None,
):
    """The jitted array function for a batch: ``Params`` with ``(batch,)`` leaves -> (metrics,
    history) with ``(batch, ...)`` leaves. Differentiable with ``jax.jvp``/``jax.grad``.

    The rows are split evenly over the first ``devices`` local devices (None: all; the batch is
    padded inside to a multiple of their number), and each device runs its share in sub-batches
    of ``sub_batch`` rows (``lax.map`` over vmapped sub-batches; None: all at once, one vmap;
    -1: :func:`cpu_sub_batch` rows on a CPU, all at once on an accelerator). Neither choice
    changes the numbers.

    ``differentiate`` names the metrics whose derivatives the caller takes (None: every output);
    the other outputs are then constants to JAX's transformations, and their tangents are not
    computed (:func:`~touchdown.simulate.simulate_scenario`).
    """
    if differentiate is not None:
        held_summaries(differentiate)  # a bad name fails here, before anything is traced
        differentiate = tuple(differentiate)
    return _batched_kernel(config, history_every, devices, sub_batch, differentiate)


@functools.lru_cache(maxsize=64)
def _batched_kernel(config, history_every, devices, sub_batch, differentiate):
    used = local_devices(devices)
    if sub_batch == -1 and used[0].platform != "cpu":
        sub_batch = None
    mesh = jax.sharding.Mesh(np.asarray(used), ("rows",))
    rows = jax.sharding.PartitionSpec("rows")

    def one(params: Params):
        return simulate_scenario(params, config, history_every, differentiate)

    def per_device(params: Params):
        size = sub_batch
        if size is None:  # not lax.map's batch_size=None, which runs the rows one by one
            return jax.vmap(one)(params)
        if size == -1:  # sized by the field's bytes, so by the dtype traced here
            size = cpu_sub_batch(config, jnp.result_type(params.landing.speed))
        return jax.lax.map(one, params, batch_size=size)

    # initial values that do not depend on the inputs are not marked as varying over devices;
    # rows are independent, so the check has nothing to protect here. One device needs no
    # shard_map (and then composes with vmap, e.g. jax.jacfwd over a batch).
    if len(used) == 1:
        sharded = per_device
    else:
        sharded = jax.shard_map(
            per_device, mesh=mesh, in_specs=rows, out_specs=rows, check_vma=False
        )

    def batch(params: Params):
        TRACE_COUNT["n"] += 1
        n = jax.tree.leaves(params)[0].shape[0]
        pad = -n % len(used)
        if pad:  # repeat the last row so that every device gets the same share
            params = jax.tree.map(lambda x: jnp.concatenate([x, jnp.repeat(x[-1:], pad)]), params)
        out = sharded(params)
        return jax.tree.map(lambda x: x[:n], out) if pad else out

    return jax.jit(batch)


def params_batch(table: pd.DataFrame, dtype) -> Params:
    """Stack the traced columns of ``table`` into a Params pytree of ``(rows,)`` arrays."""
    return params_from_flat(
        {name: jnp.asarray(table[name].to_numpy(dtype=float), dtype=dtype) for name in TRACED_NAMES}
    )


def _bucket(n: int, chunk_size: int, n_devices: int = 1) -> int:
    """Padded chunk length: the next power of two up to ``chunk_size`` (bounded recompiles),
    rounded up to a multiple of the device count so every device gets the same share."""
    size = min(chunk_size, 1 << max(n - 1, 0).bit_length())
    return -(-size // n_devices) * n_devices


def chunks(
    table: pd.DataFrame,
    *,
    dtype,
    chunk_size: int,
    skip: np.ndarray | None = None,
    devices: int | None = None,
):
    """The padded, device-split chunks of a resolved table, grouped by static configuration.

    Yields ``(config, rows, params)``: the group's :class:`Config`, the table positions of the
    chunk's real rows, and their ``Params`` batch padded (by repeating the last row) to a bucketed
    length and placed over ``devices`` local devices (None: all). Rows in ``skip`` are left out.
    """
    if chunk_size < 1:
        raise InputError(f"chunk_size = {chunk_size} is not allowed: must be >= 1")
    skip = np.zeros(len(table), bool) if skip is None else skip
    used = local_devices(devices)
    sharding = _row_sharding(used)
    static = table[list(STATIC_NAMES)].astype(str).agg("|".join, axis=1)
    for _, index in table.groupby(static, sort=False).indices.items():
        index = index[~skip[index]]
        if index.size == 0:
            continue
        config = config_from_flat(table.iloc[index[0]][list(STATIC_NAMES)].to_dict())
        size = _bucket(index.size, chunk_size, len(used))
        for start in range(0, index.size, size):
            rows = index[start : start + size]
            padded = np.concatenate([rows, np.full(size - rows.size, rows[-1])])
            yield config, rows, jax.device_put(params_batch(table.iloc[padded], dtype), sharding)


def run_table(
    table: pd.DataFrame,
    *,
    dtype,
    chunk_size: int = 1024,
    skip: np.ndarray | None = None,
    devices: int | None = None,
) -> dict[str, np.ndarray]:
    """Run every row of a resolved table; rows in ``skip`` get NaN metrics and status unstable.

    Each chunk is one call of the jitted kernel with its rows split evenly over ``devices``
    local devices (None: all); the split moves the numbers by rounding alone.

    Returns:
        metric name -> numpy array over rows (metrics, extra metrics, ``bounced``, ``status``).
    """
    n = len(table)
    out = {name: np.full(n, np.nan) for name in METRICS + EXTRA_METRICS}
    out["bounced"] = np.zeros(n, bool)
    out["status"] = np.full(n, UNSTABLE, np.int32)
    parts = chunks(table, dtype=dtype, chunk_size=chunk_size, skip=skip, devices=devices)
    for config, rows, batch in parts:
        metrics, _ = batched_kernel(config, devices=devices)(batch)
        for name, values in jax.device_get(metrics).items():
            out[name][rows] = np.asarray(values)[: rows.size]
    return out


def results_frame(table: pd.DataFrame, results: Mapping[str, np.ndarray], per_aircraft=False):
    """The output DataFrame: scenario inputs, explicitly set parameters, metrics, statuses."""
    chosen = list(INPUT_NAMES) + [
        n for n in table.attrs.get("set", []) if n not in INPUT_NAMES and n in table.columns
    ]
    frame = table[chosen].copy()
    for name in METRICS:
        frame[name] = results[name]
    frame["bounced"] = results["bounced"].astype(bool)
    status = np.asarray(STATUS_NAMES, dtype=object)[results["status"]]
    frame["ok"] = np.isin(status, ("ok",))
    frame["status"] = status
    for name in EXTRA_METRICS:
        frame[name] = results[name]
    if per_aircraft:
        wheels = table["gear.main_wheels"].to_numpy()
        for name in ("wear_g", "friction_energy_j", "tread_energy_j"):
            frame[f"aircraft_{name}"] = wheels * results[name]
    return frame


def simulate(
    scenarios: Any = None,
    *,
    preset: str = "default",
    params: str | Path | Mapping[str, Any] | None = None,
    overrides: Mapping[str, Any] | None = None,
    precision: str | None = None,
    chunk_size: int = 1024,
    per_aircraft: bool = False,
    devices: int | None = None,
) -> pd.DataFrame:
    """Simulate touchdowns, one row per scenario.

    Args:
        scenarios: a DataFrame, a sequence of mappings or one mapping of scenario inputs
            (``speed`` [m/s], ``sink_rate`` [m/s], ``prespin`` [-], ``mu`` [-], ``surface``, ...)
            and/or dotted parameter names (``tyre.inertia`` [kg m^2], ...); None: the nominal
            landing.
        preset: shipped parameter preset (``default``).
        params: TOML parameter file or mapping of dotted names, on top of the preset.
        overrides: dotted name -> value for every row, on top of ``params``.
        precision: ``float32`` or ``float64`` (needs x64 enabled); None follows JAX's setting.
        chunk_size: rows per compiled call (bounds memory).
        per_aircraft: add ``aircraft_*`` totals (x ``gear.main_wheels``).
        devices: how many local devices share each chunk (None: all; see :func:`local_devices`).

    Returns:
        DataFrame with the inputs, the metrics of MODEL.md section 10, ``bounced``, ``ok``,
        ``status`` and diagnostics (``smooth_*``, ``final_*``, heat stored and lost): a row per
        scenario in the order given, indexed 0..n-1 (a DataFrame's own index is not kept).

    Raises:
        InputError: bad input, or a row whose thermal step is above the stable limit.
    """
    dtype = resolve_dtype(precision)
    table = build_table(scenarios, preset=preset, params=params, overrides=overrides)
    unstable = unstable_rows(table)
    if unstable.any():
        raise InputError(stability_error(table, unstable))
    results = run_table(table, dtype=dtype, chunk_size=chunk_size, devices=devices)
    return results_frame(table, results, per_aircraft)


def default_history_every(config: Config, snapshots: int = 200) -> int:
    """The smallest divisor of the thermal step count giving at most ``snapshots`` snapshots."""
    n = config.n_thermal
    return next(d for d in range(1, n + 1) if n % d == 0 and n // d <= snapshots)


def history_rows(table: pd.DataFrame, *, dtype, every: int | None = None) -> list[dict]:
    """Time histories of the rows of a resolved table, one dict of arrays per row (see
    :func:`simulate_history`); ``every`` None picks :func:`default_history_every`."""
    histories = []
    for i in range(len(table)):
        row = table.iloc[[i]]
        config = config_from_flat(row.iloc[0][list(STATIC_NAMES)].to_dict())
        step = default_history_every(config) if every is None else every
        if step < 1 or config.n_thermal % step:
            raise InputError(
                f"every = {step} is not allowed: must divide the {config.n_thermal} thermal steps"
            )
        _, history = batched_kernel(config, step)(params_batch(row, dtype))
        histories.append({k: np.asarray(v)[0] for k, v in jax.device_get(history).items()})
    return histories


def simulate_history(
    scenarios: Any = None,
    *,
    every: int | None = None,
    preset: str = "default",
    params: str | Path | Mapping[str, Any] | None = None,
    overrides: Mapping[str, Any] | None = None,
    precision: str | None = None,
) -> list[dict[str, np.ndarray]]:
    """Time histories of a few scenarios (one dict per row), a snapshot every ``every`` thermal
    steps (None: at most 200 snapshots): time, load, friction force, omega and free-rolling omega,
    slip, axle and body displacement, friction flux, energies, wear, the reported temperature per
    column ``(time, n_theta)`` and the tread field ``(time, n_theta, n_z)``."""
    dtype = resolve_dtype(precision)
    table = build_table(scenarios, preset=preset, params=params, overrides=overrides)
    unstable = unstable_rows(table)
    if unstable.any():
        raise InputError(stability_error(table, unstable))
    return history_rows(table, dtype=dtype, every=every)
