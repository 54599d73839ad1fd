"""The ``touchdown`` command line: argument parsing and output formatting over library calls that a
notebook can make too.

Bad input prints one line ``touchdown: error: ...`` naming the parameter, the value and the allowed
range, and exits with status 2 before anything is computed. Values inside their range but outside
any aircraft's envelope print one ``touchdown: warning: ...`` line each (``--quiet``: none).
"""

from __future__ import annotations

import argparse
import json
import math
import shlex
import sys
import warnings
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from touchdown.core.errors import (
    DamagedPartWarning,
    IgnoredInputWarning,
    ImplausibleInputWarning,
    InputError,
)
from touchdown.core.params import INPUT_NAMES, REGISTRY
from touchdown.execution import runtime
from touchdown.execution._progress import progress_bar
from touchdown.execution.batch import simulate
from touchdown.execution.options import RunOptions
from touchdown.execution.store import Folder
from touchdown.execution.sweep import (
    PARTS,
    default_spec_path,
    load_spec,
    merge_dataset,
    parse_shard,
    run_sweep,
)
from touchdown.inputs import aircraft as library
from touchdown.inputs.aircraft import DEFAULT_AIRCRAFT
from touchdown.inputs.scenarios import build_table, check_name, load_preset
from touchdown.inputs.surfaces import SURFACES
from touchdown.interfaces.plot import plot_dataset
from touchdown.studies.approach import TurbineJob
from touchdown.studies.calibrate import calibrate, read_reference, validate
from touchdown.studies.prespin import P_MAX, MinPrespin, check_modes, min_prespin
from touchdown.studies.rig import simulate_rig
from touchdown.studies.sensitivity import DEFAULT_METRICS, run_sensitivity

#: CLI list options -> scenario column, with help text (units)
RUN_LISTS = {
    "speed": ("speed", "ground speed at touchdown [m/s] (default 75.6)"),
    "sink_rate": ("sink_rate", "vertical speed at first contact [m/s] (default 2.5)"),
    "prespin": ("prespin", "tread speed before contact / ground speed [-], in [0, 2] (default 0)"),
    "mu": ("mu", "friction coefficient of the constant model [-] (default 0.65)"),
    "surface": ("surface", f"runway surface, one of {', '.join(SURFACES)} (default dry_concrete)"),
    "friction": ("friction.model", "friction model: constant or burckhardt (default constant)"),
    "water_depth": ("water_depth", "water on the runway [m] (default 0: dry; 0.003 = 3 mm)"),
    "crab_angle": ("crab_angle", "crab angle at contact [deg] (default 0: straight)"),
    "bogie": ("gear.bogie_model", "a bogie's axles, a row each: on or off (default off)"),
}

#: the list options of `prespin`
PRESPIN_LISTS = ("speed", "sink_rate", "mu", "surface", "friction", "bogie")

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

#: columns shown by `run --format table` (the resolved surface's peak, thousands of degC, is in
#: the JSON and CSV output and the datasets: docs/model.md §8, Which temperature)
TABLE_COLUMNS = (
    "aircraft",
    "speed",
    "sink_rate",
    "prespin",
    "axle",
    "peak_temp_c",
    "wear_g",
    "friction_energy_j",
    "full_skid_time_s",
    "skid_time_s",
    "max_omega_rad_s",
    "peak_load_n",
    "status",
)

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

#: columns shown by `prespin --format table`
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


class _Parser(argparse.ArgumentParser):
    def error(self, message: str):  # one line, exit 2, like InputError
        self.exit(2, f"touchdown: error: {message} (see `{self.prog} --help`)\n")


# --- reading the options ------------------------------------------------------------------------


def _value(text: str) -> Any:
    try:
        return float(text)
    except ValueError:
        return text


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


def _settings(items: list[str] | None) -> dict[str, list[Any]]:
    out: dict[str, list[Any]] = {}
    for item in items or []:
        name, sep, text = item.partition("=")
        name = name.strip()
        if not sep or not name:
            raise InputError(f"--set {item!r} is not NAME=VALUE: e.g. --set tyre.inertia=100")
        check_name(name, "--set: ")
        out[name] = _split(f"set {name}", text)
    return out


