"""Calibration and validation against reference results (``touchdown calibrate`` / ``validate``).

A reference file is a CSV whose columns name scenario inputs or dotted parameters (the rows to
simulate), section-10 metrics (the values to match) and anything else (carried through, e.g. the
thesis's own ω0). :func:`validate` puts model and reference side by side; :func:`calibrate` fits
chosen traced parameters with optax's L-BFGS through the simulator.

Residuals are scaled by each metric's target band (:data:`TOLERANCES`): |r| <= 1 means "inside the
band", and the loss is the weighted mean of r^2 over every (row, metric) with a reference value.
Each fitted parameter x lives in a physical range [lo, hi] through x = lo + (hi - lo) sigmoid(z);
the optimiser works on z. The gradient of the loss is J^T r with the Jacobian J from forward mode
(one tangent per fitted parameter: cheap for a handful), wired in through a custom VJP so that the
line search's reverse-mode calls never trace a reverse pass through the 20 000-step scan.
"""

from __future__ import annotations

import difflib
import hashlib
import math
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import jax
import jax.numpy as jnp
import numpy as np
import pandas as pd

from touchdown._version import __version__
from touchdown.core.errors import InputError
from touchdown.core.params import (
    INPUT_NAMES,
    REGISTRY,
    TRACED_NAMES,
    params_from_flat,
    params_to_flat,
)
from touchdown.execution import runtime
from touchdown.execution.batch import (
    SimulateJob,
    batched_kernel,
    params_batch,
    refuse_every_axle,
    refuse_unstable,
    simulate,
)
from touchdown.execution.options import RunOptions
from touchdown.execution.uncertainty import given_names, with_uncertainty
from touchdown.inputs.aircraft import DEFAULT_AIRCRAFT
from touchdown.inputs.presets import PRESET_ALIASES, check_scalar, load_preset
from touchdown.inputs.scenarios import build_table, config_of, plain_value, static_groups
from touchdown.physics.simulate import METRICS
from touchdown.physics.tyre import with_static_footprint
from touchdown.studies._optimise import forward_mode_loss, lbfgs
from touchdown.studies.rig import rig_duration

#: metric -> (kind, tolerance): the residual scale. "rise": relative to the rise above the initial
#: tread temperature; "rel": relative to the reference value; "abs": in the metric's unit.
TOLERANCES: dict[str, tuple[str, float]] = {
    "peak_temp_c": ("rise", 0.10),
    "peak_surface_temp_c": ("rise", 0.10),
    "wear_g": ("rel", 0.10),
    "max_omega_rad_s": ("rel", 0.05),
    "min_omega_rad_s": ("abs", 5.0),
    "full_skid_time_s": ("abs", 0.01),
    "skid_time_s": ("abs", 0.03),
    "full_skid_distance_m": ("abs", 0.75),
    "skid_distance_m": ("abs", 2.25),
    "max_slip": ("abs", 0.05),
}
#: metrics fitted when none are named: the ones the issue sets targets for
DEFAULT_METRICS = (
    "peak_temp_c",
    "wear_g",
    "max_omega_rad_s",
    "min_omega_rad_s",
    "full_skid_time_s",
    "skid_time_s",
)
#: with ``band_weight`` > 0 the loss also penalises residuals beyond this share of their band
#: (|r| > 0.9), so a fit prefers every metric inside its target over a smaller sum of squares
BAND_MARGIN = 0.9

#: physical ranges of the parameters one would fit (others need explicit bounds)
DEFAULT_BOUNDS: dict[str, tuple[float, float]] = {
    "tyre.inertia": (10.0, 200.0),
    "tyre.rim_inertia_fraction": (0.05, 0.6),
    "tyre.sidewall_stiffness": (1e5, 1e8),
    "tyre.sidewall_damping": (10.0, 1e5),
    "tyre.vertical_stiffness": (5e5, 5e6),
    "thermal.report_depth": (2e-4, 4e-3),
    "thermal.report_length": (0.05, 3.5),
    "thermal.eta": (0.1, 1.0),
    "wear.archard_k": (1e-5, 1e-2),
    "mu": (0.3, 1.0),
}


# --- reference files -----------------------------------------------------------------------------

#: a rig row's test length (rig rows only): its sliding distance [m] or its time [s]
RIG_DURATION = ("rig_distance_m", "rig_time_s")
#: the set of the rows of a file without a ``group`` column
DEFAULT_GROUP = "reference"


@dataclass(frozen=True)
class Reference:
    """A parsed reference file: one or more reference sets (the ``group`` column)."""

    path: str
    sha256: str
    cases: list[str]
    groups: tuple[str, ...]  # the set of each row
    inputs: pd.DataFrame  # scenario inputs and dotted parameters, one row per case (NA: default)
    metrics: pd.DataFrame  # reference metric values (NaN: not given)
    carried: pd.DataFrame  # other columns, carried into the side-by-side table
    durations: pd.DataFrame  # RIG_DURATION columns given (NaN: not given)
    presets: tuple[str, ...]  # the parameter set each row is validated on (``preset``)

    @property
    def group_names(self) -> tuple[str, ...]:
        return tuple(dict.fromkeys(self.groups))


def default_reference_path() -> Path:
    """The reference sets shipped with the package (docs/validation.md)."""
    return Path(__file__).parents[1] / "data" / "reference_sets.csv"


