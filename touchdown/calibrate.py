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

from touchdown import runtime
from touchdown._optimise import forward_mode_loss, lbfgs
from touchdown._version import __version__
from touchdown.batch import batched_kernel, params_batch, refuse_unstable, simulate
from touchdown.errors import InputError
from touchdown.params import INPUT_NAMES, REGISTRY, TRACED_NAMES, params_from_flat, params_to_flat
from touchdown.scenarios import build_table, check_scalar, single_config
from touchdown.simulate import METRICS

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
    "thermal.report_length": (0.05, 2.0),
    "thermal.eta": (0.1, 1.0),
    "wear.archard_k": (1e-5, 1e-2),
    "mu": (0.3, 1.0),
}


# --- reference files -----------------------------------------------------------------------------


@dataclass(frozen=True)
class Reference:
    """A parsed reference file."""

    path: str
    sha256: str
    cases: list[str]
    inputs: pd.DataFrame  # scenario inputs and dotted parameters, one row per case
    metrics: pd.DataFrame  # reference metric values (NaN: not given)
    carried: pd.DataFrame  # other columns, carried into the side-by-side table


def default_reference_path() -> Path:
    """The thesis reference rows shipped with the package (docs/model.md §11)."""
    return Path(__file__).with_name("data") / "reference_cases.csv"


def read_reference(path: str | Path | None = None) -> Reference:
    """Read and check a reference CSV (None: the shipped thesis rows)."""
    path = Path(path) if path is not None else default_reference_path()
    try:
        raw = path.read_bytes()
    except FileNotFoundError:
        raise InputError(f"reference file {str(path)!r} does not exist") from None
    frame = pd.read_csv(path)
    known_inputs = set(INPUT_NAMES) | set(REGISTRY)
    inputs, metrics, carried = [], [], []
    for column in frame.columns:
        if column == "case":
            continue
        if column in known_inputs:
            inputs.append(column)
        elif column in METRICS:
            metrics.append(column)
        else:
            close = difflib.get_close_matches(column, [*known_inputs, *METRICS], n=1, cutoff=0.85)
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
    return Reference(
        path=str(path),
        sha256=hashlib.sha256(raw).hexdigest(),
        cases=cases,
        inputs=frame[inputs].copy(),
        metrics=frame[metrics].astype(float),
        carried=frame[carried].copy(),
    )


def _scale(metric: str, reference: np.ndarray, t_tread0: np.ndarray) -> np.ndarray:
    kind, tol = TOLERANCES.get(metric, ("rel", 0.10))
    if kind == "rise":
        return tol * np.maximum(np.abs(reference - t_tread0), 1.0)
    if kind == "rel":
        return tol * np.maximum(np.abs(reference), 1e-12)
    return np.full_like(reference, tol)


def side_by_side(reference: Reference, model: pd.DataFrame) -> pd.DataFrame:
    """One row per case: inputs, carried columns, and per metric ``_ref``, ``_model``,
    ``_error`` and (reference non-zero) ``_rel_error``."""
    out = pd.DataFrame({"case": reference.cases})
    for column in reference.inputs.columns:
        out[column] = reference.inputs[column].to_numpy()
    for column in reference.carried.columns:
        out[column] = reference.carried[column].to_numpy()
    for metric in reference.metrics.columns:
        ref = reference.metrics[metric].to_numpy()
        value = model[metric].to_numpy(dtype=float)
        out[f"{metric}_ref"] = ref
        out[f"{metric}_model"] = value
        out[f"{metric}_error"] = value - ref
        with np.errstate(divide="ignore", invalid="ignore"):
            out[f"{metric}_rel_error"] = np.where(ref != 0, (value - ref) / np.abs(ref), np.nan)
    out["status"] = model["status"].to_numpy()
    return out


def validate(
    reference: str | Path | Reference | None = None,
    *,
    preset: str = "default",
    params: str | Path | Mapping[str, Any] | None = None,
    overrides: Mapping[str, Any] | None = None,
    precision: str | None = None,
) -> pd.DataFrame:
    """Simulate the reference rows and return :func:`side_by_side`."""
    ref = reference if isinstance(reference, Reference) else read_reference(reference)
    model = simulate(
        ref.inputs, preset=preset, params=params, overrides=overrides, precision=precision
    )
    return side_by_side(ref, model)


