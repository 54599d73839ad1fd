"""From user input to a validated design table: rows, the layers under them, the row checks.

Every value of every row is checked against its parameter's allowed range here, before any
computation, and a bad one raises :class:`InputError` naming the parameter, the value and the range.

Resolution order for a parameter (later wins): the built-in default (the 747-400 physical
estimate), the row's aircraft (its hardware, :mod:`touchdown.inputs.aircraft`), the preset (the
physics set, :mod:`touchdown.inputs.presets`), the parameter file, the overrides, the row's own
column. Parameters listed in :data:`touchdown.core.params.SURFACE_DERIVED` take the row's surface
value unless one of those layers sets them; likewise ``numerics.thermal_every`` is
:data:`touchdown.core.params.CONTACT_THERMAL_EVERY` for rows with ``thermal.partition = contact``
unless set. A row may give ``speed_ratio`` instead of ``speed``: the ground speed over its
aircraft's nominal touchdown speed.
"""

from __future__ import annotations

import contextvars
import warnings
from collections.abc import Callable, Iterable, Mapping
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from touchdown.core.errors import IgnoredInputWarning, ImplausibleInputWarning, InputError
from touchdown.core.params import (
    CONTACT_THERMAL_EVERY,
    REGISTRY,
    STATIC_NAMES,
    SURFACE_DERIVED,
    SURFACE_SPEC,
    TRACED_NAMES,
    Config,
    Params,
    Spec,
    config_from_flat,
    params_from_flat,
)
from touchdown.inputs import aircraft as library
from touchdown.inputs.presets import (
    SPEED_RATIO,
    SPEED_RATIO_SPEC,
    TEXT_INPUTS,
    check_name,
    check_preset_aircraft,
    check_value,
    load_param_file,
    load_preset,
)
from touchdown.inputs.surfaces import surface_values
from touchdown.physics import stability, thermal

# --- the table -----------------------------------------------------------------------------------


def _rows(scenarios: Any) -> tuple[pd.DataFrame, pd.DataFrame]:
    """The user's rows and a same-shaped mask of the cells they gave: a key missing from one
    mapping of a sequence, and a DataFrame's missing cell (pd.NA, None, a text column's NaN),
    mean "default" for that row; a NaN in a number column is a value, and refused."""
    if scenarios is None:
        rows = pd.DataFrame([{}])
    elif isinstance(scenarios, pd.DataFrame):
        rows = scenarios.reset_index(drop=True)
    elif isinstance(scenarios, pd.Series):  # one row, e.g. a row of another table
        rows = pd.DataFrame([scenarios.to_dict()])
    elif isinstance(scenarios, Mapping):
        if any(isinstance(v, (list, tuple, np.ndarray)) for v in scenarios.values()):
            rows = pd.DataFrame(dict(scenarios))
        else:
            rows = pd.DataFrame([dict(scenarios)])
    elif isinstance(scenarios, Iterable) and not isinstance(scenarios, (str, bytes)):
        records = list(scenarios)
        for i, record in enumerate(records):
            if not isinstance(record, (Mapping, pd.Series)):
                raise InputError(
                    f"scenarios: row {i} = {record!r} is not allowed: each row must be a mapping "
                    "of names to values"
                )
        records = [dict(r) for r in records]
        if not records:
            raise InputError("scenarios is empty: give at least one row")
        rows = pd.DataFrame(records)
        given = pd.DataFrame(
            [[c in r for c in rows.columns] for r in records], columns=rows.columns, dtype=bool
        )
        return rows, given
    else:
        raise InputError(
            f"scenarios = {type(scenarios).__name__} is not allowed: must be a DataFrame, a "
            "mapping, a Series or a sequence of mappings"
        )
    if len(rows) == 0:
        raise InputError("scenarios is empty: give at least one row")
    given = pd.DataFrame(True, index=rows.index, columns=rows.columns)
    for name in rows.columns:
        column = rows[name]
        if isinstance(column.dtype, np.dtype) and column.dtype.kind in "biuf":
            continue  # NumPy numbers: a NaN is a value
        missing = column.isna().to_numpy().copy()  # NaN, None, pd.NA alike
        if not isinstance(column.dtype, pd.StringDtype):  # its missing cells are never values
            values = column.to_numpy(dtype=object)[missing]
            missing[missing] = [not isinstance(value, float) for value in values]  # NaN stays
        given[name] = ~missing
    return rows, given