def read_reference(path: str | Path | None = None) -> Reference:
    """Read and check a reference CSV (None: the shipped reference sets)."""
    path = Path(path) if path is not None else default_reference_path()
    try:
        raw = path.read_bytes()
    except FileNotFoundError:
        raise InputError(f"reference file {str(path)!r} does not exist") from None
    except IsADirectoryError:
        raise InputError(f"reference file {str(path)!r} is a directory, not a CSV file") from None
    try:
        frame = pd.read_csv(path)
        names = [c for c in ("case", "group", "preset") if c in frame.columns]
        if names:  # names stay text: a set called "NA" or "1" is that; an empty cell is none
            text = pd.read_csv(path, usecols=names, dtype=str, keep_default_na=False)
            for column in names:
                frame[column] = text[column].where(text[column].str.strip() != "", None)
    except pd.errors.EmptyDataError:
        raise InputError(f"reference file {str(path)!r} is empty: it needs a header row") from None
    except (pd.errors.ParserError, UnicodeDecodeError) as err:
        first = str(err).strip().splitlines()[0]
        raise InputError(f"reference file {str(path)!r} is not a CSV table: {first}") from None
    if frame.empty:
        raise InputError(f"reference file {str(path)!r} has no rows")
    known_inputs = set(INPUT_NAMES) | set(REGISTRY)
    inputs, metrics, carried = [], [], []
    for column in frame.columns:
        if column in ("case", "group", "preset") or column in RIG_DURATION:
            continue
        if column in known_inputs:
            inputs.append(column)
        elif column in METRICS:
            metrics.append(column)
        else:
            close = difflib.get_close_matches(
                column, [*known_inputs, *METRICS, *RIG_DURATION], n=1, cutoff=0.85
            )
            if close:
                raise InputError(
                    f"{path}: column {column!r} is not a scenario input, parameter or metric: "
                    f"did you mean {close[0]!r}? (rename it, or it would be silently ignored)"
                )
            carried.append(column)
    if not metrics:
        raise InputError(f"{path}: no metric columns: name at least one of {', '.join(METRICS)}")
    cases = (
        frame["case"].astype(str).tolist()
        if "case" in frame.columns
        else [f"row {i}" for i in range(len(frame))]
    )
    groups = (
        tuple(frame["group"].fillna(DEFAULT_GROUP).astype(str))
        if "group" in frame.columns
        else (DEFAULT_GROUP,) * len(frame)
    )
    for name in groups:
        if not name or any(c in name for c in "@,=: "):
            raise InputError(f"{path}: group {name!r}: a group name is one word without @,=: ")
    if "group" in frame.columns and frame["group"].isna().any() and (
        frame["group"] == DEFAULT_GROUP
    ).any():
        raise InputError(
            f"{path}: rows without a group are set {DEFAULT_GROUP!r}, which another row names "
            "itself: give every row its group"
        )
    presets = (
        tuple(frame["preset"].fillna("default").astype(str))
        if "preset" in frame.columns
        else ("default",) * len(frame)
    )
    for name in dict.fromkeys(presets):
        load_preset(name)  # an unknown preset is refused here, before any work
    given = frame[inputs].copy()
    for column in given.columns:  # an empty cell of a number column: the default for that row
        if given[column].dtype.kind == "f" and given[column].isna().any():
            given[column] = given[column].astype("Float64")
    try:
        durations = frame[[c for c in RIG_DURATION if c in frame.columns]].astype(float)
    except ValueError as err:
        message = f"{path}: a rig length column holds a value that is not a number: {err}"
        raise InputError(message) from None
    try:
        values = frame[metrics].astype(float)
    except ValueError as err:
        message = f"{path}: a metric column holds a value that is not a number: {err}"
        raise InputError(message) from None
    return Reference(
        path=str(path),
        sha256=hashlib.sha256(raw).hexdigest(),
        cases=cases,
        groups=groups,
        inputs=given,
        metrics=values,
        carried=frame[carried].copy(),
        durations=durations,
        presets=presets,
    )


def reference_table(
    ref: Reference,
    *,
    preset: str | None = "default",
    params: str | Path | Mapping[str, Any] | None = None,
    overrides: Mapping[str, Any] | None = None,
) -> pd.DataFrame:
    """The resolved table of a reference's rows, each on ``preset`` (None: the row's own
    ``preset`` column, ``default`` where it has none); a rig row (``rig.mode = on``) simulated
    for its ``rig_distance_m`` or ``rig_time_s`` (:func:`touchdown.studies.rig.rig_duration`)."""
    presets = ref.presets if preset is None else (preset,) * len(ref.cases)

    def resolve(inputs: pd.DataFrame) -> pd.DataFrame:
        parts, positions = [], []
        for name in dict.fromkeys(presets):
            rows = np.flatnonzero(np.asarray(presets) == name)
            parts.append(build_table(inputs.iloc[rows], preset=name, params=params,
                                     overrides=overrides))  # fmt: skip
            positions.append(rows)
        if len(parts) == 1:
            return parts[0]
        order = np.argsort(np.concatenate(positions), kind="stable")
        table = pd.concat(parts, ignore_index=True).iloc[order].reset_index(drop=True)
        table.attrs = {"set": sorted(set().union(*(p.attrs["set"] for p in parts))),
                       "resolved": True}  # fmt: skip
        return table

    table = resolve(ref.inputs)
    refuse_every_axle(table, "calibrate: the references")
    rig = (table["rig.mode"] == "on").to_numpy()
    length = ref.durations.notna().to_numpy().any(axis=1)  # (rows,), False without the columns
    for i in np.flatnonzero(length & ~rig):
        raise InputError(
            f"{ref.path}: case {ref.cases[i]!r} gives a rig test length but rig.mode is not on"
        )
    for i in np.flatnonzero(rig & ~length):
        raise InputError(
            f"{ref.path}: case {ref.cases[i]!r} is a rig test: give its rig_distance_m or "
            "rig_time_s"
        )
    if not rig.any():
        return table
    for i in np.flatnonzero(rig):
        for name in ("numerics.t_end", "numerics.t_max"):
            if name in ref.inputs and pd.notna(ref.inputs[name].iloc[i]):
                raise InputError(f"{ref.path}: case {ref.cases[i]!r} is a rig test: its length "
                                 f"sets its time; give no {name}")  # fmt: skip
    step = (table["numerics.dt"] * table["numerics.thermal_every"]).to_numpy()
    inputs = ref.inputs.copy()
    for name in ("numerics.t_end", "numerics.t_max"):  # a touchdown row keeps its own
        column = inputs[name] if name in inputs else pd.Series([pd.NA] * len(inputs))
        inputs[name] = pd.array(column.tolist(), dtype="Float64")
    for i in np.flatnonzero(rig):
        distance, time_ = (ref.durations[c].iloc[i] if c in ref.durations else np.nan
                           for c in RIG_DURATION)  # fmt: skip
        t_end = float(
            rig_duration(
                table["speed"].to_numpy()[i : i + 1],
                distance=None if np.isnan(distance) else float(distance),
                time=None if np.isnan(time_) else float(time_),
                dt_thermal=step[i : i + 1],
            )[0]
        )
        # a rig holds its slip: never run longer than its length
        inputs.loc[i, ["numerics.t_end", "numerics.t_max"]] = t_end
    return resolve(inputs)


