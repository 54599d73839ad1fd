"""From user input to a validated design table: rows, the layers under them, the row checks.

Every value of every row is checked against its parameter's allowed range here, before any
computation, and a bad one raises :class:`InputError` naming the parameter, the value and the range.

Resolution order for a parameter (later wins): the built-in default (the 747-400 physical
estimate), the row's aircraft (its hardware, :mod:`touchdown.inputs.aircraft`), the preset (the
physics set, :mod:`touchdown.inputs.presets`), the parameter file, the overrides, the row's own
column. Parameters listed in :data:`touchdown.core.params.SURFACE_DERIVED` take the row's surface
value unless one of those layers sets them. A row may give ``speed_ratio`` instead of
``speed``: the ground speed over its aircraft's nominal touchdown speed.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from touchdown.core.errors import InputError
from touchdown.core.params import (
    REGISTRY,
    STATIC_NAMES,
    SURFACE_DERIVED,
    SURFACE_SPEC,
    TRACED_NAMES,
)
from touchdown.inputs import aircraft as library
from touchdown.inputs.checks import (
    REFUSED,
    _bad_rows,
    check_axle,
    check_beam_drag,
    check_burckhardt,
    check_column,
    check_water,
    refuse,
    warn_ignored,
    warn_implausible_columns,
)
from touchdown.inputs.design import static_groups
from touchdown.inputs.presets import (
    SPEED_RATIO,
    TEXT_INPUTS,
    check_name,
    check_preset_aircraft,
    check_value,
    load_param_file,
    load_preset,
)
from touchdown.inputs.surfaces import surface_values
from touchdown.physics import thermal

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
    token = REFUSED.set(refused)
    try:
        return _build_table(scenarios, preset, params, overrides, aircraft, first_row)
    finally:
        REFUSED.reset(token)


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
            check_column(name, columns[name], first_row)
    ratios = _apply_aircraft(columns, rows, given, explicit, base, preset, first_row)
    derived = [n for n in SURFACE_DERIVED if n not in explicit]
    if derived:
        codes, surfaces = pd.factorize(columns["surface"])
        implied = pd.DataFrame([surface_values(s) for s in surfaces]).iloc[codes]
        for name in derived:
            own = given[name].to_numpy() if name in given.columns else False
            columns[name] = np.where(own, columns[name], implied[name].to_numpy())
    _implied_options(columns, given, explicit)
    for name in TRACED_NAMES + STATIC_NAMES:
        check_column(name, columns[name], first_row)
        if REGISTRY[name][2].choices is None:
            columns[name] = columns[name].astype(float)
    table = pd.DataFrame(columns, index=rows.index, copy=False)  # one block per column, no copy
    if ratios is not None:
        table[SPEED_RATIO] = ratios
    check_grid(table, first_row)
    check_burckhardt(table, first_row)
    check_water(table, first_row)
    check_axle(table, first_row)
    check_beam_drag(table, first_row)
    warn_implausible_columns(table, first_row)
    warn_ignored(table, caller, first_row)
    table.attrs["set"] = sorted(explicit | set(rows.columns))
    table.attrs["caller"] = sorted(caller)  # the names not from the preset
    table.attrs["preset"] = preset
    table.attrs["resolved"] = True
    return table


#: the columns of a resolved table
TABLE_COLUMNS = frozenset(TEXT_INPUTS + TRACED_NAMES + STATIC_NAMES)


def _implied_options(columns: dict[str, Any], given: pd.DataFrame, explicit: set[str]) -> None:
    """The options a row's values imply unless a layer or the row sets them: water on the
    runway switches its model on, a crab angle the side force."""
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
            refuse(np.flatnonzero(codes == i), lambda r, text=str(err): f"row {first_row + r}: "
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
    check_column(SPEED_RATIO, np.where(has, factor, 1.0), first_row)
    nominal = np.asarray([values.get("speed", np.nan) for values in found], dtype=float)[codes]
    implied = factor * nominal
    own = given["speed"].to_numpy() if "speed" in given.columns else np.zeros(len(codes), bool)
    both = has & (own | ("speed" in explicit))
    clash = both & ~np.isclose(columns["speed"], implied, rtol=1e-6)
    speed = columns["speed"]
    refuse(np.flatnonzero(clash), lambda i: (
        f"row {first_row + i}: speed = {speed[i]:g} m/s and speed_ratio = "
        f"{factor[i]:g} (x the aircraft's touchdown speed {nominal[i]:g} m/s = "
        f"{implied[i]:g} m/s) are both given and disagree: give one"
    ))  # fmt: skip
    problem = has & _bad_rows(REGISTRY["speed"][2], implied, "speed")
    refuse(np.flatnonzero(problem), lambda i: (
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


def check_grid(table: pd.DataFrame, first_row: int) -> None:
    """Grid-level consistency that no single range can say: whole step counts, a grid deep
    enough for the reported temperature."""
    for config, index in static_groups(table):
        n = config.t_end / config.dt_thermal
        if abs(n - round(n)) > 1e-6 * max(n, 1.0) or round(n) < 1:
            refuse(index, lambda i, c=config: (
                f"row {first_row + i}: numerics.t_end = {c.t_end:g} s is not a whole number "
                f"of thermal steps (numerics.dt * numerics.thermal_every = "
                f"{c.dt_thermal:g} s): must be a positive multiple of it"
            ))  # fmt: skip
        try:
            thermal.depth_cells(config.n_z, config.depth, config.dz0)
        except ValueError as err:
            refuse(index, lambda i, text=str(err): f"row {first_row + i}: {text}")
    too_shallow = (table["thermal.report_depth"] > table["numerics.depth"]).to_numpy()
    depth, grid = table["thermal.report_depth"].to_numpy(), table["numerics.depth"].to_numpy()
    refuse(np.flatnonzero(too_shallow), lambda i: (
        f"row {first_row + i}: thermal.report_depth = {depth[i]:g} m is deeper than the grid: "
        f"must be <= numerics.depth = {grid[i]:g} m"
    ))  # fmt: skip
