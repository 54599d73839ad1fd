"""From user input to a validated design table: presets, parameter files, overrides, rows.

Every value of every row is checked against its parameter's allowed range here, before any
computation, and a bad one raises :class:`InputError` naming the parameter, the value and the range.

Resolution order for a parameter (later wins): the built-in default (the 747-400 physical
estimate), the preset, the parameter file, the overrides, the row's own column. Parameters listed
in :data:`touchdown.params.SURFACE_DERIVED` take the row's surface value unless one of those layers
sets them; likewise ``numerics.thermal_every`` is :data:`touchdown.params.CONTACT_THERMAL_EVERY`
for rows with ``thermal.partition = contact`` unless set.
"""

from __future__ import annotations

import tomllib
from collections.abc import Iterable, Mapping
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from touchdown import thermal
from touchdown.params import (
    CONTACT_THERMAL_EVERY,
    REGISTRY,
    STATIC_NAMES,
    SURFACE_DERIVED,
    SURFACE_SPEC,
    TRACED_NAMES,
    Spec,
    config_from_flat,
)
from touchdown.surfaces import SURFACES, surface_values


class InputError(ValueError):
    """Bad user input: the message names the parameter, the value and what is allowed."""


def known_names() -> tuple[str, ...]:
    return tuple(REGISTRY) + ("surface",)


def check_name(name: str, where: str = "") -> None:
    """Raise :class:`InputError` for an unknown parameter name, suggesting close ones."""
    if name in REGISTRY or name == "surface":
        return
    import difflib

    close = difflib.get_close_matches(name, known_names(), n=3)
    hint = f" (did you mean {', '.join(close)}?)" if close else ""
    raise InputError(f"{where}unknown parameter {name!r}{hint}; see `docs/model.md` for the list")


def check_value(name: str, value: Any, where: str = "") -> None:
    """Raise :class:`InputError` if ``value`` is not allowed for parameter ``name``."""
    check_name(name, where)
    if name == "surface":
        if value not in SURFACES:
            raise InputError(
                f"{where}surface = {value!r} is not allowed: must be one of {', '.join(SURFACES)}"
            )
        return
    problem = REGISTRY[name][2].check(value)
    if problem:
        raise InputError(where + problem)


def check_scalar(name: str, value: Any, low: float, high: float, *, open_low=False) -> float:
    """A solver option in [low, high] (or (low, high]), as a float; else :class:`InputError`."""
    left = "(" if open_low else "["
    allowed = f"must be in {left}{low:g}, {high:g}]"
    try:
        number = float(value)
    except (TypeError, ValueError):
        raise InputError(f"{name} = {value!r} is not a number: {allowed}") from None
    below = number <= low if open_low else number < low
    if not np.isfinite(number) or below or number > high:
        raise InputError(f"{name} = {value!r} is not allowed: {allowed}")
    return number


def check_count(name: str, value: Any, low: int, high: int) -> int:
    """A solver option that is an integer in [low, high]; else :class:`InputError`."""
    if isinstance(value, bool) or not isinstance(value, int) or not low <= value <= high:
        raise InputError(
            f"{name} = {value!r} is not allowed: must be an integer in [{low}, {high}]"
        )
    return value


# --- presets and parameter files ---------------------------------------------------------------

#: `default` is what users get: the preset fitted to the thesis reference rows (docs/validation.md)
PRESET_ALIASES = {"default": "b747-400-calibrated"}


def preset_names() -> tuple[str, ...]:
    files = resources.files("touchdown") / "presets"
    names = sorted(p.name[: -len(".toml")] for p in files.iterdir() if p.name.endswith(".toml"))
    return tuple(names) + tuple(PRESET_ALIASES)


