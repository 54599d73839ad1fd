"""Batches of scenarios: one jitted, vmapped kernel per static configuration, run in chunks.

:func:`simulate` is the public entry: it resolves and validates the design table
(:mod:`touchdown.inputs.scenarios`), refuses rows past a stability limit
(:mod:`touchdown.physics.stability`),
runs every group of rows that shares a static :class:`~touchdown.core.params.Config` through
:func:`batched_kernel` in fixed-size chunks (padded, so a second batch of the same size does not
recompile) and returns a DataFrame.
"""

from __future__ import annotations

import functools
from collections.abc import Callable, Mapping
from typing import Any

import jax
import jax.numpy as jnp
import numpy as np
import pandas as pd

from touchdown.core.errors import InputError
from touchdown.core.params import INPUT_NAMES, Config, Params
from touchdown.core.status import Status, good, labels
from touchdown.execution.options import RunOptions, run_options
from touchdown.execution.runtime import cpu_sub_batch, local_devices, row_sharding
from touchdown.inputs.design import (
    Design,
    config_of,
    design_of,
    stability_error,
    table_params,
    unstable_rows,
)
from touchdown.inputs.scenarios import group_variants
from touchdown.physics.metrics import EXTRA_METRICS, METRICS, held_summaries
from touchdown.physics.simulate import simulate_scenario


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
    -1: :func:`touchdown.execution.runtime.cpu_sub_batch` rows on a CPU, all at once on an
    accelerator).
    Neither choice changes the numbers beyond rounding.

    ``differentiate`` names the metrics whose derivatives the caller takes (None: every output);
    the other outputs are then constants to JAX's transformations, and their tangents are not
    computed (:func:`~touchdown.physics.simulate.simulate_scenario`).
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
        n = jax.tree.leaves(params)[0].shape[0]
        pad = -n % len(used)
        if pad:  # repeat the last row so that every device gets the same share
            params = jax.tree.map(lambda x: jnp.concatenate([x, jnp.repeat(x[-1:], pad)]), params)
        out = sharded(params)
        return jax.tree.map(lambda x: x[:n], out) if pad else out

    return jax.jit(batch)


def params_batch(table: pd.DataFrame, dtype) -> Params:
    """Stack the traced columns of a resolved ``table`` into a Params pytree of ``(rows,)``
    arrays of ``dtype`` on the default device."""
    return jax.tree.map(lambda x: jnp.asarray(x, dtype=dtype), table_params(table))