def band_scale(metric: str, reference: np.ndarray, t_tread0: np.ndarray) -> np.ndarray:
    """A metric's target band (:data:`TOLERANCES`), the residual's unit: |error| <= scale is
    inside the band."""
    kind, tol = TOLERANCES.get(metric, ("rel", 0.10))
    return tol * band_base(metric, reference, t_tread0)


def band_base(metric: str, reference: np.ndarray, t_tread0: np.ndarray) -> np.ndarray:
    """What a metric's relative error is relative to: the rise above the initial tread
    temperature (``rise`` metrics), the reference value (``rel``), 1 in the metric's unit
    (``abs``)."""
    kind, _ = TOLERANCES.get(metric, ("rel", 0.10))
    if kind == "rise":
        return np.maximum(np.abs(reference - t_tread0), 1.0)
    if kind == "rel":
        return np.maximum(np.abs(reference), 1e-12)
    return np.ones_like(reference)


def side_by_side(reference: Reference, model: pd.DataFrame, t_tread0=None) -> pd.DataFrame:
    """One row per case: its set, inputs, carried columns, and per metric ``_ref``, ``_model``,
    ``_error`` (model - reference), ``_rel_error`` (the error relative to what the metric's band
    is judged on: the rise above ``t_tread0`` for temperatures, the reference value for ``rel``
    metrics; none for ``abs`` metrics) and ``_band`` (the error in units of its band: inside
    where |band| <= 1)."""
    if t_tread0 is None:  # the model frame shows it where a row set it
        t_tread0 = model["t_tread0"] if "t_tread0" in model else REGISTRY["t_tread0"][2].default
    t0 = np.broadcast_to(np.asarray(t_tread0, dtype=float), (len(model),))
    out = pd.DataFrame(
        {"case": reference.cases, "group": list(reference.groups), "preset": reference.presets}
    )
    for column in reference.inputs.columns:
        out[column] = reference.inputs[column].to_numpy()
    for column in reference.carried.columns:
        out[column] = reference.carried[column].to_numpy()
    for metric in reference.metrics.columns:
        ref = reference.metrics[metric].to_numpy()
        value = model[metric].to_numpy(dtype=float)
        kind, _ = TOLERANCES.get(metric, ("rel", 0.10))
        out[f"{metric}_ref"] = ref
        out[f"{metric}_model"] = value
        out[f"{metric}_error"] = value - ref
        base = band_base(metric, ref, t0)
        exact = (ref - t0 != 0) if kind == "rise" else (ref != 0)
        relative = (value - ref) / base
        out[f"{metric}_rel_error"] = np.where(exact & (kind != "abs"), relative, np.nan)
        out[f"{metric}_band"] = (value - ref) / band_scale(metric, ref, t0)
    out["status"] = model["status"].to_numpy()
    return out


def validate(
    reference: str | Path | Reference | None = None,
    *,
    preset: str | None = None,
    params: str | Path | Mapping[str, Any] | None = None,
    overrides: Mapping[str, Any] | None = None,
    precision: str | None = None,
    uncertainty: int | None = None,
) -> pd.DataFrame:
    """Simulate the reference rows and return :func:`side_by_side`: every row on ``preset``, or
    (None) on its own ``preset`` column (each set on the parameters fitted for it: the FE rows
    on the FE-equivalent preset, a measurement on the aircraft's). With ``uncertainty`` = N,
    also each metric's 5 / 50 / 95 % quantiles over N parameter sets drawn from what the row's
    preset does not know exactly (``peak_temp_c_model_q05`` ...;
    :mod:`touchdown.execution.uncertainty`),
    the parameters a reference row sets itself left as they are."""
    ref = reference if isinstance(reference, Reference) else read_reference(reference)
    table = reference_table(ref, preset=preset, params=params, overrides=overrides)
    model = simulate(table, precision=precision)
    out = side_by_side(ref, model, table["t_tread0"].to_numpy())
    if preset is not None:
        out["preset"] = preset
    if uncertainty is None:
        return out
    metrics = list(ref.metrics.columns)
    exclude = given_names(ref.inputs, params, overrides)
    presets = np.asarray(ref.presets if preset is None else (preset,) * len(ref.cases))
    for name in dict.fromkeys(presets):  # each row's draws from its own preset
        rows = np.flatnonzero(presets == name)
        options = RunOptions(preset=name, params=params, overrides=overrides,
                             precision=precision)  # fmt: skip
        part = table.iloc[rows].reset_index(drop=True)
        part.attrs = table.attrs
        summary = with_uncertainty(lambda t, o=options: SimulateJob()(t, o), part, uncertainty,
                                   metrics, preset=name, exclude=exclude,
                                   nominal=model.iloc[rows].reset_index(drop=True))  # fmt: skip
        for metric in metrics:
            for q in ("q05", "q50", "q95"):
                column = f"{metric}_model_{q}"
                if column not in out:
                    out[column] = np.nan
                out.loc[rows, column] = summary[f"{metric}_{q}"].to_numpy()
        for column in ("uncertainty_draws", "uncertainty_not_ok"):
            if column not in out:
                out[column] = np.nan
            out.loc[rows, column] = summary[column].to_numpy()
    return out