def _fixed(settings) -> dict[str, Any]:
    values = _settings(settings)
    for name, items in values.items():
        if len(items) != 1:
            raise InputError(f"--set {name}: one value for every row here, not a list")
    return {name: items[0] for name, items in values.items()}


def _rows(args, lists: dict[str, tuple[str, str]], convert=None) -> list[dict[str, Any]]:
    """The command line's rows: the list options in ``lists`` (option -> column) and --set,
    zipped."""
    columns: dict[str, list[Any]] = {}
    for option, (name, _) in lists.items():
        text = getattr(args, option, None)
        if text is not None:
            values = _split(option.replace("_", "-"), text)
            columns[name] = convert(option, values) if convert else values
    columns.update(_settings(getattr(args, "settings", None)))
    return zip_columns(columns) if columns else [{}]


def _options(args, precision: str | None = None) -> RunOptions:
    """The run options of a command, its precision switched on for the process (the command
    line is the one place that decides precision: touchdown.runtime.use_precision)."""
    precision = precision or getattr(args, "precision", None)
    runtime.use_precision(precision)
    return RunOptions(
        preset=args.preset,
        aircraft=getattr(args, "aircraft", None) or DEFAULT_AIRCRAFT,
        params=args.params,
        precision=precision,
        chunk_size=getattr(args, "chunk_size", None),
        devices=getattr(args, "devices", None),
    )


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


def _case_ids(text: str | None) -> tuple[int, ...]:
    if text is None:
        return ()
    ids = _split("history", text)
    if not all(isinstance(i, float) and i.is_integer() for i in ids):
        raise InputError(f"--history = {text!r}: must be comma-separated integer case ids")
    return tuple(int(i) for i in ids)


# --- output ---------------------------------------------------------------------------------------


def varying_inputs(frame: pd.DataFrame) -> list[str]:
    """The input columns (scenario inputs and dotted parameters) whose values differ between the
    rows: a table that left one out would hide what varied."""
    inputs = [c for c in frame.columns if c in INPUT_NAMES or c in REGISTRY]
    return [c for c in inputs if frame[c].nunique(dropna=False) > 1]


def emit(frame: pd.DataFrame, fmt: str, columns=None) -> str:
    """Render a results DataFrame as an aligned table (``columns`` and every input that varies),
    JSON (a list of row objects, NaN as null) or CSV (every column)."""
    if fmt == "json":
        records = frame.to_dict(orient="records")
        clean = [{k: _json_value(v) for k, v in r.items()} for r in records]
        return json.dumps(clean, indent=2)
    if fmt == "csv":
        return frame.to_csv(index=False)
    chosen = list(columns or frame.columns)
    chosen = [c for c in varying_inputs(frame) if c not in chosen] + chosen
    shown = frame[[c for c in chosen if c in frame.columns]]
    return shown.to_string(index=False, float_format=lambda x: f"{x:.4g}")


def _json_value(value: Any) -> Any:
    if hasattr(value, "item"):
        value = value.item()
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def _not_ok_note(frame: pd.DataFrame) -> None:
    """One stderr line when some rows hold no usable answer, with their statuses."""
    bad = frame.loc[~frame["ok"].astype(bool), "status"]
    if len(bad):
        counts = ", ".join(f"{n} {status}" for status, n in bad.value_counts().items())
        print(f"touchdown: note: {len(bad)} of {len(frame)} rows are not ok ({counts}; "
              "docs/model.md §10)", file=sys.stderr)  # fmt: skip


# --- the commands ---------------------------------------------------------------------------------


def _run(args) -> str:
    options = _options(args)
    frame = simulate(_rows(args, RUN_LISTS), per_aircraft=args.per_aircraft,
                     uncertainty=args.uncertainty, options=options)  # fmt: skip
    _not_ok_note(frame)
    extra = [c for c in frame.columns if c.startswith("aircraft_")]
    return emit(frame, args.fmt, list(TABLE_COLUMNS) + extra + _interval_columns(
        frame, ("peak_temp_c", "wear_g")))  # fmt: skip