def padded_length(n: int, chunk_size: int, n_devices: int = 1) -> int:
    """Padded length of a chunk of ``n`` rows: the next power of two up to ``chunk_size``
    (bounded recompiles), rounded up to a multiple of the device count so every device gets the
    same share."""
    size = min(chunk_size, 1 << max(n - 1, 0).bit_length())
    return -(-size // n_devices) * n_devices


def chunks(
    table: pd.DataFrame,
    *,
    dtype,
    chunk_size: int,
    skip: np.ndarray | None = None,
    devices: int | None = None,
    by_config: bool = True,
    design: Design | None = None,
    full: bool = False,
):
    """The padded, device-split chunks of a resolved table, grouped by static configuration.

    Yields ``(config, rows, params)``: the group's :class:`Config` (None with ``by_config``
    False: the rows are not grouped, for computations that no static option changes), the table
    positions of the chunk's real rows, and their ``Params`` batch padded (by repeating the last
    row) to :func:`padded_length` and placed over ``devices`` local devices (None: all). Rows in
    ``skip`` are left out. ``design``: the table's (:func:`~touchdown.inputs.design.design_of`),
    where the caller has it already. ``full``: every chunk padded to ``chunk_size`` rows (one
    kernel shape for every chunk), not to :func:`padded_length` of its own rows.
    """
    if chunk_size < 1:
        raise InputError(f"chunk_size = {chunk_size} is not allowed: must be >= 1")
    skip = np.zeros(len(table), bool) if skip is None else skip
    used = local_devices(devices)
    sharding = row_sharding(used)
    design = design_of(table) if design is None else design
    groups = design.groups if by_config else [(None, np.arange(len(table)))]
    for config, index in groups:
        index = index[~skip[index]]
        if index.size == 0:
            continue
        size = padded_length(chunk_size if full else index.size, chunk_size, len(used))
        for start in range(0, index.size, size):
            rows = index[start : start + size]
            padded = np.concatenate([rows, np.full(size - rows.size, rows[-1])])
            batch = jax.tree.map(lambda x: jnp.asarray(x, dtype=dtype), design.rows(padded))
            yield config, rows, jax.device_put(batch, sharding)


def bogie_axles(table: pd.DataFrame) -> np.ndarray:
    """Axles each row's kernel steps: its bogie's where ``gear.bogie_model`` is on (not on a
    rig), else 1 (:attr:`touchdown.core.params.Config.axles`)."""
    on = (table["gear.bogie_model"] == "on").to_numpy() & (table["rig.mode"] != "on").to_numpy()
    return np.where(on, table["gear.bogie_axles"].to_numpy(), 1).astype(int)


def _every_axle(table: pd.DataFrame) -> np.ndarray:
    """Rows of a bogie that simulate each of its axles (``gear.axle`` 0)."""
    return (bogie_axles(table) > 1) & (table["gear.axle"].to_numpy() == 0)


def _axle_blocks(table: pd.DataFrame) -> tuple[np.ndarray, np.ndarray]:
    every, axles = _every_axle(table), bogie_axles(table)
    later = [(a, np.flatnonzero(every & (axles >= a))) for a in (2, 3)]
    positions = np.concatenate([np.arange(len(table))] + [rows for _, rows in later])
    first = np.where(every, 1.0, table["gear.axle"].to_numpy())
    values = np.concatenate([first] + [np.full(rows.size, float(a)) for a, rows in later])
    return positions, values


def axle_positions(table: pd.DataFrame) -> np.ndarray:
    """The table position of each row of :func:`axle_rows`: every row for its first (or only,
    or chosen) axle, then the rows of every axle of a bogie (``gear.axle`` 0) for the second
    axle, then for the third. Blocks by axle keep a job's rows in blocks of the table's rows'
    order, which the uncertainty summary and a sweep's parts read (docs/model.md §20)."""
    return _axle_blocks(table)[0]


def axle_rows(table: pd.DataFrame) -> pd.DataFrame:
    """A resolved table with one row per wheel position: a bogie row that simulates every axle
    (``gear.axle`` 0) once per axle, its ``gear.axle`` set to 1 (front) ... N (rear), in the
    order of :func:`axle_positions`; a table without such a row is returned as it is."""
    if not _every_axle(table).any():
        return table
    positions, values = _axle_blocks(table)
    wheels = table.iloc[positions].reset_index(drop=True)
    wheels.attrs = dict(table.attrs)
    wheels["gear.axle"] = values
    return wheels


def axle_column(table: pd.DataFrame) -> np.ndarray:
    """The ``axle`` output column of a table's rows: its ``gear.axle`` on a bogie, else 1."""
    return np.where(bogie_axles(table) > 1, table["gear.axle"].to_numpy(), 1).astype(np.int64)


def refuse_every_axle(table: pd.DataFrame, who: str) -> None:
    """:class:`InputError` where ``who`` runs rows as they are and a row asks for every axle of a
    bogie (``gear.axle`` 0): it must name one."""
    every = _every_axle(table)
    if every.any():
        raise InputError(
            f"{who}: row {int(np.flatnonzero(every)[0])} has gear.bogie_model = on with "
            "gear.axle = 0 (every axle, a row each), which this does not run: set gear.axle to "
            "one axle, 1 (front) to gear.bogie_axles (rear)"
        )


def run_table(
    table: pd.DataFrame,
    options: RunOptions,
    skip: np.ndarray | None = None,
    design: Design | None = None,
) -> dict[str, np.ndarray]:
    """Run every row of a resolved table; rows in ``skip`` get NaN metrics and status unstable.
    A bogie row runs the axle its ``gear.axle`` names (:func:`axle_rows` gives one row each).
    ``design``: the table's, where the caller has it already.

    Each chunk is one call of the jitted kernel with its rows split evenly over
    ``options.devices`` local devices; the split moves the numbers by rounding alone. A row
    still slipping at its ``numerics.t_end`` runs again for longer (:func:`extend_unsettled`).

    Returns:
        metric name -> numpy array over rows (metrics, extra metrics, ``bounced``, ``status``,
        ``simulated_time_s``).
    """

    refuse_every_axle(table, "run_table")

    def run(rows: pd.DataFrame, skip: np.ndarray | None, design=None) -> dict[str, np.ndarray]:
        n = len(rows)
        out = {name: np.full(n, np.nan) for name in METRICS + EXTRA_METRICS}
        out["bounced"] = np.zeros(n, bool)
        out["load_peaked"] = np.zeros(n, bool)
        out["status"] = np.full(n, int(Status.UNSTABLE), np.int32)
        parts = chunks(
            rows, dtype=options.dtype, chunk_size=options.rows_per_chunk, skip=skip,
            devices=options.devices, design=design, full=options.full_chunks,
        )  # fmt: skip
        for config, index, batch in parts:
            metrics, _ = batched_kernel(config, devices=options.devices)(batch)
            for name, values in jax.device_get(metrics).items():
                out[name][index] = np.asarray(values)[: index.size]
        return out

    return extend_unsettled(table, run(table, skip, design), lambda longer: run(longer, None))


def extend_unsettled(
    table: pd.DataFrame,
    results: dict[str, np.ndarray],
    evaluate: Callable[[pd.DataFrame], dict[str, np.ndarray]],
) -> dict[str, np.ndarray]:
    """Give the rows whose tread still slips at the end of the simulated time (status
    ``not_settled`` or ``hydroplaning``), or whose vertical load has not yet peaked where they
    ask for it (``load_peaked`` false, where ``results`` hold it, and
    ``numerics.extend_to_load_peak`` on), twice as long, again and again up to
    ``numerics.t_max`` (rounded down to whole thermal steps): a landing's peak temperature and
    wear are final only once its wheel rolls, its peak load once the load falls.
    ``evaluate(rows)`` computes the results of a
    table of such rows (their ``numerics.t_end`` raised); ``results`` get theirs in place, and
    ``simulated_time_s``, each row's final ``numerics.t_end`` [s] (docs/model.md §14,
    Simulated time).
    """
    t_end = table["numerics.t_end"].to_numpy(dtype=float).copy()
    step = table["numerics.dt"].to_numpy(dtype=float) * table["numerics.thermal_every"].to_numpy()
    longest = np.maximum(np.floor(table["numerics.t_max"].to_numpy() / step + 1e-9) * step, t_end)
    slipping = [int(Status.NOT_SETTLED), int(Status.HYDROPLANING)]
    option = "numerics.extend_to_load_peak"
    to_peak = (table[option] == "on").to_numpy() if option in table.columns else np.zeros(
        len(table), bool)  # fmt: skip

    def unfinished(out, rows):
        status = np.asarray(out["status"])
        late = np.isin(status, slipping)
        if "load_peaked" in out:  # a run row (the solvers read no loads)
            ran = np.isin(status, [int(Status.OK)] + slipping)
            late |= ran & ~np.asarray(out["load_peaked"], bool) & to_peak[rows]
        return late

    todo = np.flatnonzero(unfinished(results, slice(None)) & (t_end < longest))
    while todo.size:
        # whole thermal steps: twice a whole number, or the rounded-down bound
        t_end[todo] = np.minimum(2.0 * t_end[todo], longest[todo])
        longer = table.iloc[todo].copy()
        longer["numerics.t_end"] = t_end[todo]
        again = evaluate(longer)
        for name, values in results.items():
            values[todo] = again[name]
        todo = todo[unfinished(again, todo) & (t_end[todo] < longest[todo])]
    results["simulated_time_s"] = t_end
    return results


def shown_inputs(table: pd.DataFrame, skip: tuple[str, ...] = ()) -> list[str]:
    """The input columns an output table starts with: the scenario inputs, then the names set
    explicitly (by the caller, a preset, a parameter file or an override)."""
    chosen = list(INPUT_NAMES) + [
        n for n in table.attrs.get("set", []) if n not in INPUT_NAMES and n in table.columns
    ]
    return [n for n in chosen if n not in skip]


#: the per-wheel metrics that add up to an aircraft's totals (``aircraft_*``); the loads' sum
#: over the wheels is an upper bound where the groups' or axles' peaks come at different times
AIRCRAFT_TOTALS = ("wear_g", "decomposed_g", "rubber_lost_g", "friction_energy_j",
                   "tread_energy_j", "peak_drag_n", "peak_spring_back_n")  # fmt: skip


def results_frame(table: pd.DataFrame, results: Mapping[str, np.ndarray]) -> pd.DataFrame:
    """The output DataFrame: scenario inputs, ``axle`` (1 = front; 1 for a one-axle gear),
    explicitly set parameters, metrics, statuses."""
    frame = table[shown_inputs(table)].copy()
    frame.attrs = {}  # an output, not a resolved table
    frame.insert(len(INPUT_NAMES), "axle", axle_column(table))  # after the scenario inputs
    for name in METRICS:
        frame[name] = results[name]
    frame["bounced"] = results["bounced"].astype(bool)
    frame["load_peaked"] = results["load_peaked"].astype(bool)
    frame["ok"] = good(results["status"])
    frame["status"] = labels(results["status"])
    for name in EXTRA_METRICS:
        frame[name] = results[name]
    frame["simulated_time_s"] = results["simulated_time_s"]
    return frame


def simulate_rows(table: pd.DataFrame, options: RunOptions) -> pd.DataFrame:
    """:func:`results_frame` of every wheel position of a resolved table's rows (one row per
    axle of a bogie, :func:`axle_rows`), rows past a stability limit marked ``unstable``."""
    wheels = axle_rows(table)
    design = design_of(wheels)  # the rows as the kernel takes them, built once
    return results_frame(wheels, run_table(wheels, options, design.unstable(), design))


def group_totals(frame: pd.DataFrame, table: pd.DataFrame, run: Callable) -> pd.DataFrame:
    """``frame`` (:func:`simulate_rows` of ``table``) with ``aircraft_*`` totals over every main
    gear group of each row's aircraft, on every row of its landing: the sum over the groups and
    their axles of (the wheels at that axle, a bogie's wheels shared evenly over its axles) x
    that axle's wheel, each other group's wheels simulated under the row's conditions with its
    own share of the landing mass (``run(table) -> frame`` as :func:`simulate_rows`). A row of
    a one-group, one-axle aircraft: ``gear.main_wheels`` x the row; a row that names one axle
    of a bogie (``gear.axle``) counts every wheel of its group as that axle's."""
    n = len(table)
    wheels = table["gear.main_wheels"].to_numpy(dtype=float)
    variants = group_variants(table)
    if variants is not None:
        rows, group_wheels, others = variants
        wheels = np.where(group_wheels[:n] > 0, group_wheels[:n], wheels)

    def add(totals, landing, counts, results):  # counts: wheels of the group of each row
        positions = axle_positions(landing[1])
        each = counts[positions] / np.bincount(positions, minlength=len(landing[1]))[positions]
        for name in AIRCRAFT_TOTALS:
            np.add.at(totals[name], landing[0][positions], each * results[name].to_numpy())

    positions = axle_positions(table)
    totals = {name: np.zeros(n) for name in AIRCRAFT_TOTALS}
    add(totals, (np.arange(n), table), wheels, frame)
    failed = np.zeros(n, bool)
    np.logical_or.at(failed, positions, ~frame["ok"].to_numpy(dtype=bool))
    if variants is not None and len(others):
        others["gear.axle"] = 0.0  # every axle of the other groups' bogies, whatever the row's
        results = run(others)
        add(totals, (rows, others), group_wheels[n:], results)
        np.logical_or.at(failed, rows[axle_positions(others)], ~results["ok"].to_numpy(dtype=bool))
    if variants is not None:
        frame["aircraft_groups_ok"] = ~failed[positions]
    for name, values in totals.items():
        frame[f"aircraft_{name}"] = values[positions]
    return frame


def landing_order(frame: pd.DataFrame, table: pd.DataFrame) -> pd.DataFrame:
    """A frame of :func:`simulate_rows` of ``table`` (or of blocks of them, e.g. one per
    pre-spin mode) with each landing's axle rows together in each block, in the table's order,
    indexed 0..n-1."""
    each = axle_positions(table)
    one = np.argsort(each, kind="stable")
    if np.array_equal(one, np.arange(each.size)):
        return frame
    order = np.concatenate([k * each.size + one for k in range(len(frame) // each.size)])
    return frame.iloc[order].reset_index(drop=True)


def refuse_unstable(table: pd.DataFrame) -> None:
    """:class:`InputError` for a table with a row past a stability limit (the first named)."""
    unstable = unstable_rows(table)
    if unstable.any():
        raise InputError(stability_error(table, unstable))


def default_history_every(config: Config, snapshots: int = 200) -> int:
    """The smallest divisor of the thermal step count giving at most ``snapshots`` snapshots."""
    n = config.n_thermal
    return next(d for d in range(1, n + 1) if n % d == 0 and n // d <= snapshots)


def history_rows(table: pd.DataFrame, *, dtype, every: int | None = None) -> list[dict]:
    """Time histories of the rows of a resolved table, one dict of arrays per row (see
    :func:`simulate_history`); ``every`` None picks :func:`default_history_every`."""
    refuse_every_axle(table, "history_rows")
    histories = []
    for i in range(len(table)):
        config = config_of(table, i)
        step = default_history_every(config) if every is None else every
        if step < 1 or config.n_thermal % step:
            raise InputError(
                f"every = {step} is not allowed: must divide the {config.n_thermal} thermal steps"
            )
        _, history = batched_kernel(config, step)(params_batch(table.iloc[[i]], dtype))
        histories.append({k: np.asarray(v)[0] for k, v in jax.device_get(history).items()})
    return histories


def simulate_history(
    scenarios: Any = None,
    *,
    every: int | None = None,
    options: RunOptions | None = None,
    **run: Any,
) -> list[dict[str, np.ndarray]]:
    """Time histories of a few scenarios (one dict per row), a snapshot every ``every`` thermal
    steps (None: at most 200 snapshots): time, load, friction force, the gear's drag load and
    fore-aft deflection (docs/model.md §21), side force (a crabbed wheel's, docs/model.md §19; 0
    otherwise), omega and free-rolling omega,
    slip, axle and body displacement, friction flux, energies, wear, the reported temperature per
    column ``(time, n_theta)`` and the tread field ``(time, n_theta, n_z)``; a bogie's beam
    pitch (``pitch_deg``), one dict per axle (front first). ``options`` and the keywords as for
    :func:`simulate`."""
    options = run_options(options, **run)
    dtype = options.dtype
    table = options.table(scenarios)
    refuse_unstable(table)
    histories = history_rows(axle_rows(table), dtype=dtype, every=every)
    return [histories[k] for k in np.argsort(axle_positions(table), kind="stable")]