def load_preset(name: str) -> dict[str, Any]:
    """Values of a named preset (dotted name -> value)."""
    real = PRESET_ALIASES.get(name, name)
    path = resources.files("touchdown") / "presets" / f"{real}.toml"
    if not path.is_file():
        raise InputError(
            f"preset = {name!r} is not known: must be one of {', '.join(preset_names())}"
        )
    return _flatten_toml(tomllib.loads(path.read_text()), f"preset {name!r}: ")


def load_param_file(path: str | Path) -> dict[str, Any]:
    """Values of a TOML parameter file: top-level scenario inputs and ``[group]`` tables of the
    dotted names (``[gear] wheel_mass = 184.4``). ``[meta]`` is ignored (fit records)."""
    path = Path(path)
    try:
        data = tomllib.loads(path.read_text())
    except FileNotFoundError:
        raise InputError(f"parameter file {str(path)!r} does not exist") from None
    except tomllib.TOMLDecodeError as err:
        raise InputError(f"parameter file {str(path)!r} is not valid TOML: {err}") from None
    return _flatten_toml(data, f"{path}: ")


def _flatten_toml(data: Mapping[str, Any], where: str) -> dict[str, Any]:
    flat: dict[str, Any] = {}
    for key, value in data.items():
        if key == "meta":
            continue
        if isinstance(value, Mapping):
            for sub, inner in value.items():
                flat[f"{key}.{sub}"] = inner
        else:
            flat[key] = value
    for name, value in flat.items():
        check_value(name, value, where)
    return flat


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
    first_row: int = 0,
) -> pd.DataFrame:
    """Resolve every parameter of every row into one validated table.

    Args:
        scenarios: a DataFrame, a sequence of mappings, or one mapping or Series (one row),
            whose keys are scenario inputs (``speed``, ``sink_rate``, ...) or dotted parameter
            names; None for one row of defaults. A key missing from one mapping, or a
            DataFrame's pd.NA, None or missing text, leaves that row's value to the layers below
            (a NaN number is refused).
        preset: name of a shipped preset (``default``).
        params: a TOML parameter file, or a mapping of dotted names.
        overrides: dotted name -> value applied to every row (the CLI's ``--set``).
        first_row: the number error messages give the first row (a block of a longer design).

    Returns:
        DataFrame with one column per parameter name (traced, static and ``surface``) and a
        boolean attribute ``table.attrs["set"]`` listing the names given explicitly.
    """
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
    explicit: set[str] = set()
    for where, values in layers:
        for name, value in values.items():
            check_value(name, value, where)
            base[name] = value
            explicit.add(name)

    # columns are assembled apart and framed once: a DataFrame insert per column cost ~50 ms
    # a call, half of a one-row simulate. Text columns stay Series (pandas' string arrays:
    # broadcasting and factorising a million of them as Python objects took seconds).
    columns: dict[str, Any] = {}
    for name in ("surface",) + TRACED_NAMES + STATIC_NAMES:
        if name in rows.columns:
            values = pd.Series(rows[name].where(given[name], base[name]).to_numpy(), rows.index)
        else:
            values = pd.Series(base[name], index=rows.index)
        text = name == "surface" or REGISTRY[name][2].choices is not None
        columns[name] = values if text else values.to_numpy()
    _check_column("surface", columns["surface"], first_row)
    derived = [n for n in SURFACE_DERIVED if n not in explicit]
    if derived:
        codes, surfaces = pd.factorize(columns["surface"])
        implied = pd.DataFrame([surface_values(s) for s in surfaces]).iloc[codes]
        for name in derived:
            own = given[name].to_numpy() if name in given.columns else False
            columns[name] = np.where(own, columns[name], implied[name].to_numpy())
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
    _check_grid(table, first_row)
    _check_burckhardt(table, first_row)
    table.attrs["set"] = sorted(explicit | set(rows.columns))
    return table


def _plain(value: Any) -> Any:
    return value.item() if isinstance(value, np.generic) else value


