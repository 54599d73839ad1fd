"""touchdown benchmarks: throughput, the NumPy reference, derivatives, the hardware limit, scaling.

    python benchmarks/bench.py [--only NAME,...] [--sizes 1,64,512,4096] [--devices N]
                               [--repeats 3] [--out FILE.json]

Sections (``--only``): ``throughput`` (full simulations vs batch size, float32 and float64,
compile apart from run, best of repeats, peak memory), ``reference`` (the independent NumPy
implementation on the same rows at identical numerics), ``derivatives`` (forward-mode jvp in the
pre-spin, reverse-mode gradient in a parameter vector, as ratios to the primal), ``jvp_split``
(the jvp's mechanics and field parts, at two sub-batch sizes), ``limit`` (memory
bandwidth and FMA rate of this machine, the stencil's achieved share), ``scaling`` (one vs all
local devices), ``breakdown`` (the same rows on a tiny and on larger grids: mechanics against
field), ``sub_batches`` (rows/s against each device's sub-batch size), ``prespin`` (the
minimum-pre-spin solver, per precision, warm), ``turbine`` (approach spin-ups and the rotor
sizing solver), ``design`` (a sweep's work before it simulates: resolving and checking a
1 000 000-row grid), ``water`` (the envelope's rows dry, on a wet runway and on standing water:
the water model's cost per row, one horizon), ``bogie`` (the same rows on one axle and on a
bogie's rear axle), ``fore_aft`` (the same rows on a rigid and on an elastic gear),
``decomposition`` (the same rows with the rubber's decomposition off and on). Every timing
blocks on the result; compile time is measured by lowering and compiling ahead of time.

The rows are the default aircraft's (the physical 747-400) on the default preset; the NumPy
reference comparison names them on both sides (the reference covers its rigid wheel).

Results are printed and written as JSON (default ``benchmarks/results/<date>-<platform>.json``);
``benchmarks/README.md`` records what was measured, with the command and the machine.
"""

from __future__ import annotations

import argparse
import dataclasses
import datetime as dt
import json
import os
import platform
import resource
import sys
import time
from pathlib import Path

import jax

ALL_SECTIONS = (
    "throughput,reference,derivatives,jvp_split,limit,scaling,breakdown,sub_batches,prespin,turbine,"
    "design,water,bogie,fore_aft,decomposition"
)


def _parse() -> argparse.Namespace:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--only", default=ALL_SECTIONS, help="comma-separated sections to run")
    p.add_argument("--sizes", default="1,64,512,4096", help="batch sizes for throughput")
    p.add_argument("--precisions", default="float32,float64")
    p.add_argument(
        "--devices", type=int, help="local devices (CPU: virtual devices, default cores)"
    )
    p.add_argument("--repeats", type=int, default=3, help="best of this many timed runs")
    p.add_argument("--reference-rows", type=int, default=3, help="rows run by the NumPy reference")
    p.add_argument(
        "--sub-batches",
        default="16,32,64,128,all",
        help="per-device sub-batch sizes for the sub_batches section (all: one vmap)",
    )
    p.add_argument("--out", help="JSON file for the results")
    return p.parse_args()


ARGS = _parse() if __name__ == "__main__" else None
if ARGS is not None:
    from touchdown.execution import runtime

    # as the command line does (an XLA_FLAGS of your own stands), with no compilation cache:
    # the compile times are measured
    runtime.start(ARGS.devices, cache_dir=False)
    runtime.use_precision("float64")  # float64 rows need it; float32 rows stay float32

import numpy as np  # noqa: E402

import touchdown as td  # noqa: E402
from touchdown.execution.batch import batched_kernel, params_batch  # noqa: E402
from touchdown.execution.runtime import cpu_sub_batch, local_devices, row_sharding  # noqa: E402
from touchdown.inputs.design import config_of  # noqa: E402


def envelope(n: int, seed: int = 0) -> list[dict]:
    """n landings spread over the default envelope (sink rate, speed, pre-spin)."""
    rng = np.random.default_rng(seed)
    return [
        {"sink_rate": float(s), "speed": float(v), "prespin": float(p)}
        for s, v, p in zip(
            rng.uniform(0.5, 5.0, n),
            rng.uniform(55.0, 95.0, n),
            rng.uniform(0.0, 1.0, n),
            strict=True,
        )
    ]