def build_table(
    scenarios: Any = None,
    *,
    preset: str = "default",
    params: str | Path | Mapping[str, Any] | None = None,
    overrides: Mapping[str, Any] | None = None,
    aircraft: str = library.DEFAULT_AIRCRAFT,
    first_row: int = 0,
    refused: dict[int, str] | None = None,
) -> pd.DataFrame:
    """Resolve every parameter of every row into one validated table.

    Args:
        scenarios: a DataFrame, a sequence of mappings, or one mapping or Series (one row),
            whose keys are scenario inputs (``speed``, ``sink_rate``, ...) or dotted parameter
            names; None for one row of defaults. A key missing from one mapping, or a
            DataFrame's pd.NA, None or missing text, leaves that row's value to the layers below
            (a NaN number is refused).
        preset: name of a shipped preset: the physics set (``default``).
        params: a TOML parameter file, or a mapping of dotted names.
        overrides: dotted name -> value applied to every row (the CLI's ``--set``).
        aircraft: the aircraft of the rows that do not name one (an ``aircraft`` column, or in
            ``params`` or ``overrides``): a library name or an aircraft file's path.
        first_row: the number error messages give the first row (a block of a longer design).
        refused: None: a bad row raises :class:`InputError`. A dict: the rows whose values,
            each allowed alone, are refused together (a range a derived value leaves, a
            Burckhardt C3 above its C1, a grid too shallow) are put in it instead, position ->
            message, and their table rows are not to be run (a long sweep marks them).

    Returns:
        DataFrame with one column per parameter name (traced, static, ``surface``, ``aircraft``
        and ``gear_group``; ``speed_ratio`` where the rows give it); its
        ``attrs["set"]`` lists the names given explicitly (the output tables show them),
        ``attrs["caller"]`` those of them not from the preset, ``attrs["preset"]`` the preset.
    """
    token = _REFUSED.set(refused)
    try:
        return _build_table(scenarios, preset, params, overrides, aircraft, first_row)
    finally:
        _REFUSED.reset(token)