def _check_column(name: str, values: np.ndarray | pd.Series, first_row: int) -> None:
    """:func:`check_value` on every row of one column, naming the first bad row.

    Vectorised, because a million-row sweep must not spend minutes here: a column of numbers is
    compared with its range in one pass, and anything else is checked once per distinct value.
    The message comes from :func:`check_value` itself, so it is the one a single row gets.
    """
    bad = np.flatnonzero(_bad_rows(REGISTRY[name][2] if name != "surface" else None, values))
    values = np.asarray(values, dtype=object) if bad.size else values
    for i in bad:  # the mask may be wider than check_value (never narrower)
        check_value(name, _plain(values[i]), f"row {first_row + i}: ")


def _bad_rows(spec: Spec | None, values: np.ndarray | pd.Series) -> np.ndarray:
    """Mask of the rows :func:`check_value` may refuse (``spec`` None: the surface name)."""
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
        flagged = [value not in SURFACES for value in distinct]
    else:
        flagged = [spec.check(_plain(value)) is not None for value in distinct]
    return np.asarray(flagged, dtype=bool)[codes]


def _check_grid(table: pd.DataFrame, first_row: int) -> None:
    """Grid-level consistency that no single range can say: whole step counts, a grid deep
    enough for the reported temperature."""
    for i, row in table[list(STATIC_NAMES)].drop_duplicates().iterrows():
        config = config_from_flat(row.to_dict())
        n = config.t_end / config.dt_thermal
        if abs(n - round(n)) > 1e-6 * max(n, 1.0) or round(n) < 1:
            raise InputError(
                f"row {first_row + i}: numerics.t_end = {config.t_end:g} s is not a whole number "
                f"of thermal steps (numerics.dt * numerics.thermal_every = "
                f"{config.dt_thermal:g} s): must be a positive multiple of it"
            )
        try:
            thermal.depth_cells(config.n_z, config.depth, config.dz0)
        except ValueError as err:
            raise InputError(f"row {first_row + i}: {err}") from None
    too_shallow = table["thermal.report_depth"] > table["numerics.depth"]
    if too_shallow.any():
        i = int(np.flatnonzero(too_shallow)[0])
        depth, grid = table["thermal.report_depth"].iloc[i], table["numerics.depth"].iloc[i]
        raise InputError(
            f"row {first_row + i}: thermal.report_depth = {depth:g} m is deeper than the grid: "
            f"must be <= numerics.depth = {grid:g} m"
        )


def _check_burckhardt(table: pd.DataFrame, first_row: int) -> None:
    """Burckhardt's mu is concave in lambda and 0 at lambda = 0, so it is >= 0 on [0, 1] exactly
    when it is at full slip: C1 (1 - exp(-C2)) >= C3. Below, friction would drive the slip."""
    c1, c2, c3 = (table[f"friction.c{k}"].to_numpy() for k in (1, 2, 3))
    full_slip = c1 * (1.0 - np.exp(-c2))
    negative = (table["friction.model"] == "burckhardt").to_numpy() & (c3 > full_slip)
    if negative.any():
        i = int(np.flatnonzero(negative)[0])
        raise InputError(
            f"row {first_row + i}: friction.c3 = {c3[i]:g} makes the Burckhardt friction negative "
            f"at full slip: must be <= friction.c1 (1 - exp(-friction.c2)) = {full_slip[i]:.4g}"
        )


def thermal_step_limit(table: pd.DataFrame) -> np.ndarray:
    """Largest stable thermal step [s] of each row (see :func:`thermal.stable_thermal_step`)."""
    limits = np.empty(len(table))
    for _, group in table.groupby(["numerics.n_z", "numerics.depth", "numerics.dz0"]):
        n_z, depth, dz0 = group.iloc[0][["numerics.n_z", "numerics.depth", "numerics.dz0"]]
        cells = thermal.depth_cells(int(n_z), float(depth), float(dz0))
        limits[group.index.to_numpy()] = thermal.stable_thermal_step(
            cells,
            group["thermal.tread_conductivity"].to_numpy(),
            group["thermal.tread_density"].to_numpy(),
            group["thermal.tread_specific_heat"].to_numpy(),
            group["thermal.h_air"].to_numpy(),
        )
    return limits