def _best(fn, repeats: int) -> float:
    best = float("inf")
    for _ in range(repeats):
        start = time.perf_counter()
        jax.block_until_ready(fn())
        best = min(best, time.perf_counter() - start)
    return best


def _memory(compiled) -> dict:
    try:
        m = compiled.memory_analysis()
        return {
            "argument_mb": m.argument_size_in_bytes / 1e6,
            "output_mb": m.output_size_in_bytes / 1e6,
            "temp_mb": m.temp_size_in_bytes / 1e6,
        }
    except Exception:  # not every backend reports it
        return {}


def _rss_mb() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1e3


def _prepared(n: int, precision: str, devices=None, preset: str = "default", overrides=None):
    """(compiled callable, its argument, compile seconds, config) for n envelope rows."""
    used = local_devices(devices)
    size = -(-n // len(used)) * len(used)  # whole shares per device
    table = td.build_table(envelope(size), preset=preset, overrides=overrides)
    config = config_of(table)
    params = jax.device_put(params_batch(table, jnp_dtype(precision)), row_sharding(used))
    kernel = batched_kernel(config, devices=devices)
    start = time.perf_counter()
    compiled = jax.jit(kernel).lower(params).compile()
    return compiled, params, time.perf_counter() - start, config


def jnp_dtype(precision: str):
    return jax.numpy.dtype(precision)


def cells_per_row(config) -> int:
    return config.n_thermal * config.n_theta * config.n_z


def throughput(args) -> list[dict]:
    rows = []
    for precision in args.precisions.split(","):
        for n in (int(s) for s in args.sizes.split(",")):
            compiled, params, compile_s, config = _prepared(n, precision, args.devices)
            padded = jax.tree.leaves(params)[0].shape[0]  # n rounded up to whole device shares
            repeats = args.repeats if n <= 512 else max(1, args.repeats - 1)
            jax.block_until_ready(compiled(params))  # warm
            run_s = _best(lambda c=compiled, p=params: c(p), repeats)
            rows.append(
                {
                    "precision": precision,
                    "batch": n,
                    "devices": len(local_devices(args.devices)),
                    "compile_s": round(compile_s, 2),
                    "run_s": round(run_s, 4),
                    "rows_run": padded,
                    "scenarios_per_s": round(n / run_s, 1),
                    "cell_updates_per_s": float(f"{padded * cells_per_row(config) / run_s:.3g}"),
                    **{k: round(v, 1) for k, v in _memory(compiled).items()},
                    "max_rss_mb": round(_rss_mb(), 0),
                }
            )
            print(json.dumps(rows[-1]), flush=True)
    return rows


def reference(args) -> dict:
    """The NumPy reference and the package on the same rows, each precision on both sides."""
    sys.path.insert(0, str(Path(__file__).parent))
    from numpy_reference import simulate as numpy_simulate

    # the reference covers the rigid wheel: both sides run the physical-estimate preset
    n = args.reference_rows
    table = td.build_table(envelope(n, seed=1), preset="default")
    rows = [table.iloc[i].to_dict() for i in range(n)]
    out = {"numpy_rows": n}
    numpy_rate = {}
    for precision in ("float64", "float32"):
        results = [numpy_simulate(row, precision) for row in rows]
        numpy_s = _best(lambda p=precision: [numpy_simulate(row, p) for row in rows], args.repeats)
        numpy_rate[precision] = n / numpy_s
        jax_rows = td.simulate(envelope(n, seed=1), preset="default", precision=precision)
        worst = 0.0
        for i, r in enumerate(results):
            for m in td.METRICS:
                a, b = jax_rows[m][i], float(r[m])
                if np.isfinite(b):
                    # relative, but slips near zero cancel (|v - r omega| / v): floor at 1e-6
                    worst = max(worst, abs(a - b) / max(abs(b), 1e-6))
        # JAX in a large batch, as a user would run it
        compiled, params, _, _ = _prepared(4096, precision, args.devices, preset="default")
        jax.block_until_ready(compiled(params))
        rate = 4096 / _best(lambda c=compiled, p=params: c(p), 2)
        out[f"numpy_{precision}_rows_per_s"] = round(numpy_rate[precision], 3)
        out[f"jax_{precision}_rows_per_s_4096"] = round(rate, 1)
        out[f"speed_ratio_{precision}"] = round(rate / numpy_rate[precision], 1)
        out[f"worst_relative_metric_difference_{precision}"] = float(f"{worst:.2g}")
    # the package's default precision against the reference's fastest (Python-float) mode
    out["speed_ratio_jax_float32_to_numpy_float64"] = round(
        out["jax_float32_rows_per_s_4096"] / numpy_rate["float64"], 1
    )
    print(json.dumps(out), flush=True)
    return out


def _compiled_derivative(
    precision: str,
    n: int,
    mode: str,
    overrides=None,
    sub_batch: int = -1,
    differentiate=("peak_temp_c",),
):
    """(compiled primal, compiled derivative, their argument) of the peak temperature of n
    envelope rows: ``mode`` "jvp" (in the pre-spin) or "grad" (of the sum, in every parameter);
    the kernel's ``differentiate`` (None: the tangents of every output)."""
    table = td.build_table(envelope(n, seed=2), overrides=overrides)
    kernel = batched_kernel(config_of(table), sub_batch=sub_batch, differentiate=differentiate)
    params = jax.device_put(
        params_batch(table, jnp_dtype(precision)), row_sharding(local_devices())
    )

    def peak(p):
        return kernel(p)[0]["peak_temp_c"]

    def peak_of_prespin(p, prespin):
        # only the pre-spin carries a tangent: the other inputs are constants of the jvp (dense
        # zero tangents for them would cost as much as real ones)
        return peak(dataclasses.replace(p, landing=dataclasses.replace(p.landing, prespin=prespin)))

    if mode == "jvp":
        derived = jax.jit(
            lambda p: jax.jvp(
                lambda s: peak_of_prespin(p, s),
                (p.landing.prespin,),
                (jax.numpy.ones_like(p.landing.prespin),),
            )
        )
    else:
        derived = jax.jit(jax.grad(lambda p: jax.numpy.sum(peak(p))))
    primal = jax.jit(peak).lower(params).compile()
    derived = derived.lower(params).compile()
    jax.block_until_ready(primal(params))
    jax.block_until_ready(derived(params))
    return primal, derived, params


def _best_alternated(functions: dict, repeats: int) -> dict:
    """Best time of each zero-argument function, all run in turn ``repeats`` times: a slow spell
    of the (shared) machine then hits every one alike."""
    best = dict.fromkeys(functions, float("inf"))
    for _ in range(repeats):
        for name, fn in functions.items():
            best[name] = min(best[name], _best(fn, 1))
    return best


def _derivative(
    precision: str, n: int, mode: str, repeats: int = 3, differentiate=("peak_temp_c",)
) -> dict:
    primal, derived, params = _compiled_derivative(precision, n, mode, differentiate=differentiate)
    t = _best_alternated(
        {"primal": lambda: primal(params), "derived": lambda: derived(params)}, repeats
    )
    return {
        "precision": precision,
        "batch": n,
        "wrt": "prespin (one tangent)" if mode == "jvp" else "every traced parameter",
        "of": "peak_temp_c" if differentiate else "every output",
        "primal_s": round(t["primal"], 3),
        "derivative_s": round(t["derived"], 3),
        "ratio": round(t["derived"] / t["primal"], 2),
        "primal_temp_mb": _memory(primal).get("temp_mb"),
        "derivative_temp_mb": _memory(derived).get("temp_mb"),
    }


def derivatives(args) -> dict:
    """Forward-mode jvp of the peak temperature in the pre-spin (float32, 512 rows) and the
    reverse-mode gradient of the summed peak temperature in every traced parameter (float64,
    64 rows, checkpointed scan), each as a time ratio to the primal of the same batch, with the
    kernel told that only the peak temperature is differentiated (as the pre-spin solver
    runs it); and the same jvp with the tangents of every output (the kernel's default)."""
    out = {}
    cases = {
        "jvp": ("float32", 512, "jvp", ("peak_temp_c",)),
        "grad": ("float64", 64, "grad", ("peak_temp_c",)),
        "jvp_every_output": ("float32", 512, "jvp", None),
    }
    for name, (precision, n, mode, differentiate) in cases.items():
        out[name] = _derivative(precision, n, mode, max(args.repeats, 3), differentiate)
        print(json.dumps({name: out[name]}), flush=True)
    return out


def jvp_split(args) -> list[dict]:
    """Where the jvp's time goes: primal and jvp of the same 512 float32 rows on the default grid
    and on the tiny grid of :data:`BREAKDOWN_GRIDS` (the mechanics alone), with each device's
    sub-batches of 64 rows (the fixed size before the rule) and of 32 (``cpu_sub_batch``'s for this
    grid: the field and its tangent fit the L2 together); the field's part is the difference of
    the two grids. The eight runs alternate, best of >= 5."""
    grids = {"whole": "default 256 x 16", "mechanics": "tiny 8 x 2 (mechanics)"}
    sizes = (64, 32)
    runs = {}
    for sub_batch in sizes:
        for part, grid in grids.items():
            primal, jvp, params = _compiled_derivative(
                "float32", 512, "jvp", BREAKDOWN_GRIDS[grid], sub_batch
            )
            runs[sub_batch, part, "primal"] = lambda f=primal, p=params: f(p)
            runs[sub_batch, part, "jvp"] = lambda f=jvp, p=params: f(p)
    t = _best_alternated(runs, max(args.repeats, 5))
    rows = []
    for sub_batch in sizes:
        row = {"sub_batch": sub_batch}
        for part in grids:
            row[f"{part}_primal_s"] = round(t[sub_batch, part, "primal"], 3)
            row[f"{part}_jvp_s"] = round(t[sub_batch, part, "jvp"], 3)
        for mode in ("primal", "jvp"):
            field = t[sub_batch, "whole", mode] - t[sub_batch, "mechanics", mode]
            row[f"field_{mode}_s"] = round(field, 3)
        for part in (*grids, "field"):
            row[f"{part}_ratio"] = round(row[f"{part}_jvp_s"] / row[f"{part}_primal_s"], 2)
        rows.append(row)
        print(json.dumps(row), flush=True)
    return rows


def _bandwidth(devices, megabytes: float = 512, repeats: int = 1) -> float:
    """Bytes/s of a float32 scale (read + write) of ``megabytes`` split over the devices, best of
    3: 512 MB measures main memory, 0.5 MB per device the L2 cache (then repeated in a loop)."""
    n = int(megabytes * 2**20 / 4) // len(devices) * len(devices)
    x = jax.device_put(jax.numpy.ones(n, jax.numpy.float32), row_sharding(devices))
    scale = jax.jit(lambda a: jax.lax.fori_loop(0, repeats, lambda _, b: b * 1.0000001, a))
    jax.block_until_ready(scale(x))
    return 2 * x.nbytes * repeats / _best(lambda: scale(x), 3)


def limit(args) -> dict:
    """Machine bandwidth (a 512 MB float32 scale; a 0.5 MB one per device for L2) and FMA rate
    (an unrolled, cache-resident fused multiply-add chain), then the stencil as shares of them."""
    from touchdown.physics import thermal

    used = local_devices(args.devices)
    bandwidth = _bandwidth(used)
    cache_bandwidth = _bandwidth(used, megabytes=0.5 * len(used), repeats=2000)

    # 256 dependent FMAs per element unrolled into one elementwise kernel (8 chains so latency
    # does not bind), on 64 K float32 per device (256 KB, in L2), repeated 20 times
    chains, depth, repeats, width = 8, 32, 20, 64 * 1024
    y = jax.device_put(jax.numpy.ones((len(used) * width,), jax.numpy.float32), row_sharding(used))

    @jax.jit
    def fma(a):
        def body(_, x):
            parts = [x + 1e-3 * i for i in range(chains)]
            for _ in range(depth):
                parts = [p * 0.999999 + 1e-7 for p in parts]
            return sum(parts) * (1.0 / chains)

        return jax.lax.fori_loop(0, repeats, body, a)

    jax.block_until_ready(fma(y))
    fma_s = _best(lambda: fma(y), 3)
    flops = 2 * chains * depth * repeats * y.size / fma_s

    # the stencil alone (update + reported temperature), one of the model's sub-batches per
    # device, 1000 steps, two per loop iteration as in the model
    config = config_of(td.build_table(envelope(1)))
    n_rows = cpu_sub_batch(config, jax.numpy.float32) * len(used)
    table = td.build_table(envelope(n_rows))
    params = params_batch(table, jax.numpy.float32)
    cells = jax.numpy.asarray(
        thermal.depth_cells(config.n_z, config.depth, config.dz0), jax.numpy.float32
    )
    field = jax.numpy.full((n_rows, config.n_z, config.n_theta), 22.0, jax.numpy.float32)
    source = jax.numpy.full((n_rows, config.n_theta), 1e5, jax.numpy.float32)
    steps = 1000

    def one(state, p, s):
        # what the model keeps of a step: the reported temperature's running maximum (the peak)
        # and the surface heat flows' sums (the energies). Dropped, they let XLA fuse the
        # convection into the update, which then recomputes the surface row for every cell
        # (2.2x slower); writing the reported temperature into the field costs a scatter a step
        t, peak, energy = state
        new, heat, convection = thermal.stencil_step(
            t, s, 0 * s, 1 + 0 * s, cells, p, config.dt_thermal
        )
        reported = thermal.reported_temperature(new, cells, p, 2 * np.pi * 0.6223 / config.n_theta)
        peak = jax.numpy.maximum(peak, thermal.column_max(reported))
        return new, peak, energy + jax.numpy.sum(heat - convection)

    peak = jax.numpy.zeros((n_rows,), jax.numpy.float32)
    field, peak, params, source = (
        jax.device_put(a, row_sharding(used)) for a in (field, peak, params, source)
    )
    loop = jax.jit(
        lambda t, m, p, s: jax.lax.fori_loop(
            0, steps, lambda _, x: jax.vmap(one)(x, p, s), (t, m, m), unroll=2
        )
    )
    jax.block_until_ready(loop(field, peak, params, source))
    stencil_s = _best(lambda: loop(field, peak, params, source), 3)
    stencil_rate = steps * field.size / stencil_s
    itemsize = 4
    # per cell and step, as implemented: 2 (face flux) + 1 (net) + 2 (times dt / C, add) flops
    # for the update and 2 for the reported depth mean; bytes: the field read and written once by
    # the fused update and read once more by the depth mean
    flops_per_cell, bytes_per_cell = 7, 3 * itemsize
    out = {
        "bandwidth_gb_s": round(bandwidth / 1e9, 1),
        "l2_bandwidth_gb_s": round(cache_bandwidth / 1e9, 1),
        "fma_gflop_s": round(flops / 1e9, 1),
        "stencil_cell_updates_per_s": float(f"{stencil_rate:.3g}"),
        "stencil_flops_per_cell": flops_per_cell,
        "stencil_bytes_per_cell": bytes_per_cell,
        "arithmetic_intensity_flop_per_byte": round(flops_per_cell / bytes_per_cell, 2),
        "machine_balance_flop_per_byte": round(flops / bandwidth, 1),
        "stencil_share_of_bandwidth": round(stencil_rate * bytes_per_cell / bandwidth, 3),
        "stencil_share_of_l2_bandwidth": round(stencil_rate * bytes_per_cell / cache_bandwidth, 3),
        "stencil_share_of_fma": round(stencil_rate * flops_per_cell / flops, 4),
    }
    print(json.dumps(out), flush=True)
    return out


def scaling(args) -> list[dict]:
    rows = []
    for devices in sorted({1, len(jax.local_devices())}):
        compiled, params, compile_s, _ = _prepared(4096, "float32", devices)
        jax.block_until_ready(compiled(params))
        run_s = _best(lambda c=compiled, p=params: c(p), 1)
        rows.append({"devices": devices, "batch": 4096, "scenarios_per_s": round(4096 / run_s, 1)})
        print(json.dumps(rows[-1]), flush=True)
    return rows


#: grids for the breakdown: the default, a field too small to cost anything (what the mechanics
#: alone cost), and the default with twice the columns or twice the depth cells
BREAKDOWN_GRIDS = {
    "default 256 x 16": {},
    "tiny 8 x 2 (mechanics)": {"numerics.n_theta": 8, "numerics.n_z": 2, "numerics.depth": 1e-4,
                               "thermal.report_depth": 5e-5},
    "512 x 16": {"numerics.n_theta": 512},
    "256 x 32": {"numerics.n_z": 32},
}  # fmt: skip


def breakdown(args) -> list[dict]:
    """Where the time goes: 512 float32 rows on every grid of :data:`BREAKDOWN_GRIDS`."""
    rows = []
    for name, overrides in BREAKDOWN_GRIDS.items():
        compiled, params, _, _ = _prepared(512, "float32", args.devices, overrides=overrides)
        jax.block_until_ready(compiled(params))
        run_s = _best(lambda c=compiled, p=params: c(p), args.repeats)
        rows.append({"grid": name, "scenarios_per_s": round(512 / run_s, 1),
                     "ms_per_row": round(1e3 * run_s / 512, 3)})  # fmt: skip
        print(json.dumps(rows[-1]), flush=True)
    return rows


def sub_batches(args) -> list[dict]:
    """Rows/s of the largest ``--sizes`` batch with each device's rows in sub-batches of each
    ``--sub-batches`` size (``all``: the device's rows in one vmap), per precision, alternating,
    beside the size the kernel picks itself (``cpu_sub_batch`` on a CPU, ``all`` elsewhere):
    the rule, measured on the machine at hand."""
    n = max(int(s) for s in args.sizes.split(","))
    used = local_devices(args.devices)
    table = td.build_table(envelope(n))
    config = config_of(table)
    rows = []
    for precision in args.precisions.split(","):
        dtype = jnp_dtype(precision)
        params = jax.device_put(params_batch(table, dtype), row_sharding(used))
        runs = {}
        for text in args.sub_batches.split(","):
            kernel = batched_kernel(
                config, devices=args.devices, sub_batch=None if text == "all" else int(text)
            )
            compiled = jax.jit(kernel).lower(params).compile()
            jax.block_until_ready(compiled(params))
            runs[text] = lambda c=compiled, p=params: c(p)
        t = _best_alternated(runs, max(args.repeats, 2))
        picked = cpu_sub_batch(config, dtype) if used[0].platform == "cpu" else "all"
        rows.append(
            {
                "precision": precision,
                "batch": n,
                "devices": len(used),
                "picked_sub_batch": picked,
                **{f"rows_per_s_at_{k}": round(n / v, 1) for k, v in t.items()},
            }
        )
        print(json.dumps(rows[-1]), flush=True)
    return rows


def prespin(args) -> dict:
    """The minimum-pre-spin solver on 1024 envelope rows (tolerance 1e-3, t_crit 200 degC, the
    default p_max), per precision: rows/s after a warm-up call of the same batch size (t_crit
    1000 degC: every row safe at zero, so it runs the scan and one jvp; its time, compilation
    included, is reported apart). On the FE-equivalent preset, whose rows need solving: the
    physical wheel's are safe at zero, which would time the scan alone."""
    rows = envelope(1024, seed=3)
    out = {}
    preset = "b747-400-fe"
    for precision in args.precisions.split(","):
        start = time.perf_counter()
        td.min_prespin(rows, t_crit=1000.0, preset=preset, precision=precision)  # compiles
        warmup = time.perf_counter() - start
        start = time.perf_counter()
        solved = td.min_prespin(rows, tolerance=1e-3, preset=preset, precision=precision)
        elapsed = time.perf_counter() - start
        out[precision] = {
            "rows": len(rows),
            "rows_per_s": round(len(rows) / elapsed, 1),
            "compile_and_warmup_s": round(warmup, 1),
            "preset": preset,
            "solved": int((solved["status"] == "solved").sum()),
            "converged": int(solved["converged"].sum()),
            "iterations_mean": round(float(solved["iterations"].mean()), 2),
            "iterations_max": int(solved["iterations"].max()),
        }
        print(json.dumps({"prespin": {precision: out[precision]}}), flush=True)
    return out


def turbine(args) -> dict:
    """The approach phase: spin-ups (diffrax, adaptive, the float32 default tolerance) and the
    sizing solver, 4096 designs (air speed 60-100 m/s x rotor configurations), float32."""
    from touchdown.physics import turbine
    from touchdown.studies import approach

    rng = np.random.default_rng(5)
    n = 4096
    rows = [
        {
            "approach.air_speed": float(u),
            "turbine.blades": int(b),
            "turbine.stages": int(s),
            "turbine.shield": int(h),
            "turbine.height": float(z),
        }
        for u, b, s, h, z in zip(
            rng.uniform(60.0, 100.0, n), rng.integers(2, 4, n), rng.integers(1, 3, n),
            rng.integers(0, 2, n), rng.uniform(0.2, 1.0, n), strict=True,
        )
    ]  # fmt: skip
    table = td.build_table(rows)
    options = td.RunOptions(precision="float32", chunk_size=4096)
    rtol = turbine.default_rtol(np.float32)
    target = np.full(n, 60.0)
    spin = lambda: approach.run_spin(table, target, options, rtol)  # noqa: E731
    size = lambda: approach.size_table(  # noqa: E731
        table, target, options, max_height=2.0, tolerance=1e-4, rtol=rtol
    )
    start = time.perf_counter()
    spun = spin()  # compile
    spin_compile_s = time.perf_counter() - start
    spin_s = _best(spin, args.repeats)
    size()
    size_s = _best(size, args.repeats)
    out = {
        "rows": n,
        "spin_up_compile_and_first_s": round(spin_compile_s, 2),
        "spin_up_rows_per_s": round(n / spin_s, 1),
        "spin_steps_max": int(spun["spin_steps"].max()),
        "sizing_rows_per_s": round(n / size_s, 1),
        "sized_ok": int((size()["status"] == td.Status.SOLVED).sum()),
    }
    print(json.dumps({"turbine": out}), flush=True)
    return out


def design(args) -> dict:
    """What a sweep does before its first simulation, for a 1 000 000-row grid (100 sink rates x
    100 speeds x 100 pre-spins): every row resolved into its parameter table and checked, a block
    at a time (``load_spec`` does this once, ``run_sweep`` again), and the bytes a resolved row
    takes (a block of them is all a sweep holds); and for a 10^8-row grid, the check of its
    blocks and the decoding of one chunk's rows from their case ids."""
    from touchdown.execution import sweep
    from touchdown.execution.sweep import design

    axes = {
        "sink_rate": {"range": [0.5, 5.0, 100]},
        "speed": {"range": [55.0, 95.0, 100]},
        "prespin": {"range": [0.0, 1.0, 100]},
    }
    spec = sweep.SweepSpec("design", "", "", "", blocks=tuple(design._axes(axes, "")))
    tables = design._DesignTables(spec, spec.chunk_size)
    check_s = _best(tables.check, min(args.repeats, 2))
    block = tables.rows(slice(0, tables.block_rows))
    # a 10^8-row grid (100 000 speeds x 1 000 sink rates): longer than the full check, so each
    # axis is checked alone and the first table block resolved; a chunk's rows are decoded
    huge = {"speed": {"range": [50.0, 90.0, 100_000]}, "sink_rate": {"range": [0.5, 5.0, 1000]}}
    long = sweep.SweepSpec("long", "", "", "", blocks=tuple(design._axes(huge, "")))
    long_s = _best(design._DesignTables(long, long.chunk_size).check, min(args.repeats, 2))
    def decode():
        long.design_rows(50_000_000, 50_000_000 + long.chunk_size)

    decode_s = _best(decode, args.repeats)
    out = {
        "rows": spec.rows,
        "check_s": round(check_s, 2),
        "rows_checked_per_s": round(spec.rows / check_s),
        "block_rows": tables.block_rows,
        "table_bytes_per_row": round(block.memory_usage(deep=True).sum() / len(block)),
        "long_rows": long.rows,
        "long_check_s": round(long_s, 3),
        "chunk_decode_ms": round(1e3 * decode_s, 2),
    }
    print(json.dumps({"design": out}), flush=True)
    return out


def _variants(args, n: int, variants, describe) -> list[dict]:
    """The same n envelope rows under each ``(label, overrides)`` of ``variants``, float32, one
    compiled kernel each, best of repeats; ``describe(label, config)`` names a result row."""
    rows = []
    for label, overrides in variants:
        compiled, params, compile_s, config = _prepared(n, "float32", args.devices,
                                                        overrides=overrides)  # fmt: skip
        jax.block_until_ready(compiled(params))
        run_s = _best(lambda c=compiled, p=params: c(p), args.repeats)
        rows.append({**describe(label, config), "batch": n, "compile_s": round(compile_s, 2),
                     "run_s": round(run_s, 4), "scenarios_per_s": round(n / run_s, 1)})  # fmt: skip
        print(json.dumps(rows[-1]), flush=True)
    return rows


def water(args, n: int = 512) -> list[dict]:
    """The same n envelope rows dry (the model without water), wet (2 mm: friction only) and on
    standing water (10 mm: the hydroplaning lift and the film in the patch), one compiled kernel
    each (no row run longer: the rows' horizon is the same)."""
    runways = [(label, {"water_depth": depth})
               for label, depth in (("dry", 0.0), ("wet_2mm", 0.002), ("flooded_10mm", 0.01))]
    return _variants(args, n, runways,
                     lambda label, config: {"runway": label, "water_model": config.water_model})


def bogie(args, n: int = 512) -> list[dict]:
    """The same n envelope rows on one axle and on a bogie's rear axle (the 747-400's two-axle
    truck, ``gear.axle`` 2: the kernel steps the beam with both axles' tyres for one wheel): the
    bogie model's cost per wheel row (a bogie landing is a row per axle)."""
    gears = [("one_axle", {}), ("bogie_rear_axle", {"gear.bogie_model": "on", "gear.axle": 2})]
    return _variants(args, n, gears, lambda label, config: {"gear": label, "axles": config.axles})


def fore_aft(args, n: int = 512) -> list[dict]:
    """The same n envelope rows on a rigid and on an elastic gear (docs/model.md §21): the
    fore-aft mode's cost per row (one horizon: no row run longer)."""
    gears = [(label, {"gear.fore_aft_model": label}) for label in ("rigid", "elastic")]
    return _variants(args, n, gears, lambda label, config: {"fore_aft_model": label})


def decomposition(args, n: int = 512) -> list[dict]:
    """The same n envelope rows with the rubber's decomposition off and on (docs/model.md §22):
    the kinetics' cost per row (one horizon)."""
    models = [(label, {"thermal.decomposition_model": label}) for label in ("off", "arrhenius")]
    return _variants(args, n, models, lambda label, config: {"decomposition_model": label})


def machine_name(device) -> str:
    """A short name of the machine for result files: ``cpu-amd-epyc-2c``, ``gpu-nvidia-h100``."""
    if device.platform != "cpu":
        return f"{device.platform}-" + "-".join(device.device_kind.lower().split()[:3])
    model = ""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                model = line.split(":", 1)[1]
                break
    except OSError:
        pass
    words = [w for w in model.lower().replace("(r)", "").split() if w.isalpha()][:3]
    return "-".join(["cpu", *words, f"{os.cpu_count()}c"])


def main() -> None:
    args = ARGS
    sections = {
        "throughput": throughput,
        "reference": reference,
        "derivatives": derivatives,
        "jvp_split": jvp_split,
        "limit": limit,
        "scaling": scaling,
        "breakdown": breakdown,
        "sub_batches": sub_batches,
        "prespin": prespin,
        "turbine": turbine,
        "design": design,
        "water": water,
        "bogie": bogie,
        "fore_aft": fore_aft,
        "decomposition": decomposition,
    }
    devices = jax.local_devices()
    results = {
        "date": dt.datetime.now(dt.UTC).isoformat(timespec="seconds"),
        "machine": {
            "platform": devices[0].platform,
            "device_kind": devices[0].device_kind,
            "local_devices": len(devices),
            "cpu": platform.processor() or platform.machine(),
            "cores": os.cpu_count(),
            "python": platform.python_version(),
            "jax": jax.__version__,
            "touchdown": td.__version__,
        },
        "command": " ".join(sys.argv),
    }
    print(json.dumps(results["machine"]), flush=True)
    # one file per machine and date; a run of some sections gets its own name, so it never
    # replaces a full run's
    suffix = "" if args.only == ALL_SECTIONS else "-" + args.only.replace(",", "-")
    name = f"{machine_name(devices[0])}-{dt.date.today().isoformat()}{suffix}.json"
    path = Path(args.out or Path(__file__).parent / "results" / name)
    path.parent.mkdir(parents=True, exist_ok=True)
    for name in args.only.split(","):
        results[name] = sections[name](args)
        # rewritten after every section: a run cut off (a time cap, a lost machine) keeps the
        # sections it finished
        path.write_text(json.dumps(results, indent=2) + "\n")
        print(f"wrote {path} ({name})", flush=True)


if __name__ == "__main__":
    main()
