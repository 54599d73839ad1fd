"""The ``touchdown`` command line: a thin shell over :func:`touchdown.simulate`.

Bad input prints one line ``touchdown: error: ...`` naming the parameter, the value and the allowed
range, and exits with status 2 before anything is computed.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
from typing import Any

from touchdown.params import REGISTRY
from touchdown.prespin import P_MAX, check_modes, check_options, min_prespin, solve_modes
from touchdown.scenarios import InputError, check_count, check_name
from touchdown.sensitivity import DEFAULT_METRICS
from touchdown.surfaces import SURFACES

#: CLI list options -> scenario column, with help text (units)
RUN_LISTS = {
    "speed": ("speed", "ground speed at touchdown [m/s] (default 75.6)"),
    "sink_rate": ("sink_rate", "vertical speed at first contact [m/s] (default 2.5)"),
    "prespin": ("prespin", "tread speed before contact / ground speed [-], in [0, 2] (default 0)"),
    "mu": ("mu", "friction coefficient of the constant model [-] (default 0.65)"),
    "surface": ("surface", f"runway surface, one of {', '.join(SURFACES)} (default dry_concrete)"),
    "friction": ("friction.model", "friction model: constant or burckhardt (default constant)"),
}

#: `turbine` list options -> parameter, with help text (units)
TURBINE_LISTS = {
    "air_speed": ("approach.air_speed", "air speed during the approach [m/s] (default 80.7)"),
    "time": ("approach.time", "time from gear extension to touchdown [s] (default 45)"),
    "diameter": ("turbine.diameter", "rotor diameter [m] (default 0.51)"),
    "height": ("turbine.height", "rotor height [m] (default 0.25); leave out to size it"),
    "blades": ("turbine.blades", "blades: 2 or 3 (default 2)"),
    "stages": ("turbine.stages", "stages: 1 or 2 (default 1)"),
    "shield": ("turbine.shield", "upstream shield of the returning blade: yes or no (no)"),
    "overlap": ("turbine.overlap", "bucket overlap ratio in [0, 0.5] (default 0.15)"),
    "speed": ("speed", "ground speed at touchdown [m/s] (default 75.6)"),
    "sink_rate": ("sink_rate", "vertical speed at first contact [m/s] (default 2.5)"),
}

#: columns shown by `turbine --format table`, per mode
TURBINE_COLUMNS = {
    "simulate": ("approach.air_speed", "approach.time", "turbine.diameter", "turbine.height",
                 "turbine.blades", "turbine.stages", "turbine.shield", "omega_final_rad_s",
                 "prespin_final", "time_to_target_s", "cp_mean", "torque_mean_n_m", "status"),
    "size": ("approach.air_speed", "approach.time", "turbine.diameter", "turbine.blades",
             "turbine.stages", "turbine.shield", "target_omega_rad_s", "height_m",
             "omega_final_rad_s", "time_to_target_s", "cp_mean", "torque_mean_n_m", "status"),
    "landing": ("speed", "sink_rate", "turbine.blades", "turbine.stages", "turbine.shield",
                "min_prespin", "target_omega_rad_s", "height_m", "omega_final_rad_s",
                "spin_torque_n_m", "peak_temp_c", "status"),
}  # fmt: skip

#: columns shown by --format table
TABLE_COLUMNS = (
    "speed",
    "sink_rate",
    "prespin",
    "peak_temp_c",
    "peak_surface_temp_c",
    "wear_g",
    "friction_energy_j",
    "full_skid_time_s",
    "skid_time_s",
    "max_omega_rad_s",
    "peak_load_n",
    "status",
)


class _Parser(argparse.ArgumentParser):
    def error(self, message: str):  # one line, exit 2, like InputError
        self.exit(2, f"touchdown: error: {message} (see `{self.prog} --help`)\n")


def _value(text: str) -> Any:
    try:
        number = float(text)
    except ValueError:
        return text
    return number


def _split(option: str, text: str) -> list[Any]:
    items = [t.strip() for t in text.split(",")]
    if any(t == "" for t in items):
        raise InputError(f"--{option} = {text!r} has an empty item: give comma-separated values")
    return [_value(t) for t in items]


def zip_columns(columns: dict[str, list[Any]]) -> list[dict[str, Any]]:
    """Zip equal-length lists into rows; single values broadcast."""
    lengths = {len(v) for v in columns.values() if len(v) > 1}
    if len(lengths) > 1:
        detail = ", ".join(f"{k} has {len(v)}" for k, v in columns.items() if len(v) > 1)
        raise InputError(f"list lengths differ ({detail}): give lists of one length, or one value")
    n = lengths.pop() if lengths else 1
    return [{k: (v[i] if len(v) > 1 else v[0]) for k, v in columns.items()} for i in range(n)]


def _settings(items: list[str]) -> dict[str, list[Any]]:
    out: dict[str, list[Any]] = {}
    for item in items or []:
        name, sep, text = item.partition("=")
        name = name.strip()
        if not sep or not name:
            raise InputError(f"--set {item!r} is not NAME=VALUE: e.g. --set tyre.inertia=100")
        check_name(name, "--set: ")
        out[name] = _split(f"set {name}", text)
    return out


def _add_common(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--set",
        action="append",
        metavar="NAME=VALUE",
        dest="settings",
        help="set any parameter by dotted name (e.g. tyre.inertia=100, numerics.dt=5e-6); a "
        "comma-separated VALUE list is zipped with the other lists; repeatable",
    )
    p.add_argument("--preset", default="default", help="named parameter preset (default: default)")
    p.add_argument("--params", metavar="FILE", help="TOML parameter file applied on the preset")
    p.add_argument(
        "--precision",
        choices=("float32", "float64"),
        default="float32",
        help="floating-point precision of the run (default float32)",
    )
    _add_devices(p)
    p.add_argument(
        "--format",
        choices=("table", "json", "csv"),
        default="table",
        dest="fmt",
        help="output format: an aligned table, JSON (a list of row objects, NaN as null) or CSV",
    )


def _add_devices(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--devices",
        type=int,
        metavar="N",
        help="local devices that share each batch (default: all; on a CPU, one per core)",
    )


def start_devices(requested: int | None) -> None:
    """Before JAX starts: give the CPU backend one device per core (or ``requested``), so that
    a batch is split over every core, and let it compile the mechanical sub-step loop whole
    (:func:`~touchdown.batch.compile_small_loops_whole`). Does nothing once JAX has started
    (e.g. under pytest)."""
    import jax

    from touchdown.batch import compile_small_loops_whole

    if requested is not None and requested < 1:
        raise InputError(f"--devices = {requested}: must be >= 1")
    cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count()
    try:
        jax.config.update("jax_num_cpu_devices", max(requested or 1, cores or 1))
    except RuntimeError:  # JAX already started: keep its devices; `devices` is checked later
        return
    compile_small_loops_whole()


def _add_dataset_options(p: argparse.ArgumentParser) -> None:
    """Options of every command that writes a chunked dataset (after --out)."""
    p.add_argument("--resume", action="store_true", help="rerun only missing chunks")
    p.add_argument("--shard", metavar="I/N", help="run chunks k with k %% N == I (0 <= I < N) only")
    p.add_argument("--chunk-size", type=int, help="rows per chunk (default: the spec's, 1024)")
    p.add_argument("--quiet", action="store_true", help="no progress bar")


def _add_sweep_options(p: argparse.ArgumentParser) -> None:
    p.add_argument("--out", required=True, metavar="DIR", help="output directory")
    _add_dataset_options(p)
    p.add_argument(
        "--precision", choices=("float32", "float64"), help="override the spec's precision"
    )
    p.add_argument("--preset", default="default", help="named parameter preset")
    p.add_argument("--params", metavar="FILE", help="TOML parameter file on the preset")
    _add_devices(p)


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(
        prog="touchdown",
        description="Aircraft main-gear touchdown: wheel spin-up, tread temperature and wear. "
        "SI units; temperatures in degC.",
    )
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)
    run = sub.add_parser(
        "run",
        help="simulate scenarios given on the command line",
        description="Simulate one wheel from first contact to numerics.t_end. Each list option "
        "takes comma-separated values; equal-length lists are zipped, a single value is "
        "broadcast.",
    )
    for option, (_, text) in RUN_LISTS.items():
        run.add_argument(f"--{option.replace('_', '-')}", dest=option, metavar="LIST", help=text)
    _add_common(run)
    run.add_argument(
        "--per-aircraft",
        action="store_true",
        help="add aircraft_* totals: per-wheel values x gear.main_wheels (16)",
    )
    sweep = sub.add_parser(
        "sweep",
        help="run a sweep file into a parquet dataset (no SPEC: the embedded 747 envelope)",
        description="Run every row of a sweep definition (sweeps/*.toml) in chunks, writing "
        "DIR/part-NNNNN.parquet per chunk (atomically) and DIR/_manifest.json.",
    )
    sweep.add_argument("spec", nargs="?", help="sweep TOML file (default: the embedded default)")
    _add_sweep_options(sweep)
    sweep.add_argument(
        "--history",
        metavar="CASE_IDS",
        help="comma-separated case ids whose time histories are also written to "
        "DIR/_history/case-NNNNNN.parquet",
    )
    sweep.add_argument("--csv", action="store_true", help="also write one CSV of the whole table")
    sens = sub.add_parser(
        "sensitivity",
        help="Sobol indices of metrics over a sweep's [sample] inputs (SALib, Saltelli design)",
        description="Run the Saltelli rows for the [sample] bounds of SPEC (count = base size N, "
        "a power of two; N x (inputs + 2) rows) as a sweep into DIR, then write first-order and "
        "total Sobol indices with 95%% bootstrap intervals to DIR/_sobol.csv and print them.",
    )
    sens.add_argument("spec", help="sweep TOML file with a [sample] block and no other axes")
    _add_sweep_options(sens)
    sens.add_argument(
        "--metrics",
        default=",".join(DEFAULT_METRICS),
        metavar="LIST",
        help=f"comma-separated metrics (default {','.join(DEFAULT_METRICS)})",
    )
    sens.add_argument("--format", choices=("table", "json", "csv"), default="table", dest="fmt")
    rig = sub.add_parser(
        "rig",
        help="laboratory rig: a tyre sliding at constant load and speed (locked or held slip)",
        description="Press the tyre on a surface moving at --speed with a constant --load, the "
        "wheel locked (--slip 1) or held at a slip ratio, for --distance metres or --time "
        "seconds (rounded up to whole thermal steps), and report the thermal and wear metrics. "
        "List options are zipped like `run`.",
    )
    rig.add_argument("--load", metavar="LIST", help="vertical load [N] (default 1e5)")
    rig.add_argument("--speed", metavar="LIST", help="sliding surface speed [m/s] (default 75.6)")
    rig.add_argument("--slip", metavar="LIST", help="held slip ratio, 1 = locked (default 1)")
    rig.add_argument("--mu", metavar="LIST", help="friction coefficient (default 0.65)")
    length = rig.add_mutually_exclusive_group(required=True)
    length.add_argument("--distance", type=float, metavar="M", help="sliding distance [m]")
    length.add_argument("--time", type=float, metavar="S", help="test time [s]")
    _add_common(rig)
    pre = sub.add_parser(
        "prespin",
        help="minimum pre-spin that keeps the peak tread temperature <= --t-crit",
        description="For every landing, the smallest pre-spin fraction in [0, --p-max] whose peak "
        "reported tread temperature stays at or below --t-crit (coarse scan, then safeguarded "
        "Newton with forward-mode derivatives). With --out: every row of SPEC (default: the "
        "embedded prespin_map.toml) into a parquet dataset like `sweep`; else the rows given by "
        "the list options, printed.",
    )
    pre.add_argument("spec", nargs="?", help="sweep TOML file (with --out)")
    pre.add_argument("--out", metavar="DIR", help="write a parquet dataset (sweep mode)")
    _add_dataset_options(pre)
    for option in ("speed", "sink_rate", "mu", "surface", "friction"):
        pre.add_argument(
            f"--{option.replace('_', '-')}", dest=option, metavar="LIST", help=RUN_LISTS[option][1]
        )
    pre.add_argument(
        "--t-crit", type=float, default=200.0, help="critical temperature [degC] (default 200)"
    )
    pre.add_argument(
        "--p-max", type=float, default=P_MAX, help=f"largest pre-spin (default {P_MAX:g})"
    )
    pre.add_argument("--tolerance", type=float, default=1e-3, help="on the pre-spin (1e-3)")
    pre.add_argument(
        "--modes",
        metavar="LIST",
        help="tyre.prespin_mode values side by side, e.g. whole,rim_only (default: the preset's)",
    )
    _add_common(pre)
    tur = sub.add_parser(
        "turbine",
        help="approach phase: a Savonius rotor on the rim spinning the wheel up before touchdown",
        description="Spin the wheel up during the approach with a drag rotor on the rim "
        "(docs/approach.md). With --height: simulate those rotors. Without it, --target-omega "
        "or --target-prespin sizes the smallest rotor height reaching the target within --time; "
        "--target-prespin min takes each landing's minimum pre-spin as the target and checks "
        "the touchdown with the rotor's torque still on. List options are zipped like `run`. "
        "With SPEC --out DIR: every row of a sweep file into a parquet dataset like `sweep`.",
    )
    tur.add_argument("spec", nargs="?", help="sweep TOML file (with --out)")
    tur.add_argument("--out", metavar="DIR", help="write a parquet dataset (sweep mode)")
    _add_dataset_options(tur)
    for option, (_, text) in TURBINE_LISTS.items():
        tur.add_argument(f"--{option.replace('_', '-')}", dest=option, metavar="LIST", help=text)
    tur.add_argument("--target-omega", metavar="LIST", help="target wheel speed [rad/s]")
    tur.add_argument(
        "--target-prespin",
        metavar="LIST",
        help="target pre-spin fraction of --speed, or `min`: the landing's minimum pre-spin",
    )
    tur.add_argument("--t-crit", type=float, default=200.0, help="with min: [degC] (200)")
    tur.add_argument(
        "--p-max", type=float, default=P_MAX, help=f"with min: largest pre-spin ({P_MAX:g})"
    )
    tur.add_argument("--max-height", type=float, default=2.0, help="tallest rotor [m] (2)")
    tur.add_argument("--tolerance", type=float, default=1e-4, help="on the height [m] (1e-4)")
    tur.add_argument(
        "--steps", type=int, default=225,
        help="RK4 steps over --time of each row's first run (225); it runs again at twice the "
        "steps, and again while the last two runs differ (docs/approach.md)",
    )  # fmt: skip
    _add_common(tur)
    cal = sub.add_parser(
        "calibrate",
        help="fit parameters to reference results (optax L-BFGS through the simulator)",
        description="Fit --fit parameters, each in its physical range, so that the model matches "
        "the metric columns of REFERENCE.csv; residuals are scaled by each metric's target band. "
        "Prints one line per iteration and the side-by-side table; writes the fitted values and "
        "a [meta] record of the fit to --out.",
    )
    cal.add_argument("reference", help="reference CSV (columns: inputs, parameters, metrics)")
    cal.add_argument("--fit", required=True, metavar="LIST", help="dotted names to fit")
    cal.add_argument("--out", required=True, metavar="PARAMS.toml", help="parameter file to write")
    cal.add_argument("--metrics", metavar="LIST", help="metrics to match (default: the targets)")
    cal.add_argument("--weights", metavar="NAME=W,...", help="metric weights (default 1)")
    cal.add_argument(
        "--band-weight",
        type=float,
        default=0.0,
        help="weight of a penalty on residuals beyond 0.9 of their target band (default 0)",
    )
    cal.add_argument("--bounds", metavar="NAME=LO:HI,...", help="ranges for the fitted names")
    cal.add_argument("--start", metavar="NAME=VALUE,...", help="initial values")
    cal.add_argument("--max-iter", type=int, default=60, help="L-BFGS iterations (default 60)")
    cal.add_argument(
        "--set",
        action="append",
        metavar="NAME=VALUE",
        dest="settings",
        help="fixed setting for every row (e.g. tyre.wheel_model=ring); repeatable",
    )
    cal.add_argument("--preset", default="default", help="parameter preset to start from")
    cal.add_argument("--params", metavar="FILE", help="TOML parameter file on the preset")
    cal.add_argument("--format", choices=("table", "json", "csv"), default="table", dest="fmt")
    val = sub.add_parser(
        "validate",
        help="model against reference results, side by side",
        description="Simulate the rows of REFERENCE.csv (default: the thesis reference cases "
        "shipped with the package) and print, for every metric column, the reference, the model, "
        "the error and the relative error.",
    )
    val.add_argument("reference", nargs="?", help="reference CSV (default: the thesis rows)")
    val.add_argument(
        "--set",
        action="append",
        metavar="NAME=VALUE",
        dest="settings",
        help="setting for every row; repeatable",
    )
    val.add_argument("--preset", default="default", help="parameter preset")
    val.add_argument("--params", metavar="FILE", help="TOML parameter file on the preset")
    val.add_argument("--format", choices=("table", "json", "csv"), default="table", dest="fmt")
    plot = sub.add_parser(
        "plot",
        help="figures (PNG and SVG) of a sweep or pre-spin dataset",
        description="Heat maps of peak temperature and wear over two inputs (others averaged, "
        "and named in the title) with the 200 degC contour and the peak-temperature "
        "distribution, or the minimum pre-spin map of a `touchdown prespin` dataset (the "
        "largest over other inputs). --where plots one slice. Rows that are not ok are left "
        "out and counted.",
    )
    plot.add_argument("directory", help="dataset directory (part-*.parquet)")
    plot.add_argument("--out", required=True, metavar="FIGDIR", help="folder for the figures")
    plot.add_argument("--x", help="input on the x axis (default: the most varied)")
    plot.add_argument("--y", help="input on the y axis (default: the second most varied)")
    plot.add_argument(
        "--where",
        action="append",
        default=[],
        metavar="NAME=VALUE",
        help="plot only the rows with this value (repeatable), e.g. prespin=0 for the static "
        "wheel of the default sweep",
    )
    params = sub.add_parser("params", help="list every parameter with unit, default and range")
    params.add_argument(
        "--format",
        choices=("table", "json", "markdown"),
        default="table",
        dest="fmt",
        help="markdown: the table of docs/model.md",
    )
    return parser


def emit(frame, fmt: str, columns=None) -> str:
    """Render a results DataFrame as table, JSON (NaN -> null) or CSV."""
    if fmt == "json":
        records = frame.to_dict(orient="records")
        clean = [{k: _json_value(v) for k, v in r.items()} for r in records]
        return json.dumps(clean, indent=2)
    if fmt == "csv":
        return frame.to_csv(index=False)
    shown = frame[[c for c in (columns or frame.columns) if c in frame.columns]]
    return shown.to_string(index=False, float_format=lambda x: f"{x:.4g}")


def _json_value(value: Any) -> Any:
    if hasattr(value, "item"):
        value = value.item()
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def _run(args) -> str:
    columns: dict[str, list[Any]] = {}
    for option, (name, _) in RUN_LISTS.items():
        text = getattr(args, option)
        if text is not None:
            columns[name] = _split(option.replace("_", "-"), text)
    columns.update(_settings(args.settings))
    rows = zip_columns(columns) if columns else [{}]
    if args.precision == "float64":
        import jax

        jax.config.update("jax_enable_x64", True)
    from touchdown.batch import simulate

    frame = simulate(
        rows,
        preset=args.preset,
        params=args.params,
        precision=args.precision,
        per_aircraft=args.per_aircraft,
        devices=args.devices,
    )
    extra = [c for c in frame.columns if c.startswith("aircraft_")]
    return emit(frame, args.fmt, list(TABLE_COLUMNS) + extra)


def _sweep_options(args, spec) -> dict[str, Any]:
    """The run_sweep options of every command that writes a dataset, checked."""
    from touchdown.sweep import parse_shard

    if args.chunk_size is not None and args.chunk_size < 1:
        raise InputError(f"--chunk-size = {args.chunk_size}: must be >= 1")
    if (args.precision or spec.precision) == "float64":
        import jax

        jax.config.update("jax_enable_x64", True)
    return {
        "resume": args.resume,
        "shard": parse_shard(args.shard),
        "chunk_size": args.chunk_size,
        "precision": args.precision,
        "preset": args.preset,
        "params": args.params,
        "quiet": args.quiet,
        "devices": args.devices,
    }


def _sweep(args) -> str:
    from touchdown.sweep import load_spec, run_sweep

    spec = load_spec(args.spec)
    options = _sweep_options(args, spec)
    history = _case_ids(args.history)
    manifest = run_sweep(spec, args.out, csv=args.csv, history=history, **options)
    return json.dumps(manifest, indent=2)


def _sensitivity(args) -> str:
    from touchdown.sensitivity import run_sensitivity
    from touchdown.sweep import load_spec

    spec = load_spec(args.spec)
    metrics = [m.strip() for m in args.metrics.split(",")]
    indices, manifest = run_sensitivity(
        spec, args.out, metrics=metrics, **_sweep_options(args, spec)
    )
    if indices.empty:
        return manifest["sobol"]
    return emit(indices, args.fmt)


def _case_ids(text: str | None) -> tuple[int, ...]:
    if text is None:
        return ()
    ids = _split("history", text)
    if not all(isinstance(i, float) and i.is_integer() for i in ids):
        raise InputError(f"--history = {text!r}: must be comma-separated integer case ids")
    return tuple(int(i) for i in ids)


#: columns shown by `rig --format table`
RIG_COLUMNS = (
    "rig.load",
    "speed",
    "rig.slip",
    "rig_time_s",
    "rig_distance_m",
    "peak_temp_c",
    "peak_surface_temp_c",
    "friction_energy_j",
    "tread_energy_j",
    "wear_g",
    "status",
)


def _rig(args) -> str:
    from touchdown.rig import simulate_rig

    columns: dict[str, list[Any]] = {}
    for option, name in (("load", "rig.load"), ("speed", "speed"), ("slip", "rig.slip")):
        text = getattr(args, option)
        if text is not None:
            columns[name] = _split(option, text)
    if args.mu is not None:
        columns["mu"] = _split("mu", args.mu)
    columns.update(_settings(args.settings))
    rows = zip_columns(columns) if columns else [{}]
    for row in rows:  # show the rig's load and slip even when left at their defaults
        row.setdefault("rig.load", REGISTRY["rig.load"][2].default)
        row.setdefault("rig.slip", REGISTRY["rig.slip"][2].default)
    if args.precision == "float64":
        import jax

        jax.config.update("jax_enable_x64", True)
    frame = simulate_rig(
        rows,
        distance=args.distance,
        time=args.time,
        preset=args.preset,
        params=args.params,
        precision=args.precision,
        devices=args.devices,
    )
    return emit(frame, args.fmt, RIG_COLUMNS)


def _pairs(option: str, text: str | None) -> dict[str, str]:
    out = {}
    for item in [] if text is None else text.split(","):
        name, sep, value = item.partition("=")
        if not sep or not name.strip() or not value.strip():
            raise InputError(f"--{option} item {item!r} is not NAME=VALUE")
        out[name.strip()] = value.strip()
    return out


def _number(option: str, name: str, text: str) -> float:
    try:
        return float(text)
    except ValueError:
        raise InputError(f"--{option} {name}={text!r} is not a number") from None


def _fixed(settings) -> dict[str, Any]:
    values = _settings(settings)
    for name, items in values.items():
        if len(items) != 1:
            raise InputError(f"--set {name}: one value for every row here, not a list")
    return {name: items[0] for name, items in values.items()}


def _validate(args) -> str:
    from touchdown.calibrate import validate

    table = validate(
        args.reference,
        preset=args.preset,
        params=args.params,
        overrides=_fixed(args.settings),
        precision=None,
    )
    return _side_by_side(table, args.fmt)


def _side_by_side(table, fmt: str) -> str:
    if fmt != "table":
        return emit(table, fmt)
    metrics = [c[: -len("_ref")] for c in table.columns if c.endswith("_ref")]
    rows = []
    for _, row in table.iterrows():
        for m in metrics:
            rows.append(
                {
                    "case": row["case"],
                    "metric": m,
                    "reference": row[f"{m}_ref"],
                    "model": row[f"{m}_model"],
                    "error": row[f"{m}_error"],
                    "rel_error": row[f"{m}_rel_error"],
                }
            )
    import pandas as pd

    return emit(pd.DataFrame(rows), "table")


def _calibrate(args) -> str:
    from touchdown.calibrate import calibrate

    weights = {k: _number("weights", k, v) for k, v in _pairs("weights", args.weights).items()}
    start = {k: _number("start", k, v) for k, v in _pairs("start", args.start).items()}
    bounds = {}
    for name, text in _pairs("bounds", args.bounds).items():
        lo, sep, hi = text.partition(":")
        if not sep:
            raise InputError(f"--bounds {name}={text!r} is not LO:HI")
        bounds[name] = (_number("bounds", name, lo), _number("bounds", name, hi))
    if args.max_iter < 1:
        raise InputError(f"--max-iter = {args.max_iter}: must be >= 1")
    result = calibrate(
        args.reference,
        [n.strip() for n in args.fit.split(",")],
        metrics=None if args.metrics is None else [m.strip() for m in args.metrics.split(",")],
        weights=weights,
        band_weight=args.band_weight,
        bounds=bounds,
        start=start,
        preset=args.preset,
        params=args.params,
        overrides=_fixed(args.settings),
        max_iter=args.max_iter,
        progress=lambda line: print(line, file=sys.stderr, flush=True),
    )
    import shlex
    from pathlib import Path

    if not all(math.isfinite(v) for v in (result.loss, *result.values.values())):
        shown = ", ".join(f"{k} = {v:g}" for k, v in result.values.items())
        raise InputError(
            f"the fit diverged (loss {result.loss:g} after {result.iterations} iterations: "
            f"{shown}): {args.out} not written; try other --start, --bounds or --weights"
        )
    command = shlex.join(["touchdown", *args.argv])
    Path(args.out).write_text(result.parameter_file(args.preset, command=command))
    print(
        f"wrote {args.out}: loss {result.loss:.4g} after {result.iterations} iterations"
        + ("" if result.converged else " (not converged)"),
        file=sys.stderr,
    )
    return _side_by_side(result.table, args.fmt)


PRESPIN_COLUMNS = (
    "tyre.prespin_mode",
    "speed",
    "sink_rate",
    "t_crit_c",
    "min_prespin",
    "omega0_at_min_rad_s",
    "peak_temp_at_min_c",
    "iterations",
    "status",
)


def _prespin(args) -> str:
    modes = None if args.modes is None else tuple(m.strip() for m in args.modes.split(","))
    check_modes(modes, "--modes")
    options = {"t_crit": args.t_crit, "p_max": args.p_max, "tolerance": args.tolerance}
    if args.precision == "float64":
        import jax

        jax.config.update("jax_enable_x64", True)
    if args.out is None:
        if args.spec is not None:
            raise InputError("a SPEC file needs --out DIR (the dataset to write)")
        columns: dict[str, list[Any]] = {}
        for option in ("speed", "sink_rate", "mu", "surface", "friction"):
            text = getattr(args, option)
            if text is not None:
                columns[RUN_LISTS[option][0]] = _split(option.replace("_", "-"), text)
        columns.update(_settings(args.settings))
        rows = zip_columns(columns) if columns else [{}]
        frame = min_prespin(
            rows, prespin_modes=modes, preset=args.preset, params=args.params,
            precision=args.precision, devices=args.devices, **options,
        )  # fmt: skip
        return emit(frame, args.fmt, PRESPIN_COLUMNS)
    from touchdown.sweep import default_spec_path, load_spec

    if args.settings:
        raise InputError("--set applies to command-line rows; in sweep mode put it in [fixed]")
    spec = load_spec(args.spec or default_spec_path("prespin_map"))
    if "prespin" in spec.design().columns:
        raise InputError(f"{spec.source}: remove the prespin axis: it is what the solver finds")
    check_options(**options)  # before any work

    def evaluate(chunk, skip, dtype):
        del skip  # the solver marks thermally unstable rows itself
        return solve_modes(
            chunk, modes, n_scan=6, max_iter=30, dtype=dtype, chunk_size=len(chunk),
            devices=args.devices, **options,
        )  # fmt: skip

    return _solver_dataset(
        args, spec, evaluate, f"min_prespin {json.dumps({**options, 'modes': modes})}"
    )


def _solver_dataset(args, spec, evaluate, kind: str) -> str:
    """Run ``evaluate`` over the rows of ``spec`` into the dataset ``args.out`` (the sweep mode
    of `prespin` and `turbine`); returns the manifest as JSON."""
    from touchdown.sweep import run_sweep

    options = _sweep_options(args, spec)
    manifest = run_sweep(spec, args.out, evaluate=evaluate, kind=kind, **options)
    return json.dumps(manifest, indent=2)


def _shield(values: list[Any]) -> list[float]:
    out = []
    for value in values:
        if value not in ("yes", "no"):
            raise InputError(f"--shield = {value!r} is not allowed: must be yes or no")
        out.append(1.0 if value == "yes" else 0.0)
    return out


def _turbine_mode(args) -> tuple[str, Any, Any]:
    """(mode, target_omega, target_prespin) from the target options and --height."""
    if args.target_omega is not None and args.target_prespin is not None:
        raise InputError("give --target-omega or --target-prespin, not both")
    omega = None if args.target_omega is None else _split("target-omega", args.target_omega)
    prespin = None if args.target_prespin is None else _split("target-prespin", args.target_prespin)
    if prespin == ["min"]:
        if args.height is not None:
            raise InputError("--target-prespin min sizes the rotor: leave out --height")
        return "landing", None, None
    if prespin is not None and "min" in prespin:
        raise InputError("--target-prespin min cannot be mixed with numbers")
    sizing = (omega is not None or prespin is not None) and args.height is None
    return ("size" if sizing else "simulate"), omega, prespin


def _turbine(args) -> str:
    from touchdown import approach

    mode, omega, prespin = _turbine_mode(args)
    if args.precision == "float64":
        import jax

        jax.config.update("jax_enable_x64", True)
    if mode == "landing":
        check_options(args.t_crit, args.p_max, 1e-3)
    approach.check_sizing(args.max_height, args.tolerance)
    check_count("--steps", args.steps, 10, 100_000)

    def evaluate(table, dtype):
        if mode == "landing":
            return approach.landing_frame(
                table, dtype=dtype, t_crit=args.t_crit, p_max=args.p_max, prespin_tolerance=1e-3,
                max_height=args.max_height, height_tolerance=args.tolerance,
                n_steps=args.steps, chunk_size=1024, devices=args.devices,
            )  # fmt: skip
        target = approach.targets(table, table.attrs.get("target_omega"),
                                  table.attrs.get("target_prespin"))  # fmt: skip
        if mode == "size":
            return approach.size_frame(
                table, target, dtype=dtype, max_height=args.max_height,
                tolerance=args.tolerance, n_steps=args.steps, n_scan=8, max_iter=40,
            )  # fmt: skip
        return approach.spin_frame(table, target, dtype=dtype, n_steps=args.steps)

    if args.out is None:
        if args.spec is not None:
            raise InputError("a SPEC file needs --out DIR (the dataset to write)")
        columns: dict[str, list[Any]] = {}
        for option, (name, _) in TURBINE_LISTS.items():
            text = getattr(args, option)
            if text is not None:
                values = _split(option.replace("_", "-"), text)
                columns[name] = _shield(values) if option == "shield" else values
        for key, values in (("target_omega", omega), ("target_prespin", prespin)):
            if values is not None:
                columns[key] = values
        columns.update(_settings(args.settings))
        rows = zip_columns(columns) if columns else [{}]
        targets = {k: [r.pop(k) for r in rows] for k in ("target_omega", "target_prespin")
                   if k in columns}  # fmt: skip
        import numpy as np

        from touchdown.batch import resolve_dtype
        from touchdown.scenarios import build_table

        dtype = np.dtype(resolve_dtype(args.precision))
        table = build_table(rows, preset=args.preset, params=args.params)
        table.attrs.update(targets)
        return emit(evaluate(table, dtype), args.fmt, TURBINE_COLUMNS[mode])
    from touchdown.sweep import load_spec

    if args.settings:
        raise InputError("--set applies to command-line rows; in sweep mode put it in [fixed]")
    given = [o for o in TURBINE_LISTS if getattr(args, o) is not None]
    if given:
        raise InputError(f"--{given[0].replace('_', '-')}: in sweep mode the rows come from SPEC")
    if args.spec is None:
        raise InputError("sweep mode needs a SPEC file (e.g. sweeps/turbine.toml)")
    spec = load_spec(args.spec)
    if "turbine.height" in spec.design().columns:  # the file gives heights: simulate them
        if mode == "landing":
            raise InputError(f"{spec.source}: --target-prespin min sizes the rotor: remove the "
                             "turbine.height axis")  # fmt: skip
        mode = "simulate"
    for values, name in ((omega, "target-omega"), (prespin, "target-prespin")):
        if values is not None and len(values) != 1:
            raise InputError(f"--{name}: one value in sweep mode (the rows come from SPEC)")

    def evaluate_chunk(chunk, skip, dtype):
        del skip  # the touchdown check marks thermally unstable rows itself
        chunk.attrs = {
            **chunk.attrs,
            "target_omega": None if omega is None else omega[0],
            "target_prespin": None if prespin is None else prespin[0],
        }
        return evaluate(chunk, dtype)

    options = {"mode": mode, "target_omega": omega, "target_prespin": prespin,
               "t_crit": args.t_crit, "p_max": args.p_max, "max_height": args.max_height,
               "tolerance": args.tolerance, "steps": args.steps}  # fmt: skip
    return _solver_dataset(args, spec, evaluate_chunk, f"turbine {json.dumps(options)}")


def _where(items: list[str]) -> dict[str, str]:
    where = {}
    for item in items:
        name, sep, value = item.partition("=")
        if not sep or not name.strip():
            raise InputError(f"--where {item!r}: must be NAME=VALUE, e.g. prespin=0")
        where[name.strip()] = value.strip()
    return where


def _plot(args) -> str:
    from pathlib import Path

    from touchdown.plot import plot_dataset

    if not Path(args.directory).is_dir():
        raise InputError(f"directory {args.directory!r} does not exist")
    try:
        written, left_out = plot_dataset(
            args.directory, args.out, args.x, args.y, _where(args.where)
        )
    except (ValueError, KeyError) as err:
        raise InputError(str(err)) from None
    lines = [f"wrote {p}" for p in written]
    lines.append(f"left out {left_out} rows that are not ok (their status column says why)")
    return "\n".join(lines)


def _params(args) -> str:
    rows = []
    for name, (_, _, spec) in REGISTRY.items():
        rows.append(
            {
                "name": name,
                "default": spec.default,
                "unit": spec.unit,
                "allowed": spec.range_text(),
                "static": spec.static,
                "description": spec.doc,
            }
        )
    if args.fmt == "json":
        return json.dumps(rows, indent=2)
    if args.fmt == "markdown":
        lines = [
            "| dotted name | default | unit | allowed | static | meaning |",
            "|---|---|---|---|---|---|",
        ]
        for r in rows:
            unit = "" if r["unit"] in ("", "-") else r["unit"]
            static = "yes" if r["static"] else ""
            lines.append(
                f"| `{r['name']}` | {r['default']} | {unit} | {r['allowed']} | {static} "
                f"| {r['description']} |"
            )
        return "\n".join(lines)
    import pandas as pd

    return pd.DataFrame(rows).to_string(index=False)


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    args.argv = list(sys.argv[1:] if argv is None else argv)  # recorded by `calibrate`
    try:
        if hasattr(args, "devices"):
            start_devices(args.devices)
        commands = {
            "run": _run,
            "sweep": _sweep,
            "sensitivity": _sensitivity,
            "rig": _rig,
            "prespin": _prespin,
            "turbine": _turbine,
            "calibrate": _calibrate,
            "validate": _validate,
            "plot": _plot,
            "params": _params,
        }
        text = commands[args.command](args)
    except InputError as err:
        print(f"touchdown: error: {err}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:  # Ctrl-C: one line, not a traceback out of JAX
        print(f"touchdown: interrupted{_interrupted_hint(args)}", file=sys.stderr)
        return 130  # the shell's status for a process stopped by SIGINT
    print(text)
    return 0


def _interrupted_hint(args) -> str:
    """What an interrupted command leaves, and how to continue: a dataset command's whole parts
    (--resume), a calibration's last printed values (--start)."""
    if args.command == "calibrate":
        return (
            f"; {args.out} not written: the last iteration line above holds the values reached, "
            "and --start NAME=VALUE,... goes on from them"
        )
    if not (hasattr(args, "resume") and getattr(args, "out", None)):
        return ""
    from pathlib import Path

    parts = len(list(Path(args.out).glob("part-*.parquet")))
    return (
        f"; {parts} whole part(s) are in {args.out}: rerun the same command with --resume "
        "to run only the rest"
    )


if __name__ == "__main__":
    sys.exit(main())