# --- fitting -------------------------------------------------------------------------------------


@dataclass
class Calibration:
    """The result of :func:`calibrate`."""

    values: dict[str, float]  # fitted parameter -> value
    fixed: dict[str, Any]  # the other settings the fit ran with (overrides)
    loss: float
    iterations: int
    converged: bool
    metrics: tuple[str, ...]
    weights: dict[str, float]
    bounds: dict[str, tuple[float, float]]
    reference: Reference
    table: pd.DataFrame  # side_by_side at the fitted values
    band_weight: float = 0.0
    trace: list[dict] = field(default_factory=list)  # per iteration: loss, values

    def parameter_file(self, preset: str = "default", command: str | None = None) -> str:
        """TOML text: the fitted and fixed values, and a [meta] record of the fit (with the
        ``command`` that ran it, if given)."""
        meta = {
            "description": f"fitted by touchdown calibrate to {Path(self.reference.path).name}",
            **({"command": command} if command else {}),
            "reference": Path(self.reference.path).name,
            "reference_sha256": self.reference.sha256,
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
        return to_toml(meta, {**self.fixed, **self.values})


def _bounds_for(name: str, bounds: Mapping[str, Sequence[float]] | None):
    if bounds and name in bounds:
        lo, hi = (float(b) for b in bounds[name])
    elif name in DEFAULT_BOUNDS:
        lo, hi = DEFAULT_BOUNDS[name]
    else:
        raise InputError(
            f"--fit {name}: no default physical range: give bounds for it "
            f"(known: {', '.join(DEFAULT_BOUNDS)})"
        )
    spec = REGISTRY[name][2]
    for b in (lo, hi):
        error = spec.check(b)
        if error:
            raise InputError(f"bounds of {name}: {error}")
    if not lo < hi:
        raise InputError(f"bounds of {name} = [{lo:g}, {hi:g}]: low must be < high")
    return lo, hi


@dataclass(frozen=True)
class Objective:
    """The fit as functions of the unconstrained vector z (one entry per fitted parameter)."""

    fit: tuple[str, ...]
    metrics: tuple[str, ...]
    weights: dict[str, float]
    bounds: dict[str, tuple[float, float]]
    fixed: dict[str, Any]
    reference: Reference
    preset: str
    params: Any  # parameter file or mapping under the fixed settings
    z0: Any
    values_of: Callable  # z -> parameter values
    residuals: Callable  # z -> (rows, metrics) scaled, weighted residuals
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
            "(touchdown.calibrate scopes it itself)"
        )
    ref = reference if isinstance(reference, Reference) else read_reference(reference)
    fit = list(fit)
    if not fit:
        raise InputError("--fit: name at least one parameter to fit")
    for name in fit:
        if name not in REGISTRY:
            close = difflib.get_close_matches(name, list(REGISTRY), n=1)
            hint = f": did you mean {close[0]!r}?" if close else ""
            raise InputError(f"--fit {name!r} is not a parameter{hint}")
        if name not in TRACED_NAMES:
            raise InputError(f"--fit {name!r} is a static option and cannot be fitted")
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
    limits = {name: _bounds_for(name, bounds) for name in fit}
    for name, value in (start or {}).items():
        if name not in fit:
            raise InputError(
                f"--start {name!r} is not a fitted parameter (fitted: {', '.join(fit)})"
            )
        low, high = limits[name]
        check_scalar(f"--start {name}", value, low, high)  # inside the fit's bounds
    fixed = dict(overrides or {})

    table = build_table(ref.inputs, preset=preset, params=params, overrides=fixed)
    refuse_unstable(table)
    config = single_config(table, "calibrate: the reference rows")
    base = params_to_flat(params_batch(table, jnp.float64))
    kernel = batched_kernel(config, devices=1, sub_batch=None, differentiate=chosen)

    lo = jnp.asarray([limits[n][0] for n in fit])
    hi = jnp.asarray([limits[n][1] for n in fit])
    target = jnp.asarray(ref.metrics[chosen].to_numpy(dtype=float))  # (rows, metrics)
    t0 = table["t_tread0"].to_numpy(dtype=float)
    scale = jnp.asarray(
        np.stack([_scale(m, ref.metrics[m].to_numpy(dtype=float), t0) for m in chosen], axis=1)
    )
    given = jnp.isfinite(target)
    weight = jnp.where(given, jnp.asarray([weights[m] for m in chosen])[None, :], 0.0)
    count = float(max(int(np.isfinite(np.asarray(target)).sum()), 1))

    def values_of(z):
        return lo + (hi - lo) * jax.nn.sigmoid(z)

    def residuals(z):
        x = values_of(z)
        flat = dict(base)
        for i, name in enumerate(fit):
            flat[name] = jnp.full_like(base[name], x[i])
        out, _ = kernel(params_from_flat(flat))
        model = jnp.stack([out[m] for m in chosen], axis=1)
        r = jnp.where(given, (model - jnp.where(given, target, 0.0)) / scale, 0.0)
        # an unsettled row has NaN skid time: count it as far outside its band, not as NaN
        return jnp.sqrt(weight) * jnp.where(jnp.isfinite(r), r, 10.0)

    if not (math.isfinite(band_weight) and band_weight >= 0):
        raise InputError(f"band_weight = {band_weight!r} is not allowed: must be >= 0")

    def value(r):
        # least squares, plus a penalty on every residual beyond BAND_MARGIN of its band
        outside = jax.nn.relu(jnp.abs(r) - BAND_MARGIN)
        return (jnp.sum(r**2) + band_weight * jnp.sum(outside**2)) / count

    loss = forward_mode_loss(residuals, value)

    x0 = np.array([float(np.asarray(base[n])[0]) for n in fit])
    for i, name in enumerate(fit):
        low, high = limits[name]
        if start and name in start:
            x0[i] = float(start[name])
        # start strictly inside the range, so that z is finite
        x0[i] = min(max(x0[i], low + 1e-3 * (high - low)), high - 1e-3 * (high - low))
    unit = (x0 - np.asarray(lo)) / (np.asarray(hi) - np.asarray(lo))
    return Objective(
        fit=tuple(fit),
        metrics=tuple(chosen),
        weights=weights,
        bounds=limits,
        fixed=fixed,
        reference=ref,
        preset=preset,
        params=params,
        z0=jnp.asarray(np.log(unit / (1.0 - unit))),
        values_of=values_of,
        residuals=residuals,
        loss=loss,
        band_weight=band_weight,
    )