# --- fitting -------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Fitted:
    """One fitted number: a traced parameter, shared by every reference set (``group`` None:
    transferable physics) or one set's own (``NAME@GROUP``: its set-up or observation)."""

    name: str
    group: str | None = None

    @property
    def label(self) -> str:
        return self.name if self.group is None else f"{self.name}@{self.group}"


def parse_fit(names: Sequence[str], groups: Sequence[str]) -> list[Fitted]:
    """``NAME`` or ``NAME@GROUP`` per entry, checked against the registry and the sets."""
    fitted: list[Fitted] = []
    for text in names:
        name, at, group = str(text).strip().partition("@")
        if name not in REGISTRY:
            close = difflib.get_close_matches(name, list(REGISTRY), n=1)
            hint = f": did you mean {close[0]!r}?" if close else ""
            raise InputError(f"--fit {name!r} is not a parameter{hint}")
        if name not in TRACED_NAMES:
            raise InputError(f"--fit {name!r} is a static option and cannot be fitted")
        if at and group not in groups:
            raise InputError(
                f"--fit {text!r}: the reference has no set {group!r} (its sets: "
                f"{', '.join(groups)})"
            )
        item = Fitted(name, group if at else None)
        if item in fitted:
            raise InputError(f"--fit {item.label!r} is named twice")
        fitted.append(item)
    if not fitted:
        raise InputError("--fit: name at least one parameter to fit")
    return fitted


def _bounds_for(name: str, bounds: Mapping[str, Sequence[float]] | None, label: str):
    if bounds and label in bounds:
        lo, hi = (float(b) for b in bounds[label])
    elif bounds and name in bounds:
        lo, hi = (float(b) for b in bounds[name])
    elif name in DEFAULT_BOUNDS:
        lo, hi = DEFAULT_BOUNDS[name]
    else:
        raise InputError(
            f"--fit {label}: no default physical range: give bounds for it "
            f"(known: {', '.join(DEFAULT_BOUNDS)})"
        )
    spec = REGISTRY[name][2]
    for b in (lo, hi):
        error = spec.check(b)
        if error:
            raise InputError(f"bounds of {label}: {error}")
    if not lo < hi:
        raise InputError(f"bounds of {label} = [{lo:g}, {hi:g}]: low must be < high")
    return lo, hi


@dataclass(frozen=True)
class Objective:
    """The fit as functions of the unconstrained vector z (one entry per fitted parameter)."""

    fit: tuple[str, ...]  # labels: NAME or NAME@GROUP
    fitted: tuple[Fitted, ...]
    metrics: tuple[str, ...]
    weights: dict[str, float]
    bounds: dict[str, tuple[float, float]]  # label -> range
    fixed: dict[str, Any]
    reference: Reference
    table: pd.DataFrame  # the resolved reference rows
    preset: str
    params: Any  # parameter file or mapping under the fixed settings
    z0: Any
    values_of: Callable  # z -> parameter values
    residuals: Callable  # z -> (rows, metrics) scaled, weighted residuals (0 where not given)
    given: np.ndarray  # (rows, metrics): the residuals that count
    loss: Callable  # z -> mean squared residual (+ band penalty); gradient from forward mode
    band_weight: float = 0.0