def _interval_columns(frame: pd.DataFrame, metrics) -> list[str]:
    """The quantile columns of ``metrics`` an --uncertainty run added (none without it)."""
    names = [f"{m}_{q}" for m in metrics for q in ("q05", "q50", "q95")]
    return [c for c in [*names, "uncertainty_not_ok"] if c in frame.columns]


def _dataset_options(args, spec) -> dict[str, Any]:
    """The run_sweep arguments of every command that writes a dataset, checked."""
    if args.chunk_size is not None and args.chunk_size < 1:
        raise InputError(f"--chunk-size = {args.chunk_size}: must be >= 1")
    return {
        "resume": args.resume,
        "shard": parse_shard(args.shard),
        "engine": args.engine,
        "address": args.address,
        "quiet": args.quiet,
        "options": _options(args, args.precision or spec.precision),
    }


def _sweep(args) -> str:
    spec = load_spec(args.spec)
    manifest = run_sweep(spec, args.out, csv=args.csv, history=_case_ids(args.history),
                         **_dataset_options(args, spec))  # fmt: skip
    return json.dumps(manifest, indent=2)


def _merge(args) -> str:
    return json.dumps(merge_dataset(args.directory), indent=2)


def _sensitivity(args) -> str:
    spec = load_spec(args.spec)
    metrics = [m.strip() for m in args.metrics.split(",")]
    indices, manifest = run_sensitivity(spec, args.out, metrics=metrics,
                                        **_dataset_options(args, spec))  # fmt: skip
    if indices.empty:
        return manifest["sobol"]
    return emit(indices, args.fmt)


def _rig(args) -> str:
    lists = {"load": ("rig.load", ""), "speed": ("speed", ""), "slip": ("rig.slip", ""),
             "mu": ("mu", "")}  # fmt: skip
    rows = _rows(args, lists)
    for row in rows:  # show the rig's load and slip even when left at their defaults
        row.setdefault("rig.load", REGISTRY["rig.load"][2].default)
        row.setdefault("rig.slip", REGISTRY["rig.slip"][2].default)
    frame = simulate_rig(rows, distance=args.distance, time=args.time, options=_options(args))
    return emit(frame, args.fmt, RIG_COLUMNS)


def _validate(args) -> str:
    table = validate(args.reference, preset=args.preset, params=args.params,
                     overrides=_fixed(args.settings), uncertainty=args.uncertainty)  # fmt: skip
    return _side_by_side(table, args.fmt)


def _side_by_side(table, fmt: str) -> str:
    if fmt != "table":
        return emit(table, fmt)
    metrics = [c[: -len("_ref")] for c in table.columns if c.endswith("_ref")]
    rows = [
        {
            "set": row["group"],
            "case": row["case"],
            "metric": m,
            "reference": row[f"{m}_ref"],
            "model": row[f"{m}_model"],
            "error": row[f"{m}_error"],
            "rel_error": row[f"{m}_rel_error"],
            "band": row[f"{m}_band"],
            **{f"model_{q}": row[f"{m}_model_{q}"] for q in ("q05", "q50", "q95")
               if f"{m}_model_{q}" in row},  # with --uncertainty
            **({"not_ok": row["uncertainty_not_ok"]} if "uncertainty_not_ok" in row else {}),
        }
        for _, row in table.iterrows()
        for m in metrics
        if np.isfinite(row[f"{m}_ref"])  # a set gives the metrics it has
    ]
    return emit(pd.DataFrame(rows), "table")


def _calibrate(args) -> str:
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
    groups = _pairs("out-group", ",".join(args.out_group or []) or None)
    known = read_reference(args.reference).group_names
    for group in groups:
        if group not in known:
            raise InputError(f"--out-group {group!r}: the reference has no such set "
                             f"(its sets: {', '.join(known)})")  # fmt: skip
    with progress_bar(args.max_iter, "iterations", args.quiet) as bar:

        def progress(line: str) -> None:  # the values reached stay on screen if interrupted
            bar.write(line, file=sys.stderr)
            bar.update(1)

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
            progress=progress,
        )
    if not all(math.isfinite(v) for v in (result.loss, *result.values.values())):
        shown = ", ".join(f"{k} = {v:g}" for k, v in result.values.items())
        raise InputError(
            f"the fit diverged (loss {result.loss:g} after {result.iterations} iterations: "
            f"{shown}): {args.out} not written; try other --start, --bounds or --weights"
        )
    command = shlex.join(["touchdown", *args.argv])
    outputs = [(args.out, None), *((path, group) for group, path in groups.items())]
    for path, group in outputs:
        Path(path).write_text(result.parameter_file(args.preset, command=command, group=group))
    if result.uncertainty is not None and not args.quiet:
        for line in result.uncertainty.lines():
            print(line, file=sys.stderr)
    print(
        f"wrote {', '.join(path for path, _ in outputs)}: loss {result.loss:.4g} after "
        f"{result.iterations} iterations" + ("" if result.converged else " (not converged)"),
        file=sys.stderr,
    )
    return _side_by_side(result.table, args.fmt)


