"""The row checks of a design table: each column against its registry entry, the combinations
of options and values a row may not have, and the warnings for values outside a plausible range or
ignored by the row's options (:func:`touchdown.inputs.scenarios.build_table` runs them)."""

from __future__ import annotations

import contextvars
import warnings
from collections.abc import Callable
from typing import Any

import numpy as np
import pandas as pd

from touchdown.core.errors import IgnoredInputWarning, ImplausibleInputWarning, InputError
from touchdown.core.params import (
    REGISTRY,
    Spec,
)
from touchdown.inputs.presets import (
    SPEED_RATIO,
    SPEED_RATIO_SPEC,
    check_value,
)


def plain_value(value: Any) -> Any:
    """A NumPy scalar as the Python value it holds; anything else as it is."""
    return value.item() if isinstance(value, np.generic) else value


#: where build_table's combination checks put the rows they refuse (None: they raise)
REFUSED: contextvars.ContextVar[dict[int, str] | None] = contextvars.ContextVar(
    "refused", default=None
)


def refuse(positions, message: Callable[[int], str]) -> None:
    """Refuse the rows at ``positions`` (table positions): raise for the first, or collect
    each with its message where :func:`build_table` was given ``refused``."""
    found = REFUSED.get()
    positions = [int(i) for i in positions]
    if not positions:
        return
    if found is None:
        raise InputError(message(positions[0]))
    for i in positions:
        found.setdefault(i, message(i))


def check_column(name: str, values: np.ndarray | pd.Series, first_row: int) -> None:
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
            refuse([i], lambda _, text=str(err): text)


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


def warn_implausible_columns(table: pd.DataFrame, first_row: int) -> None:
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
    **{f"gear.fore_aft_{name}": ("gear.fore_aft_model", ("elastic",))
       for name in ("frequency", "damping_ratio", "mass_factor")},
    **{f"thermal.decomposition_{name}": ("thermal.decomposition_model", ("arrhenius",))
       for name in ("energy_1", "log10_rate_1", "share_1", "energy_2", "log10_rate_2",
                    "share_2", "heat")},
}  # fmt: skip


#: a second option under which a name of READ_ONLY_WITH is read too
READ_ALSO_WITH: dict[str, tuple[str, tuple[str, ...]]] = {
    "t_runway": ("friction.water_model", ("on",)),  # the water film's temperature (§18)
}


def _read(table: pd.DataFrame, name: str) -> np.ndarray:
    """Which rows of a resolved ``table`` read ``name`` of :data:`READ_ONLY_WITH`."""
    option, readers = READ_ONLY_WITH[name]
    read = table[option].isin(readers).to_numpy().copy()
    if name in READ_ALSO_WITH:
        also, more = READ_ALSO_WITH[name]
        read |= table[also].isin(more).to_numpy()
    return read


def unread_names(table: pd.DataFrame) -> set[str]:
    """The names of :data:`READ_ONLY_WITH` that no row of a resolved ``table`` reads."""
    return {name for name in READ_ONLY_WITH if not _read(table, name).any()}


def warn_ignored(table: pd.DataFrame, given: set[str], first_row: int) -> None:
    """One :class:`IgnoredInputWarning` per name the caller set (rows, parameter file,
    overrides: not a preset) that no row's model option reads."""
    for name in sorted(given & set(READ_ONLY_WITH)):
        if not _read(table, name).any():  # a name read by some rows (a sweep) is in use
            option, readers = READ_ONLY_WITH[name]
            value = table[option].iloc[0]
            warnings.warn(
                f"{name} is set but {option} = {value!r} never reads it (only "
                f"{' or '.join(readers)} does): it changes no result (row {first_row})",
                IgnoredInputWarning,
                stacklevel=3,
            )


def check_water(table: pd.DataFrame, first_row: int) -> None:
    """A ``wet_*`` or ``cobblestone_wet`` surface is a damp surface's Burckhardt curve: water on
    it would count the water twice (docs/model.md §18; the ``constant`` model takes the surface's
    runway material only)."""
    wet_curve = table["surface"].astype(str).str.contains("wet").to_numpy()
    burckhardt = (table["friction.model"] == "burckhardt").to_numpy()
    twice = wet_curve & burckhardt & (table["water_depth"].to_numpy() > 0) & (
        table["friction.water_model"] == "on").to_numpy()  # fmt: skip
    surfaces, depths = table["surface"].to_numpy(), table["water_depth"].to_numpy()
    refuse(np.flatnonzero(twice), lambda i: (
        f"row {first_row + i}: surface = {surfaces[i]!r} with water_depth = {depths[i]:g} m "
        f"counts the water twice ({surfaces[i]} is a damp surface's friction curve): give its "
        "dry surface with the depth, or depth 0"
    ))  # fmt: skip


def check_axle(table: pd.DataFrame, first_row: int) -> None:
    """A row's chosen axle (``gear.axle``) must be one of its bogie's."""
    on = (table["gear.bogie_model"] == "on").to_numpy()
    axle, axles = table["gear.axle"].to_numpy(), table["gear.bogie_axles"].to_numpy()
    # a one-axle gear (the A320's beside a 747 in a fleet sweep) ignores the choice
    refuse(np.flatnonzero(on & (axles > 1) & (axle > axles)), lambda i: (
        f"row {first_row + i}: gear.axle = {axle[i]:g} is not allowed with gear.bogie_axles = "
        f"{axles[i]:g}: must be 0 (every axle) or in [1, {axles[i]:g}]"))  # fmt: skip


def check_beam_drag(table: pd.DataFrame, first_row: int) -> None:
    """An elastic gear's bogie spins every axle's wheel to pitch its beam with their drags
    (docs/model.md §21), but each row heats its own axle's tread only: a friction that reads
    the tread's temperature would need every axle's."""
    pitched = ((table["gear.bogie_model"] == "on") & (table["gear.bogie_axles"] > 1) & (
        table["gear.fore_aft_model"] == "elastic")).to_numpy()  # fmt: skip
    hot = (table["friction.temperature_model"] != "off").to_numpy()
    refuse(np.flatnonzero(pitched & hot), lambda i: (
        f"row {first_row + i}: friction.temperature_model = 'exponential' is not allowed with "
        "gear.bogie_model = 'on' and gear.fore_aft_model = 'elastic' (every axle's drag pitches "
        "the beam, and only the row's own axle has a tread temperature): use "
        "friction.temperature_model = 'off', or gear.fore_aft_model = 'rigid'"))  # fmt: skip


def check_burckhardt(table: pd.DataFrame, first_row: int) -> None:
    """Burckhardt's mu is concave in lambda and 0 at lambda = 0, so it is >= 0 on [0, 1] exactly
    when it is at full slip: C1 (1 - exp(-C2)) >= C3. Below, friction would drive the slip."""
    c1, c2, c3 = (table[f"friction.c{k}"].to_numpy() for k in (1, 2, 3))
    full_slip = c1 * (1.0 - np.exp(-c2))
    negative = (table["friction.model"] == "burckhardt").to_numpy() & (c3 > full_slip)
    refuse(np.flatnonzero(negative), lambda i: (
        f"row {first_row + i}: friction.c3 = {c3[i]:g} makes the Burckhardt friction negative "
        f"at full slip: must be <= friction.c1 (1 - exp(-friction.c2)) = {full_slip[i]:.4g}"
    ))  # fmt: skip