def objective(
    reference: str | Path | Reference | None,
    fit: Sequence[str],
    *,
    metrics: Sequence[str] | None = None,
    weights: Mapping[str, float] | None = None,
    bounds: Mapping[str, Sequence[float]] | None = None,
    start: Mapping[str, float] | None = None,
    preset: str = "default",
    params: str | Path | Mapping[str, Any] | None = None,
    overrides: Mapping[str, Any] | None = None,
    band_weight: float = 0.0,
) -> Objective:
    """Check the inputs of a fit and build its loss (see :func:`calibrate`). It computes in
    float64: call it in JAX's 64-bit mode (``with touchdown.runtime.float64():``, which
    :func:`calibrate` does for itself)."""
    if not jax.config.jax_enable_x64:
        raise InputError(
            "objective needs 64-bit JAX: call it inside `with touchdown.runtime.float64():` "
            "(touchdown.studies.calibrate scopes it itself)"
        )
    if not isinstance(preset, str):
        raise InputError(
            f"preset = {preset!r}: a fit runs every row on one named preset (the reference's "
            "preset column is what validate runs each row on)"
        )
    ref = reference if isinstance(reference, Reference) else read_reference(reference)
    fitted = parse_fit(fit, ref.group_names)
    labels = [f.label for f in fitted]
    chosen = list(metrics) if metrics else [m for m in DEFAULT_METRICS if m in ref.metrics]
    for metric in chosen:
        if metric not in ref.metrics.columns:
            raise InputError(
                f"metric {metric!r} is not a column of {ref.path} "
                f"(its metrics: {', '.join(ref.metrics.columns)})"
            )
    for metric, weight in (weights or {}).items():
        if metric not in chosen:
            raise InputError(
                f"--weights {metric!r} is not a fitted metric (fitted: {', '.join(chosen)})"
            )
        check_scalar(f"--weights {metric}", weight, 0.0, 1e6)
    weights = {m: float((weights or {}).get(m, 1.0)) for m in chosen}
    if not any(weights.values()):
        raise InputError("--weights: every weight is 0, so there is nothing to fit")
    limits = {f.label: _bounds_for(f.name, bounds, f.label) for f in fitted}
    for name, value in (start or {}).items():
        if name not in labels:
            raise InputError(
                f"--start {name!r} is not a fitted parameter (fitted: {', '.join(labels)})"
            )
        low, high = limits[name]
        check_scalar(f"--start {name}", value, low, high)  # inside the fit's bounds
    if not (math.isfinite(band_weight) and band_weight >= 0):
        raise InputError(f"band_weight = {band_weight!r} is not allowed: must be >= 0")
    fixed = dict(overrides or {})

    table = reference_table(ref, preset=preset, params=params, overrides=fixed)
    refuse_unstable(table)
    groups = np.asarray(ref.groups)
    # shared values first, then each set's own, which win on that set's rows
    order = sorted(range(len(fitted)), key=lambda i: fitted[i].group is not None)
    parts = []  # one compiled kernel per static configuration among the rows
    for config, index in static_groups(table):
        kernel = batched_kernel(config, devices=1, sub_batch=None, differentiate=chosen)
        base = params_to_flat(params_batch(table.iloc[index], jnp.float64))
        masks = {}
        for i in order:
            rows = np.ones(len(index), bool) if fitted[i].group is None else (
                groups[index] == fitted[i].group)  # fmt: skip
            if rows.any():
                masks[i] = jnp.asarray(rows)
        parts.append((kernel, jnp.asarray(index), base, masks))

    lo = jnp.asarray([limits[label][0] for label in labels])
    hi = jnp.asarray([limits[label][1] for label in labels])
    target_np = ref.metrics[chosen].to_numpy(dtype=float)  # (rows, metrics)
    target = jnp.asarray(target_np)
    t0 = table["t_tread0"].to_numpy(dtype=float)
    scale = jnp.asarray(
        np.stack([band_scale(m, ref.metrics[m].to_numpy(dtype=float), t0) for m in chosen], 1)
    )
    given_np = np.isfinite(target_np) & (np.asarray([weights[m] for m in chosen]) > 0)[None, :]
    given = jnp.asarray(given_np)
    weight = jnp.where(given, jnp.asarray([weights[m] for m in chosen])[None, :], 0.0)
    count = float(max(int(given_np.sum()), 1))

    def values_of(z):
        return lo + (hi - lo) * jax.nn.sigmoid(z)

    def residuals(z):
        x = values_of(z)
        model = jnp.zeros(target.shape, x.dtype)
        for kernel, index, base, masks in parts:
            flat = dict(base)
            for i, rows in masks.items():
                flat[fitted[i].name] = jnp.where(rows, x[i], flat[fitted[i].name])
            out, _ = kernel(params_from_flat(flat))
            model = model.at[index].set(jnp.stack([out[m] for m in chosen], axis=1))
        r = jnp.where(given, (model - jnp.where(given, target, 0.0)) / scale, 0.0)
        # an unsettled row has NaN skid time: count it as far outside its band, not as NaN
        return jnp.sqrt(weight) * jnp.where(jnp.isfinite(r), r, 10.0)

    def value(r):
        # least squares, plus a penalty on every residual beyond BAND_MARGIN of its band
        outside = jax.nn.relu(jnp.abs(r) - BAND_MARGIN)
        return (jnp.sum(r**2) + band_weight * jnp.sum(outside**2)) / count

    loss = forward_mode_loss(residuals, value)

    x0 = np.empty(len(fitted))
    for i, item in enumerate(fitted):
        low, high = limits[item.label]
        rows = np.ones(len(table), bool) if item.group is None else groups == item.group
        first = int(np.flatnonzero(rows)[0])
        x0[i] = float(table[item.name].to_numpy(dtype=float)[first])
        if x0[i] == 0.0 and item.name in FOOTPRINT_DERIVED:  # 0: the static footprint's
            one = jax.tree.map(lambda v: v[0], params_batch(table.iloc[[first]], jnp.float64))
            resolved = with_static_footprint(one, config_of(table, first))
            x0[i] = float(params_to_flat(resolved)[item.name])
        if start and item.label in start:
            x0[i] = float(start[item.label])
        # start strictly inside the range, so that z is finite
        x0[i] = min(max(x0[i], low + 1e-3 * (high - low)), high - 1e-3 * (high - low))
    unit = (x0 - np.asarray(lo)) / (np.asarray(hi) - np.asarray(lo))
    return Objective(
        fit=tuple(labels),
        fitted=tuple(fitted),
        metrics=tuple(chosen),
        weights=weights,
        bounds=limits,
        fixed=fixed,
        reference=ref,
        table=table,
        preset=preset,
        params=params,
        z0=jnp.asarray(np.log(unit / (1.0 - unit))),
        values_of=values_of,
        residuals=residuals,
        given=given_np,
        loss=loss,
        band_weight=band_weight,
    )