def _prespin(args) -> str:
    modes = None if args.modes is None else tuple(m.strip() for m in args.modes.split(","))
    check_modes(modes, "--modes")
    job = MinPrespin(t_crit=args.t_crit, p_max=args.p_max, tolerance=args.tolerance, modes=modes)
    if args.out is None:
        if args.spec is not None:
            raise InputError("a SPEC file needs --out DIR (the dataset to write)")
        lists = {k: RUN_LISTS[k] for k in PRESPIN_LISTS}
        options = _options(args)
        frame = min_prespin(_rows(args, lists), t_crit=job.t_crit, p_max=job.p_max,
                            tolerance=job.tolerance, prespin_modes=job.modes,
                            uncertainty=args.uncertainty, options=options)  # fmt: skip
        _not_ok_note(frame)
        return emit(frame, args.fmt, [*PRESPIN_COLUMNS, *_interval_columns(frame, ["min_prespin"])])
    if args.uncertainty is not None:
        raise InputError("--uncertainty applies to command-line rows, not to a sweep's dataset")
    if args.settings:
        raise InputError("--set applies to command-line rows; in sweep mode put it in [fixed]")
    spec = load_spec(args.spec or default_spec_path("prespin_map"))
    if "prespin" in spec.columns:
        raise InputError(f"{spec.source}: remove the prespin axis: it is what the solver finds")
    manifest = run_sweep(spec, args.out, job=job, **_dataset_options(args, spec))
    return json.dumps(manifest, indent=2)


def _shield(option: str, values: list[Any]) -> list[Any]:
    if option != "shield":
        return values
    for value in values:
        if value not in ("yes", "no"):
            raise InputError(f"--shield = {value!r} is not allowed: must be yes or no")
    return [1.0 if value == "yes" else 0.0 for value in values]


def _turbine(args) -> str:
    omega = None if args.target_omega is None else _split("target-omega", args.target_omega)
    prespin = None if args.target_prespin is None else _split("target-prespin", args.target_prespin)
    settings = {"t_crit": args.t_crit, "p_max": args.p_max, "max_height": args.max_height,
                "tolerance": args.tolerance, "rtol": args.rtol}  # fmt: skip
    if args.out is None:
        if args.spec is not None:
            raise InputError("a SPEC file needs --out DIR (the dataset to write)")
        job = TurbineJob.choose(target_omega=omega, target_prespin=prespin,
                                height_given=args.height is not None, **settings)  # fmt: skip
        options = _options(args)
        frame = job(options.table(_rows(args, TURBINE_LISTS, _shield)), options)
        _not_ok_note(frame)
        return emit(frame, args.fmt, TURBINE_COLUMNS[job.mode])
    if args.settings:
        raise InputError("--set applies to command-line rows; in sweep mode put it in [fixed]")
    given = [o for o in TURBINE_LISTS if getattr(args, o) is not None]
    if given:
        raise InputError(f"--{given[0].replace('_', '-')}: in sweep mode the rows come from SPEC")
    if args.spec is None:
        raise InputError("sweep mode needs a SPEC file (e.g. sweeps/turbine.toml)")
    for values, name in ((omega, "target-omega"), (prespin, "target-prespin")):
        if values is not None and len(values) != 1:
            raise InputError(f"--{name}: one value in sweep mode (the rows come from SPEC)")
    spec = load_spec(args.spec)
    heights = "turbine.height" in spec.columns  # the file gives heights: simulate them
    if heights and prespin == ["min"]:
        raise InputError(
            f"{spec.source}: --target-prespin min sizes the rotor: remove the turbine.height axis"
        )
    job = TurbineJob.choose(target_omega=omega, target_prespin=prespin, height_given=heights,
                            **settings)  # fmt: skip
    manifest = run_sweep(spec, args.out, job=job, **_dataset_options(args, spec))
    return json.dumps(manifest, indent=2)