def _strut_linearised(table: pd.DataFrame) -> tuple[np.ndarray, np.ndarray]:
    """(stiffness [N/m], damping [N s/m]) of the strut for the step checks: the linear strut's
    own; the polytropic strut's top-out stop plus its gas spring at full extension, and its
    orifice as the damping 2 c_q |s'| at a strut speed of the sink rate (at least 1 m/s)."""
    t = table
    gas = (
        t["gear.strut_polytropic_index"] * t["gear.strut_preload_pressure"]
        * t["gear.strut_area"] ** 2 / t["gear.strut_gas_volume"]
    ).to_numpy()  # fmt: skip
    stop = t["gear.strut_stop_stiffness"].to_numpy()
    orifice = 2.0 * t["gear.strut_orifice_damping"].to_numpy() * np.maximum(t["sink_rate"], 1.0)
    polytropic = (t["gear.strut_model"] == "polytropic").to_numpy()
    stiffness = np.where(polytropic, stop + gas, t["gear.strut_stiffness"].to_numpy())
    return stiffness, np.where(polytropic, orifice, t["gear.strut_damping"].to_numpy())


def _gear_step_radius(table: pd.DataFrame, dt: np.ndarray) -> np.ndarray:
    """Spectral radius of one symplectic Euler gear step of length ``dt`` (MODEL.md section 4),
    linearised with the tyre on the ground: (x, v) -> A (x, v) with
    A = [[I - h^2 B, h (I - h D)], [-h B, I - h D]], B and D the stiffness and damping matrices
    over the masses (the strut: :func:`_strut_linearised`)."""
    t = table
    k_s, c_s = _strut_linearised(t)
    k_t, c_t = t["tyre.vertical_stiffness"].to_numpy(), t["tyre.vertical_damping"].to_numpy()
    per_mass = np.stack([1.0 / t["mass"].to_numpy(), 1.0 / t["gear.wheel_mass"].to_numpy()], 1)

    def over_mass(strut, tyre):  # (rows, 2, 2), body then axle: M^-1 [[s, -s], [-s, s + t]]
        matrix = np.stack([np.stack([strut, -strut], 1), np.stack([-strut, strut + tyre], 1)], 1)
        return matrix * per_mass[:, :, None]

    h, eye = np.asarray(dt, dtype=float)[:, None, None], np.eye(2)
    b, d = over_mass(k_s, k_t), over_mass(c_s, c_t)
    step = np.concatenate(
        [
            np.concatenate([eye - h * h * b, h * (eye - h * d)], 2),
            np.concatenate([-h * b, eye - h * d], 2),
        ],
        1,
    )
    return np.abs(np.linalg.eigvals(step)).max(axis=1)


def _oscillator_step_limit(w2: np.ndarray, g: np.ndarray) -> np.ndarray:
    """Largest symplectic Euler step [s] for x'' = -w2 x - g x': h^2 w2 + 2 h g < 4."""
    return 4.0 / (g + np.sqrt(g * g + 4.0 * w2))


def _sidewall_step_limit(table: pd.DataFrame) -> np.ndarray:
    """The ring's torsional mode (twist, I_eff = I_ring I_rim / I); inf for the rigid wheel."""
    inertia, rim = table["tyre.inertia"].to_numpy(), table["tyre.rim_inertia_fraction"].to_numpy()
    effective = inertia * rim * (1.0 - rim)
    limit = _oscillator_step_limit(
        table["tyre.sidewall_stiffness"].to_numpy() / effective,
        table["tyre.sidewall_damping"].to_numpy() / effective,
    )
    return np.where((table["tyre.wheel_model"] == "ring").to_numpy(), limit, np.inf)