#: parameters whose 0 means "from the static footprint" (a fit starts from the resolved value)
FOOTPRINT_DERIVED = ("thermal.report_length", "thermal.band_width")

#: a fitted value within this share of its range's width from a bound is "at its bound": held
#: fixed in the covariance (the data push it out of the physical range)
AT_BOUND = 1e-3
#: singular values below this share of the largest are directions the data do not fix
UNFIXED = 1e-6


@dataclass(frozen=True)
class FitUncertainty:
    """Gauss-Newton covariance of the fitted parameters at the optimum (docs/validation.md).

    Each residual's band is read as one standard deviation; the covariance is in the physical
    parameters, (J^T J)^-1 with J = d(residual)/d(parameter), scaled by the reduced chi^2 where
    it exceeds 1; the band penalty is left out. Parameters at a bound are held fixed."""

    names: tuple[str, ...]  # the free parameters' labels, the covariance's order
    values: tuple[float, ...]
    covariance: np.ndarray
    at_bound: tuple[str, ...]
    chi2: float
    dof: int
    scaled: bool  # multiplied by the reduced chi^2 (> 1)
    singular_values: tuple[float, ...]  # of J diag(|x|): responses to relative changes
    weakest: dict[str, float]  # the right singular vector of the smallest one

    @property
    def standard_errors(self) -> dict[str, float]:
        return dict(zip(self.names, np.sqrt(np.diag(self.covariance)).tolist(), strict=True))

    @property
    def correlation(self) -> np.ndarray:
        se = np.sqrt(np.diag(self.covariance))
        with np.errstate(divide="ignore", invalid="ignore"):
            return self.covariance / np.outer(se, se)

    @property
    def unfixed(self) -> int:
        """How many directions the data do not fix (relative singular value < UNFIXED of the
        largest, or none at all: more free values than informative residuals). Their variance
        is unbounded, so the covariance, which leaves them out, is not written for draws."""
        s = np.asarray(self.singular_values)
        return int((s <= UNFIXED * s.max()).sum()) if s.size and s.max() > 0 else s.size

    def lines(self) -> list[str]:
        """Standard errors, the strong correlations and the conditioning, for people."""
        errors = self.standard_errors.values()
        out = [f"{n} = {v:.5g} +- {e:.2g}"
               for n, v, e in zip(self.names, self.values, errors, strict=True)]  # fmt: skip
        out += [f"{n}: at its bound (held fixed)" for n in self.at_bound]
        corr = self.correlation
        for i, j in zip(*np.triu_indices(len(self.names), 1), strict=True):
            if abs(corr[i, j]) > 0.9:
                out.append(f"correlation {self.names[i]} ~ {self.names[j]}: {corr[i, j]:+.3f}")
        chi = self.chi2 / self.dof if self.dof > 0 else math.nan
        out.append(
            f"chi2 {self.chi2:.4g} on {self.dof} degrees of freedom (reduced {chi:.3g}"
            + (", errors scaled by its square root)" if self.scaled else ")")
        )
        s = ", ".join(f"{v:.3g}" for v in self.singular_values)
        out.append(f"singular values of J (relative parameters): {s}")
        if self.unfixed:
            shown = ", ".join(f"{n} {c:+.2f}" for n, c in self.weakest.items())
            out.append(f"{self.unfixed} direction(s) not fixed by the data, e.g. {shown}")
        return out


def fit_uncertainty(obj: Objective, z) -> FitUncertainty:
    """The covariance of a fit at ``z`` (its optimum): see :class:`FitUncertainty`."""
    r = np.asarray(obj.residuals(z))[obj.given]
    jac = np.asarray(jax.jacfwd(obj.residuals)(z))[obj.given]  # (residuals, fitted) in z
    x = np.asarray(obj.values_of(z))
    lo = np.asarray([obj.bounds[n][0] for n in obj.fit])
    hi = np.asarray([obj.bounds[n][1] for n in obj.fit])
    unit = (x - lo) / (hi - lo)
    free = (unit > AT_BOUND) & (unit < 1.0 - AT_BOUND)
    dx_dz = (hi - lo) * unit * (1.0 - unit)
    j = jac[:, free] / dx_dz[free]  # the chain rule through the bounding transform
    # a residual that no fitted value moves (a check, such as a set with nothing of its own
    # fitted) informs nothing: not in chi^2 nor its degrees of freedom
    informative = np.any(j != 0.0, axis=1) if j.size else np.zeros(r.size, bool)
    r, j = r[informative], j[informative]
    # in relative parameters (columns times |x|): one scale for every parameter, so that the
    # singular values compare directions and the cut below does not depend on units
    size = np.abs(x[free])
    if j.shape[0]:
        _, s, vt = np.linalg.svd(j * size, full_matrices=True)
    else:  # nothing informs any value
        s, vt = np.zeros(0), np.eye(int(free.sum()))
    s = np.concatenate([s, np.zeros(int(free.sum()) - s.size)])  # more values than residuals
    keep = s > UNFIXED * (s.max() if s.size else 1.0)
    chi2 = float(r @ r)
    dof = int(r.size - keep.sum())
    reduced = chi2 / dof if dof > 0 else math.nan
    scaled = bool(math.isfinite(reduced) and reduced > 1.0)
    relative = (vt[keep].T / s[keep] ** 2) @ vt[keep]
    cov = relative * np.outer(size, size) * (reduced if scaled else 1.0)
    names = tuple(n for n, f in zip(obj.fit, free, strict=True) if f)
    return FitUncertainty(
        names=names,
        values=tuple(x[free].tolist()),
        covariance=cov,
        at_bound=tuple(n for n, f in zip(obj.fit, free, strict=True) if not f),
        chi2=chi2,
        dof=dof,
        scaled=scaled,
        singular_values=tuple(s.tolist()),
        weakest=dict(zip(names, vt[-1].tolist(), strict=True)) if names else {},
    )