def _where(items: list[str]) -> dict[str, str]:
    where = {}
    for item in items:
        name, sep, value = item.partition("=")
        if not sep or not name.strip():
            raise InputError(f"--where {item!r}: must be NAME=VALUE, e.g. prespin=0")
        where[name.strip()] = value.strip()
    return where


def _plot(args) -> str:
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


def _aircraft(args) -> str:
    """The aircraft library: one row per aircraft (``--format json`` adds the sources)."""
    rows = [library.summary(library.load(name)) for name in library.names()]
    if args.fmt == "json":
        return json.dumps(rows, indent=2)
    if args.fmt == "markdown":
        lines = [
            "| aircraft | name | main wheels (groups: wheels x load share) | tyre | pressure "
            "[psi] | MLW [kg] | per wheel [kg] | V_ref [kt] | touchdown [m/s] | I [kg m²] |",
            "|---|---|---|---|---|---|---|---|---|---|",
        ]
        for r in rows:
            lines.append(
                f"| `{r['aircraft']}` | {r['name']} | {r['main_wheels']} ({r['groups']}) | "
                f"{r['tyre']} | {r['pressure_psi']:g} | {r['landing_mass_kg']:,.0f} | "
                f"{r['mass_per_wheel_kg']:,.0f} | {r['v_ref_kt']:g} | "
                f"{r['touchdown_speed_m_s']:.1f} | {r['inertia_kg_m2']:.1f} |"
            )
        return "\n".join(lines)
    frame = pd.DataFrame(rows).drop(columns=["estimated", "sink_rate_m_s"])
    frame["sources"] = [len(r["sources"]) for r in rows]
    return frame.to_string(index=False) + "\n(sources: --format json)"


def _params(args) -> str:
    """Every parameter with the value a run on ``--preset`` uses, the registry's default beside
    it where the preset changes it, and the unit, the allowed range and the plausible one."""
    build_table([{}], preset=args.preset, aircraft=args.aircraft)  # refuses a bad pairing
    hardware = library.hardware(library.load(args.aircraft))
    physics = load_preset(args.preset)
    preset = {**hardware, **physics}
    rows = []
    for name, (_, _, spec) in REGISTRY.items():
        rows.append(
            {
                "name": name,
                "value": preset.get(name, spec.default),
                "registry_default": spec.default,
                "from_preset": name in physics,
                "from_aircraft": name in hardware and name not in physics,
                "unit": spec.unit,
                "allowed": spec.range_text(),
                "plausible": spec.plausible_text(),
                "static": spec.static,
                "description": spec.doc,
            }
        )
    if args.fmt == "json":
        return json.dumps(rows, indent=2)
    if args.fmt == "markdown":
        lines = [
            f"| dotted name | {args.preset} | registry default | unit | allowed | plausible "
            "| static | meaning |",
            "|---|---|---|---|---|---|---|---|",
        ]
        for r in rows:
            unit = "" if r["unit"] in ("", "-") else r["unit"]
            static = "yes" if r["static"] else ""
            changed = r["from_preset"] or r["from_aircraft"]
            changed = changed and r["value"] != r["registry_default"]
            default = _shown(r["registry_default"]) if changed else ""
            lines.append(
                f"| `{r['name']}` | {_shown(r['value'])} | {default} | {unit} | {r['allowed']} "
                f"| {r['plausible']} | {static} | {r['description']} |"
            )
        return "\n".join(lines)
    frame = pd.DataFrame(rows)
    changed = (frame["from_preset"] | frame["from_aircraft"]) & (
        frame["value"] != frame["registry_default"])  # fmt: skip
    frame["registry_default"] = np.where(changed, frame["registry_default"], "")
    header = (f"values of preset {args.preset!r} on aircraft {args.aircraft!r} (registry_default: "
              "where they change it)")  # fmt: skip
    return header + "\n" + frame.drop(columns=["from_preset", "from_aircraft"]).to_string(
        index=False)  # fmt: skip