def calibrate(
    reference: str | Path | Reference | None,
    fit: Sequence[str],
    *,
    max_iter: int = 60,
    tolerance: float = 1e-7,
    progress: Callable[[str], None] | None = print,
    **options: Any,
) -> Calibration:
    """Fit ``fit`` (traced dotted names) so that the model matches the reference metrics.

    Args:
        reference: reference CSV (None: the shipped thesis rows) or a :class:`Reference`.
        fit: parameters to fit, each kept in its physical range (``bounds`` or
            :data:`DEFAULT_BOUNDS`).
        metrics: metric columns to match (default: those of :data:`DEFAULT_METRICS` present).
        weights: metric -> weight in the loss (default 1 each).
        band_weight: weight of the penalty on residuals beyond :data:`BAND_MARGIN` of their
            target band (default 0: plain least squares).
        start: initial values (default: the preset's, moved inside the bounds).
        preset, params: the parameter set the fit starts from.
        overrides: fixed settings for every row (model options such as ``tyre.wheel_model``).
        max_iter, tolerance: L-BFGS (optax, zoom line search) iterations; stop when the loss
            changes by less than ``tolerance`` (relative) or the gradient norm in z falls below it.
        progress: called with one line per iteration (None: silent).

    ``metrics``, ``weights``, ``band_weight``, ``bounds``, ``start``, ``preset``, ``params``
    and ``overrides`` go to :func:`objective`. Runs in float64 (JAX's 64-bit mode inside this
    call only: :func:`touchdown.runtime.float64`).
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
    fitted = {n: float(v) for n, v in zip(obj.fit, np.asarray(obj.values_of(z)), strict=True)}
    model = simulate(
        obj.reference.inputs,
        preset=obj.preset,
        params=obj.params,
        overrides={**obj.fixed, **fitted},
        precision="float64",
    )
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
        table=side_by_side(obj.reference, model),
        trace=trace,
        band_weight=obj.band_weight,
    )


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
    "Objective",
    "Reference",
    "calibrate",
    "objective",
    "read_reference",
    "side_by_side",
    "to_toml",
    "validate",
]