@dataclass
class Calibration:
    """The result of :func:`calibrate`."""

    values: dict[str, float]  # fitted label (NAME or NAME@GROUP) -> value
    fixed: dict[str, Any]  # the other settings the fit ran with (overrides)
    loss: float
    iterations: int
    converged: bool
    metrics: tuple[str, ...]
    weights: dict[str, float]
    bounds: dict[str, tuple[float, float]]
    reference: Reference
    table: pd.DataFrame  # side_by_side at the fitted values
    preset: str = "default"  # the preset the fit ran on
    uncertainty: FitUncertainty | None = None
    band_weight: float = 0.0
    trace: list[dict] = field(default_factory=list)  # per iteration: loss, values

    def set_up(self, group: str) -> dict[str, Any]:
        """The dotted parameters that a reference set's rows give with one value on every row
        (its set-up: e.g. the FE model's heat partition and wheel)."""
        rows = np.asarray(self.reference.groups) == group
        out = {}
        for column in self.reference.inputs.columns:
            if "." not in column or column.startswith("rig."):
                continue
            values = self.reference.inputs[column][rows]
            if values.notna().all() and values.nunique() == 1:
                out[column] = plain_value(values.iloc[0])
        return out

    def aircraft(self, group: str) -> str:
        """The one aircraft a reference set's rows are on (the FE set-up is one wheel's)."""
        rows = np.asarray(self.reference.groups) == group
        column = self.reference.inputs.get("aircraft")
        names = set(column[rows].dropna()) if column is not None else set()
        if len(names) > 1:
            raise InputError(f"set {group!r}: its rows are on {len(names)} aircraft; a set's "
                             "own values are one aircraft's")  # fmt: skip
        return names.pop() if names else DEFAULT_AIRCRAFT

    def parameter_file(
        self, preset: str | None = None, command: str | None = None, group: str | None = None
    ) -> str:
        """TOML text: the shared fitted values (and, with ``group``, that set's own fitted
        values and its set-up), the fixed settings, and a [meta] record of the fit (with the
        ``command`` that ran it, if given) whose standard errors and covariance cover the values
        in the file. ``preset``: the one the fit ran on (default: the fit's own); a set's file
        names it as its ``[meta] base``."""
        preset = self.preset if preset is None else preset
        shared = {k: v for k, v in self.values.items() if "@" not in k}
        own = {} if group is None else {
            k.split("@")[0]: v for k, v in self.values.items() if k.endswith(f"@{group}")
        }  # fmt: skip
        # label -> the name the file gives it; a set's own value replaces a shared one
        labels = {k: k for k in shared if k not in own} | {f"{k}@{group}": k for k in own}
        meta: dict[str, Any] = {
            "description": f"fitted by touchdown calibrate to {Path(self.reference.path).name}"
            + (f", set {group!r}" if group else ": the shared (transferable) values"),
            **({"command": command} if command else {}),
            **({"base": PRESET_ALIASES.get(preset, preset), "aircraft": self.aircraft(group)}
               if group else {}),  # fmt: skip
            "reference": Path(self.reference.path).name,
            "reference_sha256": self.reference.sha256,
            "sets": list(self.reference.group_names),
            "preset": preset,
            "fitted": list(self.values),
            "metrics": list(self.metrics),
            "weights": self.weights,
            "band_weight": self.band_weight,
            "band_margin": BAND_MARGIN,
            "tolerances": {m: list(TOLERANCES.get(m, ("rel", 0.1))) for m in self.metrics},
            "bounds": {k: list(v) for k, v in self.bounds.items()},
            "loss": self.loss,
            "iterations": self.iterations,
            "converged": self.converged,
            "touchdown_version": __version__,
        }
        u = self.uncertainty
        if u is not None:
            se = u.standard_errors
            meta["standard_errors"] = {k: se[k] for k in labels if k in se}
            meta["at_bound"] = list(u.at_bound)
            meta["chi2"], meta["dof"], meta["errors_scaled"] = u.chi2, u.dof, u.scaled
            meta["singular_values"] = list(u.singular_values)
            meta["correlation_names"] = list(u.names)
            meta["correlation"] = np.round(u.correlation, 6).tolist()
            if u.unfixed:  # an unbounded direction: no covariance to draw from
                meta["covariance_note"] = (
                    f"not written: {u.unfixed} direction(s) not fixed by the data"
                )
            else:  # what --uncertainty draws: this file's values, under the names it gives
                inside = [i for i, n in enumerate(u.names) if n in labels]
                meta["covariance_names"] = [labels[u.names[i]] for i in inside]
                meta["covariance"] = u.covariance[np.ix_(inside, inside)].tolist()
        values = {**(self.set_up(group) if group else {}), **self.fixed, **shared, **own}
        return to_toml(meta, values)