def _build_table(scenarios, preset, params, overrides, aircraft, first_row) -> pd.DataFrame:
    rows, given = _rows(scenarios)
    for name in rows.columns:
        check_name(name, "scenario column: ")
    layers: list[tuple[str, Mapping[str, Any]]] = [(f"preset {preset!r}: ", load_preset(preset))]
    if params is not None:
        values = load_param_file(params) if isinstance(params, (str, Path)) else dict(params)
        layers.append(("params: ", values))
    if overrides:
        layers.append(("override: ", dict(overrides)))
    base: dict[str, Any] = {name: spec.default for name, (_, _, spec) in REGISTRY.items()}
    base["surface"] = SURFACE_SPEC.default
    check_value("aircraft", aircraft)
    base["aircraft"], base["gear_group"] = aircraft, ""
    explicit: set[str] = set()
    for where, values in layers:
        for name, value in values.items():
            check_value(name, value, where)
            base[name] = value
            explicit.add(name)
    # what the caller set, not its preset: an unread one of these gets a note
    caller = {n for _, values in layers[1:] for n in values} | {
        n for n in rows.columns if given[n].any()
    }

    # columns are assembled apart and framed once: a DataFrame insert per column cost ~50 ms
    # a call, half of a one-row simulate. Text columns stay Series (pandas' string arrays:
    # broadcasting and factorising a million of them as Python objects took seconds).
    columns: dict[str, Any] = {}
    for name in TEXT_INPUTS + TRACED_NAMES + STATIC_NAMES:
        if name in rows.columns:
            values = pd.Series(rows[name].where(given[name], base[name]).to_numpy(), rows.index)
        else:
            values = pd.Series(base[name], index=rows.index)
        text = name in TEXT_INPUTS or REGISTRY[name][2].choices is not None
        columns[name] = values if text else values.to_numpy()
    for name in TEXT_INPUTS:
        if name in rows.columns or name == "surface":  # a layer's one value is checked above
            _check_column(name, columns[name], first_row)
    ratios = _apply_aircraft(columns, rows, given, explicit, base, preset, first_row)
    derived = [n for n in SURFACE_DERIVED if n not in explicit]
    if derived:
        codes, surfaces = pd.factorize(columns["surface"])
        implied = pd.DataFrame([surface_values(s) for s in surfaces]).iloc[codes]
        for name in derived:
            own = given[name].to_numpy() if name in given.columns else False
            columns[name] = np.where(own, columns[name], implied[name].to_numpy())
    water = "friction.water_model"
    if water not in explicit:  # water on the runway switches its model on, unless set
        own = given[water].to_numpy() if water in given.columns else False
        wet = pd.to_numeric(pd.Series(columns["water_depth"]), errors="coerce").to_numpy() > 0
        columns[water] = columns[water].where(own | ~wet, "on")
    lateral = "tyre.lateral_model"
    if lateral not in explicit:  # a crab angle switches the side force on, unless set
        own = given[lateral].to_numpy() if lateral in given.columns else False
        crabbed = pd.to_numeric(pd.Series(columns["crab_angle"]), errors="coerce").to_numpy() != 0
        crabbed &= (columns["rig.mode"] != "on").to_numpy()  # a rig holds its own slip
        columns[lateral] = columns[lateral].where(own | ~crabbed, "brush")
    sub_steps = "numerics.thermal_every"
    if sub_steps not in explicit:
        own = given[sub_steps].to_numpy() if sub_steps in given.columns else False
        contact = (columns["thermal.partition"] == "contact").to_numpy()
        columns[sub_steps] = np.where(own | ~contact, columns[sub_steps], CONTACT_THERMAL_EVERY)
    for name in TRACED_NAMES + STATIC_NAMES:
        _check_column(name, columns[name], first_row)
        if REGISTRY[name][2].choices is None:
            columns[name] = columns[name].astype(float)
    table = pd.DataFrame(columns, index=rows.index, copy=False)  # one block per column, no copy
    if ratios is not None:
        table[SPEED_RATIO] = ratios
    _check_grid(table, first_row)
    _check_burckhardt(table, first_row)
    _check_water(table, first_row)
    _check_axle(table, first_row)
    _warn_implausible(table, first_row)
    _warn_ignored(table, caller, first_row)
    table.attrs["set"] = sorted(explicit | set(rows.columns))
    table.attrs["caller"] = sorted(caller)  # the names not from the preset
    table.attrs["preset"] = preset
    table.attrs["resolved"] = True
    return table


#: the columns of a resolved table
TABLE_COLUMNS = frozenset(TEXT_INPUTS + TRACED_NAMES + STATIC_NAMES)