def _shown(value: Any) -> str:
    return f"{value:.6g}" if isinstance(value, float) else str(value)


COMMANDS = {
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
    "aircraft": _aircraft,
    "merge": _merge,
}


# --- the parser -----------------------------------------------------------------------------------


def _common_parent() -> argparse.ArgumentParser:
    """Options of every command: compilation cache and quiet output."""
    p = argparse.ArgumentParser(add_help=False)
    p.add_argument(
        "--cache-dir", metavar="DIR",
        help=f"persistent compilation cache (default ${runtime.CACHE_ENV} or "
        "~/.cache/touchdown/jax): repeat runs skip their compilations",
    )  # fmt: skip
    p.add_argument("--no-cache", action="store_true", help="no persistent compilation cache")
    p.add_argument("--quiet", action="store_true", help="no progress bar and no warnings")
    return p


_SET_HELP = (
    "set any parameter by dotted name (e.g. tyre.inertia=100, numerics.dt=5e-6); a "
    "comma-separated VALUE list is zipped with the other lists; repeatable"
)


def _add_parameter_set(
    p: argparse.ArgumentParser, set_help: str | None = _SET_HELP, preset_help: str | None = None
) -> None:
    """--preset, --params and (unless ``set_help`` is None) --set: the parameters of the rows;
    with ``preset_help``, --preset has no default (the rows name their own)."""
    if set_help is not None:
        p.add_argument(
            "--set", action="append", metavar="NAME=VALUE", dest="settings", help=set_help
        )
    if preset_help is None:  # (a reference's rows name their own aircraft and preset)
        p.add_argument(
            "--aircraft",
            metavar="NAME",
            help="the hardware: a library aircraft (`touchdown aircraft`) or an aircraft TOML "
            f"file (default {DEFAULT_AIRCRAFT})",
        )
    p.add_argument(
        "--preset",
        default=None if preset_help else "default",
        help=preset_help or "the physics set: a named preset on the aircraft (default: default)",
    )
    p.add_argument("--params", metavar="FILE", help="TOML parameter file applied on the preset")


def _add_uncertainty(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--uncertainty",
        type=int,
        metavar="N",
        help="also run N parameter sets drawn from what the preset does not know exactly (its "
        "fit's covariance, its estimated hardware) and show the 5/50/95 %% quantiles "
        "(docs/model.md §11)",
    )


def _add_model_options(p: argparse.ArgumentParser, *, fmt: bool = True) -> None:
    """--set, --preset, --params, --precision, --devices (and --format) of a computing command."""
    _add_parameter_set(p)
    p.add_argument(
        "--precision",
        choices=("float32", "float64"),
        default="float32",
        help="floating-point precision of the run (default float32)",
    )
    _add_devices(p)
    if fmt:
        _add_format(p)


def _add_format(p: argparse.ArgumentParser, choices=("table", "json", "csv"), text=None) -> None:
    p.add_argument(
        "--format",
        choices=choices,
        default="table",
        dest="fmt",
        help=text or "output format: an aligned table, JSON (a list of row objects, NaN as null) "
        "or CSV",
    )


def _add_devices(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--devices",
        type=int,
        metavar="N",
        help="local devices that share each batch (default: all; on a CPU, one per core)",
    )


def _add_dataset_options(p: argparse.ArgumentParser) -> None:
    """Options of every command that writes a chunked dataset (after --out)."""
    p.add_argument("--resume", action="store_true", help="rerun only missing chunks")
    p.add_argument(
        "--shard",
        metavar="I/N",
        help="run chunks k with k %% N == I (0 <= I < N) only; auto: from a SLURM or Grid "
        "Engine job array (then `touchdown merge DIR`)",
    )
    p.add_argument("--chunk-size", type=int, help="rows per chunk (default: the spec's, 1024)")
    p.add_argument(
        "--engine",
        choices=("local", "ray"),
        default="local",
        help="where the chunks run: this process, or Ray tasks (pip install 'touchdown[ray]')",
    )
    p.add_argument(
        "--address",
        metavar="ADDR",
        help="with --engine ray: join this cluster (auto: RAY_ADDRESS's); default: a local one",
    )