def calibrate(
    reference: str | Path | Reference | None,
    fit: Sequence[str],
    *,
    max_iter: int = 60,
    tolerance: float = 1e-7,
    progress: Callable[[str], None] | None = print,
    **options: Any,
) -> Calibration:
    """Fit ``fit`` (traced dotted names; ``NAME@GROUP`` for one reference set's own) so that the
    model matches the reference metrics.

    Args:
        reference: reference CSV (None: the shipped reference sets) or a :class:`Reference`.
        fit: parameters to fit, each kept in its physical range (``bounds`` or
            :data:`DEFAULT_BOUNDS`). ``NAME`` is shared by every set (transferable physics),
            ``NAME@GROUP`` takes its own value on the rows of set GROUP (that set's set-up or
            observation: docs/validation.md).
        metrics: metric columns to match (default: those of :data:`DEFAULT_METRICS` present).
        weights: metric -> weight in the loss (default 1 each).
        band_weight: weight of the penalty on residuals beyond :data:`BAND_MARGIN` of their
            target band (default 0: plain least squares).
        start: initial values by label (default: the preset's or the rows', moved inside the
            bounds).
        preset, params: the parameter set the fit starts from.
        overrides: fixed settings for every row (model options such as ``tyre.wheel_model``).
        max_iter, tolerance: L-BFGS (optax, zoom line search) iterations; stop when the loss
            changes by less than ``tolerance`` (relative) or the gradient norm in z falls below it.
        progress: called with one line per iteration (None: silent).

    ``metrics``, ``weights``, ``band_weight``, ``bounds``, ``start``, ``preset``, ``params``
    and ``overrides`` go to :func:`objective`. Runs in float64 (JAX's 64-bit mode inside this
    call only: :func:`touchdown.runtime.float64`). The result carries the fit's covariance
    (:class:`FitUncertainty`).
    """
    with runtime.float64():
        return _calibrate(reference, fit, max_iter, tolerance, progress, options)


def _calibrate(reference, fit, max_iter, tolerance, progress, options) -> Calibration:
    obj = objective(reference, fit, **options)
    z = obj.z0
    trace, previous, converged, iterations = [], math.inf, False, 0
    started = time.perf_counter()
    for iterations, z, value, grad in lbfgs(obj.loss, obj.z0, max_iter):
        x = np.asarray(obj.values_of(z)).tolist()
        trace.append({"iteration": iterations, "loss": value, **dict(zip(obj.fit, x, strict=True))})
        if progress:
            shown = ", ".join(f"{n} = {v:.5g}" for n, v in zip(obj.fit, x, strict=True))
            elapsed = time.perf_counter() - started
            progress(f"iteration {iterations:3d}  loss {value:.6g}  {shown}  ({elapsed:.1f} s)")
        small_step = abs(previous - value) <= tolerance * max(abs(value), 1e-12)
        if small_step or float(jnp.linalg.norm(grad)) < tolerance:
            converged = True
            break
        previous = value
    fitted = dict(zip(obj.fit, np.asarray(obj.values_of(z)).tolist(), strict=True))
    uncertainty = fit_uncertainty(obj, z) if all(map(math.isfinite, fitted.values())) else None
    model = _simulate_fitted(obj, fitted)
    return Calibration(
        values=fitted,
        fixed=obj.fixed,
        loss=float(obj.loss(z)),
        iterations=iterations,
        converged=converged,
        metrics=obj.metrics,
        weights=obj.weights,
        bounds=obj.bounds,
        reference=obj.reference,
        table=side_by_side(obj.reference, model, obj.table["t_tread0"].to_numpy()),
        preset=obj.preset,
        uncertainty=uncertainty,
        trace=trace,
        band_weight=obj.band_weight,
    )


def _simulate_fitted(obj: Objective, values: Mapping[str, float]) -> pd.DataFrame:
    """The reference rows simulated at fitted values (a set's own on its rows only)."""
    table = obj.table.copy()
    groups = np.asarray(obj.reference.groups)
    for item in sorted(obj.fitted, key=lambda f: f.group is not None):
        rows = slice(None) if item.group is None else groups == item.group
        column = table[item.name].to_numpy(dtype=float).copy()
        column[rows] = values[item.label]
        table[item.name] = column
    return simulate(table, precision="float64")


# --- TOML output ---------------------------------------------------------------------------------


def _toml_value(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, (int, np.integer)):
        return str(int(value))
    if isinstance(value, (float, np.floating)):
        return repr(float(value)) if math.isfinite(value) else "nan"
    if isinstance(value, str):
        return '"' + value.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_toml_value(v) for v in value) + "]"
    if isinstance(value, Mapping):
        return "{ " + ", ".join(f'"{k}" = {_toml_value(v)}' for k, v in value.items()) + " }"
    raise TypeError(f"cannot write {value!r} to TOML")


def to_toml(meta: Mapping[str, Any], values: Mapping[str, Any]) -> str:
    """A parameter file: top-level scenario inputs, ``[meta]``, then ``[group]`` tables (TOML puts
    bare keys before the first table)."""
    top = {k: v for k, v in values.items() if "." not in k}
    lines = [f"{k} = {_toml_value(v)}" for k, v in top.items()]
    lines += ([""] if lines else []) + ["[meta]"]
    lines += [f"{k} = {_toml_value(v)}" for k, v in meta.items()]
    groups: dict[str, dict[str, Any]] = {}
    for name, value in values.items():
        if "." in name:
            group, key = name.split(".", 1)
            groups.setdefault(group, {})[key] = value
    for group, entries in groups.items():
        lines += ["", f"[{group}]"] + [f"{k} = {_toml_value(v)}" for k, v in entries.items()]
    return "\n".join(lines) + "\n"


__all__ = [
    "DEFAULT_BOUNDS",
    "DEFAULT_METRICS",
    "TOLERANCES",
    "Calibration",
    "FitUncertainty",
    "Fitted",
    "Objective",
    "Reference",
    "calibrate",
    "fit_uncertainty",
    "objective",
    "read_reference",
    "reference_table",
    "side_by_side",
    "to_toml",
    "validate",
]