def _apply_aircraft(columns, rows, given, explicit, base, preset, first_row):
    """Fill each row's aircraft hardware (of its gear group) into the names no layer above the
    aircraft sets (preset, parameter file, overrides, the row's own column), turn a
    ``speed_ratio`` into its row's ``speed`` (returns the ratios, or None), and refuse a preset
    bound to another aircraft."""
    n = len(columns["aircraft"])
    if "aircraft" not in rows.columns and "gear_group" not in rows.columns:  # one for all rows
        codes = np.zeros(n, dtype=np.intp)
        distinct = [(columns["aircraft"].iloc[0], columns["gear_group"].iloc[0])] if n else []
    else:  # factorised apart and combined: a MultiIndex of a million text pairs costs seconds
        plane_codes, planes = pd.factorize(columns["aircraft"])
        group_codes, groups = pd.factorize(columns["gear_group"])
        codes, pair_codes = pd.factorize(plane_codes * len(groups) + group_codes)
        distinct = [(planes[c // len(groups)], groups[c % len(groups)]) for c in pair_codes]
    found = []
    for i, (key, group) in enumerate(distinct):
        try:
            found.append(library.hardware(library.load(key), group))
        except InputError as err:  # an aircraft without that gear group: its rows
            _refuse(np.flatnonzero(codes == i), lambda r, text=str(err): f"row {first_row + r}: "
                    f"{text}")  # fmt: skip
            distinct[i] = (key, "")  # its rows run the aircraft's own group, not to be read
            found.append(library.hardware(library.load(key), ""))
    check_preset_aircraft(preset, [key for key, _ in distinct])
    index = columns["gear_group"].index
    named = [library.load(key).group(group).name for key, group in distinct]
    one = len(distinct) == 1  # the common case: broadcast, as the layers' values are
    columns["gear_group"] = pd.Series(named[0] if one else np.asarray(named, dtype=object)[codes],
                                      index=index)  # fmt: skip
    for name in sorted({n for values in found for n in values} - explicit):
        own = given[name].to_numpy() if name in given.columns else None
        if one and own is None:
            value = found[0][name]
            text = isinstance(columns[name], pd.Series)
            columns[name] = pd.Series(value, index=index) if text else np.full(
                n, value, dtype=columns[name].dtype)  # fmt: skip
            continue
        own = np.zeros(n, bool) if own is None else own
        lacks = np.asarray([name not in values for values in found])[codes]  # the default's
        keep = own | lacks
        if isinstance(columns[name], pd.Series):  # a model option's text
            implied = np.asarray([v.get(name, "") for v in found], dtype=object)[codes]
            values = np.where(keep, columns[name].to_numpy(dtype=object), implied)
            columns[name] = pd.Series(values, index=columns[name].index)
        else:
            implied = np.asarray([v.get(name, np.nan) for v in found], dtype=float)[codes]
            columns[name] = np.where(keep, columns[name], implied).astype(columns[name].dtype)
    return _speed_from_ratio(columns, rows, given, explicit, base, found, codes, first_row)


def _speed_from_ratio(columns, rows, given, explicit, base, found, codes, first_row):
    """Each row's ``speed`` from its ``speed_ratio`` (a row's own, or a layer's for every row) x
    its aircraft's touchdown speed; the ratios (NaN where a row has none), or None where no row
    has one. A row that gives both (an output read back) must agree with itself."""
    layer = base.get(SPEED_RATIO) if SPEED_RATIO in explicit else None
    if SPEED_RATIO not in rows.columns and layer is None:
        return None
    fill = np.nan if layer is None else float(layer)
    if SPEED_RATIO in rows.columns:
        factor = rows[SPEED_RATIO].where(given[SPEED_RATIO], fill).to_numpy(dtype=float)
    else:
        factor = np.full(len(codes), fill)
    has = ~np.isnan(factor)
    _check_column(SPEED_RATIO, np.where(has, factor, 1.0), first_row)
    nominal = np.asarray([values.get("speed", np.nan) for values in found], dtype=float)[codes]
    implied = factor * nominal
    own = given["speed"].to_numpy() if "speed" in given.columns else np.zeros(len(codes), bool)
    both = has & (own | ("speed" in explicit))
    clash = both & ~np.isclose(columns["speed"], implied, rtol=1e-6)
    speed = columns["speed"]
    _refuse(np.flatnonzero(clash), lambda i: (
        f"row {first_row + i}: speed = {speed[i]:g} m/s and speed_ratio = "
        f"{factor[i]:g} (x the aircraft's touchdown speed {nominal[i]:g} m/s = "
        f"{implied[i]:g} m/s) are both given and disagree: give one"
    ))  # fmt: skip
    problem = has & _bad_rows(REGISTRY["speed"][2], implied, "speed")
    _refuse(np.flatnonzero(problem), lambda i: (
        f"row {first_row + i}: speed_ratio = {factor[i]:g} gives speed = {implied[i]:g} m/s "
        f"(x the aircraft's touchdown speed {nominal[i]:g} m/s): the speed must be "
        f"{REGISTRY['speed'][2].range_text()}"
    ))  # fmt: skip
    # a refused row keeps a speed in range (it is not to be read): the rest of the build runs
    columns["speed"] = np.where(has & ~problem, implied, columns["speed"])
    return factor


def group_variants(table: pd.DataFrame):
    """The other gear groups' wheels of the rows of a resolved table whose aircraft has several:
    ``(rows, wheels, others)`` with ``others`` a resolved table of one row per (row, other
    group), ``rows[k]`` the table position it belongs to, and ``wheels`` the wheel counts of the
    table's own rows' groups (0 for a one-group aircraft) followed by the others'. None where
    every row's aircraft has one group.

    A variant takes its group's hardware where the row's value is its own group's (it came from
    the aircraft: the mass and what follows from it, the strut); a mass set above the aircraft
    follows the groups' load shares, anything else set there is kept."""
    planes = {key: library.load(key) for key in pd.unique(table["aircraft"])}
    if all(len(p.groups) == 1 for p in planes.values()):
        return None
    own = np.zeros(len(table))
    picks, groups, wheels = [], [], []
    for i, (key, name) in enumerate(zip(table["aircraft"], table["gear_group"], strict=True)):
        plane = planes[key]
        if len(plane.groups) == 1:
            continue
        own[i] = plane.group(name).wheels
        for group in plane.groups:
            if group.name != name:
                picks.append(i)
                groups.append(group.name)
                wheels.append(group.wheels)
    others = table.iloc[picks].reset_index(drop=True)
    others.attrs = dict(table.attrs)
    for k, (key, name, group) in enumerate(zip(others["aircraft"], others["gear_group"], groups,
                                               strict=True)):  # fmt: skip
        mine, theirs = library.hardware(planes[key], name), library.hardware(planes[key], group)
        for column in (n for n in theirs if n in others.columns and theirs[n] != mine[n]):
            value = others.at[k, column]
            if value == mine[column]:
                others.at[k, column] = theirs[column]
            elif column == "mass":  # the caller's mass for this row's wheel: scaled by share
                others.at[k, column] = value * theirs["mass"] / mine["mass"]
    others["gear_group"] = pd.Series(groups, dtype=object)
    return np.asarray(picks, dtype=int), np.concatenate([own, wheels]), others


def is_resolved(scenarios: Any) -> bool:
    """Whether ``scenarios`` is a table :func:`build_table` resolved (or a slice of one): every
    parameter a column. Entry points take such a table as it is."""
    return (
        isinstance(scenarios, pd.DataFrame)
        and bool(scenarios.attrs.get("resolved"))
        and TABLE_COLUMNS <= set(scenarios.columns)
    )


def plain_value(value: Any) -> Any:
    """A NumPy scalar as the Python value it holds; anything else as it is."""
    return value.item() if isinstance(value, np.generic) else value


#: where build_table's combination checks put the rows they refuse (None: they raise)
_REFUSED: contextvars.ContextVar[dict[int, str] | None] = contextvars.ContextVar(
    "refused", default=None
)


def _refuse(positions, message: Callable[[int], str]) -> None:
    """Refuse the rows at ``positions`` (table positions): raise for the first, or collect
    each with its message where :func:`build_table` was given ``refused``."""
    found = _REFUSED.get()
    positions = [int(i) for i in positions]
    if not positions:
        return
    if found is None:
        raise InputError(message(positions[0]))
    for i in positions:
        found.setdefault(i, message(i))


def _check_column(name: str, values: np.ndarray | pd.Series, first_row: int) -> None:
    """:func:`check_value` on every row of one column, naming the first bad row.

    Vectorised, because a million-row sweep must not spend minutes here: a column of numbers is
    compared with its range in one pass, and anything else is checked once per distinct value.
    The message comes from :func:`check_value` itself, so it is the one a single row gets.
    """
    spec = SPEED_RATIO_SPEC if name == SPEED_RATIO else REGISTRY.get(name, (0, 0, None))[2]
    bad = np.flatnonzero(_bad_rows(spec, values, name))
    values = np.asarray(values, dtype=object) if bad.size else values
    for i in bad:  # the mask may be wider than check_value (never narrower)
        try:
            check_value(name, plain_value(values[i]), f"row {first_row + i}: ")
        except InputError as err:
            _refuse([i], lambda _, text=str(err): text)


def _bad_rows(spec: Spec | None, values: np.ndarray | pd.Series, name: str) -> np.ndarray:
    """Mask of the rows :func:`check_value` may refuse (``spec`` None: a text input's)."""
    if spec is not None and spec.choices is None and values.dtype.kind in "iuf":
        x = values.astype(float)
        with np.errstate(invalid="ignore"):
            low = x <= spec.lo if spec.lo_open else x < spec.lo
            high = x >= spec.hi if spec.hi_open else x > spec.hi
            bad = np.isnan(x) | low | high
            if spec.integer:
                bad |= np.isfinite(x) & (x != np.trunc(x))
        return bad
    codes, distinct = pd.factorize(values, use_na_sentinel=False)
    if spec is None:
        flagged = [_text_problem(name, value) for value in distinct]
    else:
        flagged = [spec.check(plain_value(value)) is not None for value in distinct]
    return np.asarray(flagged, dtype=bool)[codes]


def _text_problem(name: str, value: Any) -> bool:
    try:
        check_value(name, value)
    except InputError:
        return True
    return False


def _check_grid(table: pd.DataFrame, first_row: int) -> None:
    """Grid-level consistency that no single range can say: whole step counts, a grid deep
    enough for the reported temperature."""
    for config, index in static_groups(table):
        n = config.t_end / config.dt_thermal
        if abs(n - round(n)) > 1e-6 * max(n, 1.0) or round(n) < 1:
            _refuse(index, lambda i, c=config: (
                f"row {first_row + i}: numerics.t_end = {c.t_end:g} s is not a whole number "
                f"of thermal steps (numerics.dt * numerics.thermal_every = "
                f"{c.dt_thermal:g} s): must be a positive multiple of it"
            ))  # fmt: skip
        try:
            thermal.depth_cells(config.n_z, config.depth, config.dz0)
        except ValueError as err:
            _refuse(index, lambda i, text=str(err): f"row {first_row + i}: {text}")
    too_shallow = (table["thermal.report_depth"] > table["numerics.depth"]).to_numpy()
    depth, grid = table["thermal.report_depth"].to_numpy(), table["numerics.depth"].to_numpy()
    _refuse(np.flatnonzero(too_shallow), lambda i: (
        f"row {first_row + i}: thermal.report_depth = {depth[i]:g} m is deeper than the grid: "
        f"must be <= numerics.depth = {grid[i]:g} m"
    ))  # fmt: skip


def warn_implausible(name: str, values, spec: Spec, first_row: int = 0) -> None:
    """An :class:`ImplausibleInputWarning` where ``values`` (of parameter or option ``name``)
    leave ``spec.plausible``: one warning for the name, its first such row and the count."""
    low, high = spec.plausible
    values = np.atleast_1d(np.asarray(values, dtype=float))
    outside = (values < low) | (values > high)
    if not outside.any():
        return
    i = int(np.flatnonzero(outside)[0])
    unit = f" {spec.unit}" if spec.unit and spec.unit != "-" else ""
    rows = f" (row {first_row + i}; {int(outside.sum())} of {values.size} rows)"
    hint = f": {spec.hint}" if spec.hint else ""
    warnings.warn(
        f"{name} = {values[i]:g}{unit}{rows if values.size > 1 else ''} is outside the "
        f"plausible range {spec.plausible_text()} of aircraft touchdowns{hint}",
        ImplausibleInputWarning,
        stacklevel=3,
    )


def _warn_implausible(table: pd.DataFrame, first_row: int) -> None:
    """Warn of values inside their allowed range but outside any aircraft's envelope (not on a
    rig's rows: a laboratory slide has its own speeds and no sink rate)."""
    touchdowns = (table["rig.mode"] != "on").to_numpy()
    if not touchdowns.any():
        return
    rows = np.flatnonzero(touchdowns)
    for name, (_, _, spec) in REGISTRY.items():
        if spec.plausible is not None:
            values = table[name].to_numpy()[rows]
            warn_implausible(name, values, spec, first_row + int(rows[0]) if rows.size else 0)


#: parameter -> (the static option that decides whether it is read, the values that read it)
READ_ONLY_WITH: dict[str, tuple[str, tuple[str, ...]]] = {
    "t_runway": ("thermal.partition", ("contact",)),  # or the water's temperature: READ_ALSO_WITH
    "thermal.eta": ("thermal.partition", ("fixed",)),
    **{f"thermal.runway_{n}": ("thermal.partition", ("effusivity", "contact"))
       for n in ("conductivity", "density", "specific_heat")},
    "mu": ("friction.model", ("constant",)),
    **{f"friction.c{i}": ("friction.model", ("burckhardt",)) for i in (1, 2, 3, 4)},
    **{f"friction.{n}": ("friction.temperature_model", ("exponential",))
       for n in ("temp_ref", "temp_scale", "temp_floor")},
    **{f"tyre.{n}": ("tyre.wheel_model", ("ring",))
       for n in ("rim_inertia_fraction", "sidewall_stiffness", "sidewall_damping")},
    **{f"gear.strut_{n}": ("gear.strut_model", ("linear",)) for n in ("stiffness", "damping")},
    **{f"gear.strut_{n}": ("gear.strut_model", ("polytropic",))
       for n in ("area", "preload_pressure", "gas_volume", "polytropic_index",
                 "orifice_damping", "stop_stiffness")},
    "rig.load": ("rig.mode", ("on",)),
    **{name: ("tyre.lateral_model", ("brush",))
       for name in ("crab_angle", "decrab_rate", "tyre.cornering_coefficient")},
    **{name: ("friction.water_model", ("on",))
       for name in ("water_depth", "water_density", "friction.drainage_depth",
                    "friction.hydroplaning_mu", "thermal.h_water")},
    "rig.slip": ("rig.mode", ("on",)),
    **{f"gear.{name}": ("gear.bogie_model", ("on",))
       for name in ("bogie_axles", "bogie_pitch", "bogie_axle_spacing", "bogie_pivot_offset",
                    "bogie_beam_mass", "bogie_beam_inertia", "pitch_stiffness", "pitch_damping",
                    "axle")},
}  # fmt: skip


#: a second option under which a name of READ_ONLY_WITH is read too
READ_ALSO_WITH: dict[str, tuple[str, tuple[str, ...]]] = {
    "t_runway": ("friction.water_model", ("on",)),  # the water film's temperature (§18)
}


def _warn_ignored(table: pd.DataFrame, given: set[str], first_row: int) -> None:
    """One :class:`IgnoredInputWarning` per name the caller set (rows, parameter file,
    overrides: not a preset) that no row's model option reads."""
    for name in sorted(given & set(READ_ONLY_WITH)):
        option, readers = READ_ONLY_WITH[name]
        unread = ~table[option].isin(readers).to_numpy()
        if name in READ_ALSO_WITH:
            also, more = READ_ALSO_WITH[name]
            unread &= ~table[also].isin(more).to_numpy()
        if unread.all():  # a name read by some rows (a sweep over the option) is in use
            value = table[option].iloc[0]
            warnings.warn(
                f"{name} is set but {option} = {value!r} never reads it (only "
                f"{' or '.join(readers)} does): it changes no result (row {first_row})",
                IgnoredInputWarning,
                stacklevel=3,
            )


def _check_water(table: pd.DataFrame, first_row: int) -> None:
    """A ``wet_*`` or ``cobblestone_wet`` surface is a damp surface's Burckhardt curve: water on
    it would count the water twice (docs/model.md §18; the ``constant`` model takes the surface's
    runway material only)."""
    wet_curve = table["surface"].astype(str).str.contains("wet").to_numpy()
    burckhardt = (table["friction.model"] == "burckhardt").to_numpy()
    twice = wet_curve & burckhardt & (table["water_depth"].to_numpy() > 0) & (
        table["friction.water_model"] == "on").to_numpy()  # fmt: skip
    surfaces, depths = table["surface"].to_numpy(), table["water_depth"].to_numpy()
    _refuse(np.flatnonzero(twice), lambda i: (
        f"row {first_row + i}: surface = {surfaces[i]!r} with water_depth = {depths[i]:g} m "
        f"counts the water twice ({surfaces[i]} is a damp surface's friction curve): give its "
        "dry surface with the depth, or depth 0"
    ))  # fmt: skip


def _check_axle(table: pd.DataFrame, first_row: int) -> None:
    """A row's chosen axle (``gear.axle``) must be one of its bogie's."""
    on = (table["gear.bogie_model"] == "on").to_numpy()
    axle, axles = table["gear.axle"].to_numpy(), table["gear.bogie_axles"].to_numpy()
    # a one-axle gear (the A320's beside a 747 in a fleet sweep) ignores the choice
    _refuse(np.flatnonzero(on & (axles > 1) & (axle > axles)), lambda i: (
        f"row {first_row + i}: gear.axle = {axle[i]:g} is not allowed with gear.bogie_axles = "
        f"{axles[i]:g}: must be 0 (every axle) or in [1, {axles[i]:g}]"))  # fmt: skip


def _check_burckhardt(table: pd.DataFrame, first_row: int) -> None:
    """Burckhardt's mu is concave in lambda and 0 at lambda = 0, so it is >= 0 on [0, 1] exactly
    when it is at full slip: C1 (1 - exp(-C2)) >= C3. Below, friction would drive the slip."""
    c1, c2, c3 = (table[f"friction.c{k}"].to_numpy() for k in (1, 2, 3))
    full_slip = c1 * (1.0 - np.exp(-c2))
    negative = (table["friction.model"] == "burckhardt").to_numpy() & (c3 > full_slip)
    _refuse(np.flatnonzero(negative), lambda i: (
        f"row {first_row + i}: friction.c3 = {c3[i]:g} makes the Burckhardt friction negative "
        f"at full slip: must be <= friction.c1 (1 - exp(-friction.c2)) = {full_slip[i]:.4g}"
    ))  # fmt: skip


def table_params(table: pd.DataFrame) -> Params:
    """The traced columns of a resolved table as a ``Params`` of float64 host arrays, shape
    ``(rows,)`` (:func:`touchdown.execution.batch.params_batch` puts them on a device in a
    dtype)."""
    return params_from_flat({name: table[name].to_numpy(dtype=float) for name in TRACED_NAMES})


def static_groups(table: pd.DataFrame) -> list[tuple[Config, np.ndarray]]:
    """The rows of a resolved table grouped by their static configuration: ``(Config, table
    positions)`` per group, groups in the order of their first row, positions ascending."""
    groups = table.groupby(list(STATIC_NAMES), sort=False, dropna=False).indices
    ordered = sorted(groups.values(), key=lambda index: index[0])
    return [(config_of(table, index[0]), np.asarray(index)) for index in ordered]


def config_of(table: pd.DataFrame, row: int = 0) -> Config:
    """The static :class:`Config` of one row (a table position) of a resolved table."""
    return config_from_flat(table.iloc[row][list(STATIC_NAMES)].to_dict())


def single_config(table: pd.DataFrame, who: str) -> Config:
    """The one static configuration that every row of ``table`` shares; :class:`InputError`
    naming ``who`` where the rows differ in one (e.g. a fit over rows compiled together)."""
    groups = static_groups(table)
    if len(groups) > 1:
        raise InputError(f"{who}: every row must share the static options")
    return groups[0][0]


def unstable_rows(table: pd.DataFrame) -> np.ndarray:
    """Boolean mask of the rows whose thermal or mechanical step exceeds its explicit stability
    limit (:func:`touchdown.physics.stability.unstable`, per static configuration)."""
    mask = np.zeros(len(table), bool)
    for config, index in static_groups(table):
        mask[index] = stability.unstable(table_params(table.iloc[index]), config)
    return mask


def stability_error(table: pd.DataFrame, mask: np.ndarray) -> str:
    """The message refusing a table with unstable rows: the first one, its step, the limit."""
    i = int(np.flatnonzero(mask)[0])
    row = table.iloc[i]
    affected = f"({int(mask.sum())} of {len(mask)} rows affected)"
    params, config = table_params(table.iloc[[i]]), config_of(table, i)
    if stability.mechanically_unstable(params, config)[0]:
        limit = stability.mechanical_step_limit(params, config)[0]
        return (
            f"row {i}: mechanical step numerics.dt = {row['numerics.dt']:g} s is unstable for the "
            f"gear (gear.wheel_mass = {row['gear.wheel_mass']:g} kg, tyre.vertical_stiffness = "
            f"{row['tyre.vertical_stiffness']:g} N/m, the strut's stiffness and damping, the "
            f"sidewall's for a ring wheel): must be <= {limit:.4g} s {affected}"
        )
    limit = stability.thermal_step_limit(params, config)[0]
    return (
        f"row {i}: thermal step numerics.dt * numerics.thermal_every = {config.dt_thermal:g} s is "
        f"unstable for the tread grid (numerics.n_z = {config.n_z}, numerics.dz0 = "
        f"{config.dz0:g} m, numerics.depth = {config.depth:g} m): must be <= {limit:.4g} s "
        f"{affected}"
    )