def mechanically_unstable(table: pd.DataFrame) -> np.ndarray:
    """Rows whose mechanical step numerics.dt makes the explicit gear or sidewall step amplify
    (never a rig row: it has no gear). The eigenvalues are computed only where a cheap bound
    (Gershgorin on the two masses, each mode's oscillator limit) leaves doubt."""
    dt = table["numerics.dt"].to_numpy()
    rig = (table["rig.mode"] == "on").to_numpy()
    unstable = ~rig & (dt > _sidewall_step_limit(table))
    m, body = table["gear.wheel_mass"].to_numpy(), table["mass"].to_numpy()
    (k, c), cross = _strut_linearised(table), 1.0 / np.sqrt(m * body)
    k_t, c_t = (
        table["tyre.vertical_stiffness"].to_numpy(),
        table["tyre.vertical_damping"].to_numpy(),
    )
    bound = _oscillator_step_limit(
        np.maximum((k + k_t) / m + k * cross, k / body + k * cross),
        np.maximum((c + c_t) / m + c * cross, c / body + c * cross),
    )
    doubt = np.flatnonzero(~rig & ~unstable & (dt > 0.5 * bound))
    if doubt.size:
        rows = table.iloc[doubt].reset_index(drop=True)
        unstable[doubt] = _gear_step_radius(rows, dt[doubt]) > 1.0 + 1e-9
    return unstable


def mechanical_step_limit(row: pd.DataFrame) -> float:
    """Largest stable numerics.dt [s] of a one-row table (bisection on the gear step's spectral
    radius, and the sidewall limit)."""
    low, high = 0.0, float(row["numerics.dt"].iloc[0])
    for _ in range(60):  # an unstable high end
        if _gear_step_radius(row, np.array([high]))[0] > 1.0 + 1e-9:
            break
        low, high = high, 2.0 * high
    for _ in range(50):
        mid = 0.5 * (low + high)
        low, high = (
            (mid, high) if _gear_step_radius(row, np.array([mid]))[0] <= 1.0 + 1e-9 else (low, mid)
        )
    return min(low, float(_sidewall_step_limit(row)[0]))


def unstable_rows(table: pd.DataFrame) -> np.ndarray:
    """Boolean mask of rows whose thermal or mechanical step exceeds its explicit stability
    limit (:func:`thermal_step_limit`, :func:`mechanically_unstable`)."""
    step = table["numerics.dt"].to_numpy() * table["numerics.thermal_every"].to_numpy()
    return (step > thermal_step_limit(table) * (1 + 1e-12)) | mechanically_unstable(table)


def stability_error(table: pd.DataFrame, mask: np.ndarray) -> str:
    i = int(np.flatnonzero(mask)[0])
    row = table.iloc[i]
    affected = f"({int(mask.sum())} of {len(mask)} rows affected)"
    one = table.iloc[[i]].reset_index(drop=True)
    if mechanically_unstable(one)[0]:
        return (
            f"row {i}: mechanical step numerics.dt = {row['numerics.dt']:g} s is unstable for the "
            f"gear (gear.wheel_mass = {row['gear.wheel_mass']:g} kg, tyre.vertical_stiffness = "
            f"{row['tyre.vertical_stiffness']:g} N/m, the strut's stiffness and damping, the "
            f"sidewall's for a ring wheel): must be <= {mechanical_step_limit(one):.4g} s "
            f"{affected}"
        )
    limit = thermal_step_limit(one)[0]
    step = row["numerics.dt"] * row["numerics.thermal_every"]
    return (
        f"row {i}: thermal step numerics.dt * numerics.thermal_every = {step:g} s is unstable for "
        f"the tread grid (numerics.n_z = {int(row['numerics.n_z'])}, numerics.dz0 = "
        f"{row['numerics.dz0']:g} m, numerics.depth = {row['numerics.depth']:g} m): must be <= "
        f"{limit:.4g} s {affected}"
    )