def _add_dataset_mode(p: argparse.ArgumentParser) -> None:
    """SPEC --out DIR: a solver command run over a sweep file into a dataset, like `sweep`."""
    p.add_argument("spec", nargs="?", help="sweep TOML file (with --out)")
    p.add_argument("--out", metavar="DIR", help="write a parquet dataset (sweep mode)")
    _add_dataset_options(p)


def _add_sweep_options(p: argparse.ArgumentParser) -> None:
    p.add_argument("--out", required=True, metavar="DIR", help="output directory")
    _add_dataset_options(p)
    p.add_argument(
        "--precision", choices=("float32", "float64"), help="override the spec's precision"
    )
    _add_parameter_set(p, set_help=None)
    _add_devices(p)


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(
        prog="touchdown",
        description="Aircraft main-gear touchdown: wheel spin-up, tread temperature and wear. "
        "SI units; temperatures in degC.",
    )
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)
    common = [_common_parent()]

    def command(name, **kw):
        return sub.add_parser(name, parents=common, **kw)

    run = command(
        "run",
        help="simulate scenarios given on the command line",
        description="Simulate one wheel from first contact to numerics.t_end. Each list option "
        "takes comma-separated values; equal-length lists are zipped, a single value is "
        "broadcast.",
    )
    for option, (_, text) in RUN_LISTS.items():
        run.add_argument(f"--{option.replace('_', '-')}", dest=option, metavar="LIST", help=text)
    _add_model_options(run)
    _add_uncertainty(run)
    run.add_argument(
        "--per-aircraft",
        action="store_true",
        help="add aircraft_* totals over every main wheel (each gear group's wheel simulated)",
    )
    sweep = command(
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
    sens = command(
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
    _add_format(sens)
    rig = command(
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
    _add_model_options(rig)
    pre = command(
        "prespin",
        help="minimum pre-spin that keeps the peak tread temperature <= --t-crit",
        description="For every landing, the smallest pre-spin fraction in [0, --p-max] whose peak "
        "reported tread temperature stays at or below --t-crit (coarse scan, then safeguarded "
        "Newton with forward-mode derivatives). With --out: every row of SPEC (default: the "
        "embedded prespin_map.toml) into a parquet dataset like `sweep`; else the rows given by "
        "the list options, printed.",
    )
    _add_dataset_mode(pre)
    for option in PRESPIN_LISTS:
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
    _add_model_options(pre)
    _add_uncertainty(pre)
    tur = command(
        "turbine",
        help="approach phase: a Savonius rotor on the rim spinning the wheel up before touchdown",
        description="Spin the wheel up during the approach with a drag rotor on the rim "
        "(docs/approach.md). With --height: simulate those rotors. Without it, --target-omega "
        "or --target-prespin sizes the smallest rotor height reaching the target within --time; "
        "--target-prespin min takes each landing's minimum pre-spin as the target and checks "
        "the touchdown with the rotor's torque still on. List options are zipped like `run`. "
        "With SPEC --out DIR: every row of a sweep file into a parquet dataset like `sweep`.",
    )
    _add_dataset_mode(tur)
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
        "--rtol", type=float,
        help="relative tolerance of the spin-up's adaptive integration (default 1e-8 in float64, "
        "1.2e-6 in float32; docs/approach.md)",
    )  # fmt: skip
    _add_model_options(tur)
    cal = command(
        "calibrate",
        help="fit parameters to reference results (optax L-BFGS through the simulator)",
        description="Fit --fit parameters, each in its physical range, so that the model matches "
        "the metric columns of REFERENCE.csv; residuals are scaled by each metric's target band. "
        "NAME@GROUP fits one value for the rows of one reference set (the `group` column). "
        "Prints one line per iteration, the standard errors and the side-by-side table; writes "
        "the fitted values and a [meta] record of the fit (covariance included) to --out. "
        "Runs in float64.",
    )
    cal.add_argument(
        "reference",
        nargs="?",
        help="reference CSV (columns: case, group, inputs, parameters, metrics; default: the "
        "reference sets shipped with the package)",
    )
    cal.add_argument("--fit", required=True, metavar="LIST", help="dotted names to fit")
    cal.add_argument(
        "--out",
        required=True,
        metavar="PARAMS.toml",
        help="parameter file to write: the fitted values shared by every set",
    )
    cal.add_argument(
        "--out-group",
        action="append",
        metavar="GROUP=PARAMS.toml",
        help="also write one set's file: the shared values, the set's own (NAME@GROUP) and its "
        "set-up (the dotted columns its rows give one value); repeatable",
    )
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
    _add_parameter_set(cal, "fixed setting for every row (e.g. tyre.wheel_model=ring); repeatable")
    _add_format(cal)
    val = command(
        "validate",
        help="model against reference results, side by side",
        description="Simulate the rows of REFERENCE.csv (default: the reference sets shipped "
        "with the package) and print, for every metric column, the reference, the model, the "
        "error, the relative error (of the rise, for temperatures) and the error in units of its "
        "target band.",
    )
    val.add_argument(
        "reference", nargs="?", help="reference CSV (default: the shipped reference sets)"
    )
    _add_parameter_set(val, "setting for every row; repeatable",
                       "named parameter preset for every row (default: each row's own preset "
                       "column, else default)")  # fmt: skip
    _add_uncertainty(val)
    _add_format(val)
    plot = command(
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
    params = command(
        "params",
        help="list every parameter: the value a run uses, unit, allowed and plausible range",
        description="Every parameter with the value a run on --preset uses (the registry's "
        "default beside it where the preset changes it), its unit, allowed range, plausible "
        "range (outside it a run warns) and meaning.",
    )
    params.add_argument("--preset", default="default", help="preset whose values to show")
    params.add_argument("--aircraft", default=DEFAULT_AIRCRAFT, help="on this aircraft")
    fleet = command(
        "aircraft",
        help="list the aircraft library: wheels, tyre, pressure, mass, V_ref, sources",
        description="The library's aircraft (--aircraft NAME on run, sweep, prespin, turbine; an "
        "aircraft axis or [fixed] aircraft in a sweep file): each main wheel's hardware from "
        "its sourced data by the rules of docs/model.md §17.",
    )
    _add_format(fleet, ("table", "json", "markdown"), "json: with every source and estimate")
    merge = command(
        "merge",
        help="check a sharded run's parts and write its whole manifest",
        description="After the shards of one run (--shard I/N or auto) have written into DIR: "
        "check that every chunk's part is there and readable, report the missing or damaged "
        "ones, and write the whole run's _manifest.json (counts from the parts' ok columns).",
    )
    merge.add_argument("directory", help="the dataset directory the shards wrote")
    _add_format(params, ("table", "json", "markdown"), "markdown: the table of docs/model.md §3")
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    args.argv = list(sys.argv[1:] if argv is None else argv)  # recorded by `calibrate`
    try:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always", ImplausibleInputWarning)
            warnings.simplefilter("always", IgnoredInputWarning)
            warnings.simplefilter("always", DamagedPartWarning)
            runtime.start(getattr(args, "devices", None),
                          cache_dir=False if args.no_cache else args.cache_dir)  # fmt: skip
            text = COMMANDS[args.command](args)
    except InputError as err:
        print(f"touchdown: error: {err}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:  # Ctrl-C: one line, not a traceback out of JAX
        print(f"touchdown: interrupted{_interrupted_hint(args)}", file=sys.stderr)
        return 130  # the shell's status for a process stopped by SIGINT
    notes = (ImplausibleInputWarning, IgnoredInputWarning, DamagedPartWarning)  # a line each
    shown: set[str] = set()
    for warning in caught:
        if issubclass(warning.category, notes):
            if not args.quiet and str(warning.message) not in shown:
                print(f"touchdown: warning: {warning.message}", file=sys.stderr)
            shown.add(str(warning.message))
        else:
            warnings.showwarning(warning.message, warning.category, warning.filename,
                                 warning.lineno)  # fmt: skip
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
    parts = len(Folder(args.out).names(PARTS))
    return (
        f"; {parts} whole part(s) are in {args.out}: rerun the same command with --resume "
        "to run only the rest"
    )


if __name__ == "__main__":
    sys.exit(main())
