"""Minimum pre-spin (MODEL.md section 12): the smallest pre-spin fraction p in [0, p_max] whose
peak reported tread temperature stays at or below ``t_crit``, for every row of a batch.

One jitted function per chunk: a coarse scan of p finds the first crossing (so a curve that is not
monotone still gives the *smallest* safe p), then a safeguarded Newton iteration inside the
bracket [a, b] (peak(a) > t_crit >= peak(b)) uses d peak / d p from forward mode (one ``jvp`` in
the pre-spin only). Its first trial is the chord's zero through the scanned ends; a Newton step
that leaves the bracket, or a slope that is not negative, falls back to the chord, or to bisection
after a fallback; a step landing within tol/2 of an end probes tol/2 inside it, so the bracket
closes from both sides (:mod:`touchdown._roots`). The answer is the safe end b once
b - a <= tolerance: its peak is <= t_crit and the true threshold lies within the tolerance below
it. The search keeps the status of the touchdown at the answer: one whose tread still skids at
t_end is ``not_settled``, since its peak may yet rise.
"""

from __future__ import annotations

import dataclasses
import functools
from pathlib import Path
from typing import Any

import jax
import jax.numpy as jnp
import numpy as np
import pandas as pd

from touchdown._roots import SAFE_AT_START, SOLVED, UNREACHABLE, search
from touchdown.batch import (
    _row_sharding,
    batched_kernel,
    chunks,
    local_devices,
    params_batch,
    resolve_dtype,
)
from touchdown.params import INPUT_NAMES, STATIC_NAMES, Config, config_from_flat
from touchdown.scenarios import (
    InputError,
    build_table,
    check_count,
    check_scalar,
    check_value,
    unstable_rows,
)
from touchdown.simulate import NOT_SETTLED as STILL_SKIDDING

#: statuses of a row
PRESPIN_STATUS = (
    "solved", "safe_at_zero", "unreachable", "not_converged", "unstable", "not_settled"
)  # fmt: skip
SAFE_AT_ZERO = SAFE_AT_START  # the search's codes, then this module's
UNSTABLE, NOT_SETTLED = 4, 5
RESULT_COLUMNS = ("min_prespin", "peak_temp_at_min_c", "iterations", "converged", "status")
#: default largest pre-spin considered (MODEL.md section 12): the wheel may be over-spun, and a
#: rim-only pre-spin needs more than 1 on fast, hard landings
P_MAX = 1.5


@functools.lru_cache(maxsize=16)
def solver_kernel(
    config: Config,
    n_scan: int,
    max_iter: int,
    devices: int | None = None,
):
    """The jitted solver for a batch: (Params (batch,), t_crit, p_max, tolerance) ->
    (p, peak at p, iterations, converged, status), each (batch,)."""
    kernel = batched_kernel(config, devices=devices, differentiate=("peak_temp_c",))

    def peak_and_status(params, prespin):
        landing = dataclasses.replace(params.landing, prespin=prespin)
        metrics = kernel(dataclasses.replace(params, landing=landing))[0]
        return metrics["peak_temp_c"], metrics["status"]

    def solve(params, t_crit, p_max, tolerance):
        n = params.landing.prespin.shape[0]
        dtype = params.landing.prespin.dtype
        grid = jnp.linspace(0.0, 1.0, n_scan, dtype=dtype) * p_max  # (n_scan,)
        # the scan: every row at every grid point, one batch of n * n_scan landings
        tiled = jax.tree.map(lambda x: jnp.repeat(x, n_scan), params)
        scanned, scanned_status = peak_and_status(tiled, jnp.tile(grid, n))

        def excess_slope_status(prespin):
            # only the pre-spin carries a tangent: every other input is a constant of the jvp
            value, slope, status = jax.jvp(
                lambda p: peak_and_status(params, p), (prespin,), (jnp.ones_like(prespin),),
                has_aux=True,
            )  # fmt: skip
            return value - t_crit, slope, status

        p, excess, iterations, status, touchdown_status = search(
            excess_slope_status, grid, scanned.reshape(n, n_scan) - t_crit, tolerance, max_iter,
            scanned_aux=scanned_status.reshape(n, n_scan),
        )  # fmt: skip
        # a safe answer holds only if the tread has stopped slipping by t_end: the peak is a
        # max over time, so one still skidding may yet rise past t_crit (an unreachable row's
        # peak is above it already). The search kept the status of the touchdown at its answer.
        safe = (status == SOLVED) | (status == SAFE_AT_ZERO)
        settling = touchdown_status == STILL_SKIDDING
        status = jnp.where(safe & settling, NOT_SETTLED, status)
        converged = safe & ~settling
        return p, excess + t_crit, iterations, converged, status

    return jax.jit(solve)


def check_options(t_crit: float, p_max: float, tolerance: float) -> tuple[float, float, float]:
    """The solver's scalar options, checked: t_crit in [-50, 1000] degC, p_max in (0, 2],
    tolerance in (0, 0.1]."""
    return (
        check_scalar("t_crit", t_crit, -50.0, 1000.0),
        check_scalar("p_max", p_max, 0.0, 2.0, open_low=True),
        check_scalar("tolerance", tolerance, 0.0, 0.1, open_low=True),
    )


def check_modes(modes: Any, where: str = "prespin_modes") -> tuple[str, ...] | None:
    """``prespin_modes`` as a tuple of ``tyre.prespin_mode`` values, each checked (one string is
    one mode; None stays None: the table's own); ``where`` names the option in errors."""
    if modes is None:
        return None
    modes = (modes,) if isinstance(modes, str) else tuple(modes)
    if not modes:
        raise InputError(f"{where} is empty: give whole, rim_only or both")
    for mode in modes:
        check_value("tyre.prespin_mode", mode, f"{where}: ")
    repeated = sorted({mode for mode in modes if modes.count(mode) > 1})
    if repeated:  # each mode's rows would be solved, and written, twice
        raise InputError(f"{where} = {','.join(modes)} names {repeated[0]} twice: give each once")
    return modes


def solve_table(
    table: pd.DataFrame,
    *,
    t_crit: float,
    p_max: float,
    tolerance: float,
    n_scan: int,
    max_iter: int,
    dtype,
    chunk_size: int,
    devices: int | None,
) -> dict[str, np.ndarray]:
    """Run the solver on every row of a resolved table (thermally unstable rows are marked;
    ``min_prespin`` is NaN where no pre-spin up to ``p_max`` is safe)."""
    n = len(table)
    out = {
        "min_prespin": np.full(n, np.nan),
        "peak_temp_at_min_c": np.full(n, np.nan),
        "iterations": np.zeros(n, np.int32),
        "converged": np.zeros(n, bool),
        "status": np.full(n, UNSTABLE, np.int32),
    }
    parts = chunks(
        table, dtype=dtype, chunk_size=chunk_size, skip=unstable_rows(table), devices=devices
    )
    for config, rows, params in parts:
        solver = solver_kernel(config, n_scan, max_iter, devices)
        result = jax.device_get(
            solver(params, dtype.type(t_crit), dtype.type(p_max), dtype.type(tolerance))
        )
        for name, values in zip(RESULT_COLUMNS, result, strict=True):
            out[name][rows] = np.asarray(values)[: rows.size]
    # no pre-spin up to p_max is safe: there is no minimum (the peak at p_max is kept), as the
    # rotor sizing has no height for an unreachable target
    out["min_prespin"][out["status"] == UNREACHABLE] = np.nan
    return out


def min_prespin(
    scenarios: Any = None,
    *,
    t_crit: float = 200.0,
    p_max: float = P_MAX,
    tolerance: float = 1e-3,
    n_scan: int = 6,
    max_iter: int = 30,
    prespin_modes: tuple[str, ...] | None = None,
    preset: str = "default",
    params: str | Path | dict | None = None,
    overrides: dict | None = None,
    precision: str | None = None,
    chunk_size: int = 1024,
    devices: int | None = None,
) -> pd.DataFrame:
    """The minimum pre-spin fraction per row (see the module docstring).

    Args:
        scenarios: rows as for :func:`touchdown.simulate` (their ``prespin`` is ignored).
        t_crit: critical peak reported tread temperature [degC].
        p_max: largest pre-spin considered [-] (1 = tread at ground speed).
        tolerance: on p [-].
        n_scan: points of the coarse scan over [0, p_max] (>= 2).
        max_iter: evaluations of the peak and its slope after the scan.
        prespin_modes: ``tyre.prespin_mode`` values to solve for, side by side (long format, a
            ``tyre.prespin_mode`` column); None: the preset's. ``rim_only`` needs the ring wheel.

    Returns:
        DataFrame: the inputs, ``min_prespin``, ``peak_temp_at_min_c``, ``iterations``,
        ``converged``, ``status`` (solved, safe_at_zero, unreachable: even ``p_max`` is too hot,
        min_prespin NaN and the peak the one at p_max; not_converged, unstable, not_settled: safe up
        to ``numerics.t_end`` but the tread still skids there, so its peak may yet rise: raise
        t_end), ``t_crit_c``, and ``omega0_at_min_rad_s`` = min_prespin * speed / R.
    """
    t_crit, p_max, tolerance = check_options(t_crit, p_max, tolerance)
    n_scan = check_count("n_scan", n_scan, 2, 200)
    max_iter = check_count("max_iter", max_iter, 1, 200)
    dtype = np.dtype(resolve_dtype(precision))
    table = build_table(scenarios, preset=preset, params=params, overrides=overrides)
    return solve_modes(
        table, prespin_modes, t_crit=t_crit, p_max=p_max, tolerance=tolerance, n_scan=n_scan,
        max_iter=max_iter, dtype=dtype, chunk_size=chunk_size, devices=devices,
    )  # fmt: skip


def solve_modes(table: pd.DataFrame, modes, **options) -> pd.DataFrame:
    """:func:`solve_table` for each ``tyre.prespin_mode`` in ``modes`` (None: the table's), as
    one long DataFrame with a ``tyre.prespin_mode`` column, blocks in the order of ``modes``."""
    frames = []
    for mode in check_modes(modes) or (None,):
        solved_table = table
        if mode is not None:
            solved_table = table.copy()
            solved_table["tyre.prespin_mode"] = mode
            solved_table.attrs = table.attrs
        if (solved_table["tyre.prespin_mode"] == "rim_only").any() and (
            solved_table["tyre.wheel_model"] != "ring"
        ).any():
            raise InputError(
                "tyre.prespin_mode = 'rim_only' needs tyre.wheel_model = 'ring' (a rigid wheel "
                "has no rim apart from its tread)"
            )
        frame = prespin_frame(solved_table, solve_table(solved_table, **options), options["t_crit"])
        if "tyre.prespin_mode" not in frame.columns:
            frame.insert(0, "tyre.prespin_mode", solved_table["tyre.prespin_mode"].to_numpy())
        frames.append(frame)
    return pd.concat(frames, ignore_index=True)


def prespin_frame(table: pd.DataFrame, solved: dict, t_crit: float) -> pd.DataFrame:
    """Inputs (without the ignored ``prespin``) beside the solver's columns."""
    chosen = [n for n in INPUT_NAMES if n != "prespin"] + [
        n for n in table.attrs.get("set", []) if n not in INPUT_NAMES and n in table.columns
    ]
    frame = table[chosen].copy()
    frame["t_crit_c"] = t_crit
    frame["min_prespin"] = solved["min_prespin"]
    frame["omega0_at_min_rad_s"] = (
        solved["min_prespin"] * table["speed"].to_numpy() / table["tyre.radius"].to_numpy()
    )
    frame["peak_temp_at_min_c"] = solved["peak_temp_at_min_c"]
    frame["iterations"] = solved["iterations"]
    frame["converged"] = solved["converged"].astype(bool)
    frame["status"] = np.asarray(PRESPIN_STATUS, dtype=object)[solved["status"]]
    frame["ok"] = np.isin(frame["status"], ("solved", "safe_at_zero"))
    return frame


__all__ = [
    "PRESPIN_STATUS",
    "check_options",
    "min_prespin",
    "prespin_frame",
    "solve_table",
    "solver_kernel",
]


# --- robust design over a landing population ------------------------------------------------------


def design_prespin(
    population: Any,
    *,
    t_crit: float = 200.0,
    target: float = 0.01,
    sharpness: float = 2.0,
    parametrisation: str = "fraction",
    p_max: float = P_MAX,
    max_iter: int = 30,
    check: Any = None,
    curve_points: int = 11,
    preset: str = "default",
    params: str | Path | dict | None = None,
    overrides: dict | None = None,
    precision: str | None = None,
    devices: int | None = None,
) -> dict[str, Any]:
    """One pre-spin setting for a whole landing population, chosen with optax (L-BFGS).

    The smooth exceedance S(x) = mean_i sigmoid((peak_i(x) - t_crit) / sharpness) of the
    population's peak temperatures falls with the setting x; the design is the x where
    logit S(x) = logit(target), found by minimising (logit S - logit target)^2 over
    z = logit(x / x_max). Working with log S and log(1 - S) (log-sum-exp of log-sigmoids) keeps
    the gradient alive where S saturates near 0 or 1: far-off landings still pull, weighted by how
    far they are. dS/dx is one forward-mode tangent (behind a custom VJP, as in calibrate).

    ``parametrisation``: ``fraction`` (every landing pre-spun to x of its ground speed) or
    ``omega`` (every wheel spun to x rad/s before touchdown: p_i = x R / v_i, at most ``p_max``).

    Returns a dict: ``setting`` (x) and ``unit``, ``smooth_exceedance`` and ``exceedance`` (hard
    indicator) on the population, ``check_exceedance`` on the fresh sample ``check`` (rows) if
    given, ``trace`` (DataFrame: iteration, setting, loss) and ``curve`` (DataFrame: hard
    exceedance on the population at ``curve_points`` settings over [0, x_max]).
    """
    import optax

    t_crit, p_max, _ = check_options(t_crit, p_max, 1e-3)
    if not 0 < target < 1:
        raise InputError(f"target = {target!r} is not allowed: must be in (0, 1)")
    if not sharpness > 0:
        raise InputError(f"sharpness = {sharpness!r} is not allowed: must be > 0 K")
    if parametrisation not in ("fraction", "omega"):
        raise InputError(
            f"parametrisation = {parametrisation!r} is not allowed: must be fraction or omega"
        )
    dtype = resolve_dtype(precision)
    used = local_devices(devices)

    def prepared(rows):
        table = build_table(rows, preset=preset, params=params, overrides=overrides)
        unstable = unstable_rows(table)
        if unstable.any():
            from touchdown.scenarios import stability_error

            raise InputError(stability_error(table, unstable))
        if len(table[list(STATIC_NAMES)].astype(str).drop_duplicates()) > 1:
            raise InputError("design_prespin: every landing must share the static options")
        config = config_from_flat(table.iloc[0][list(STATIC_NAMES)].to_dict())
        return config, jax.device_put(params_batch(table, dtype), _row_sharding(used))

    config, base = prepared(population)
    kernel = batched_kernel(config, devices=devices, differentiate=("peak_temp_c",))
    ratio = np.asarray(base.landing.speed / base.tyre.radius)  # omega0 per unit pre-spin
    x_max = p_max if parametrisation == "fraction" else p_max * float(ratio.min())
    unit = "-" if parametrisation == "fraction" else "rad/s"

    def peaks(x, batch):
        if parametrisation == "fraction":
            prespin = jnp.full_like(batch.landing.prespin, x)
        else:
            prespin = jnp.minimum(x * batch.tyre.radius / batch.landing.speed, p_max)
        landing = dataclasses.replace(batch.landing, prespin=prespin)
        return kernel(dataclasses.replace(batch, landing=landing))[0]["peak_temp_c"]

    log_n = float(np.log(len(ratio)))
    goal = float(np.log(target) - np.log1p(-target))

    def logit_exceedance(x):
        u = (peaks(x, base) - t_crit) / sharpness
        log_s = jax.nn.logsumexp(jax.nn.log_sigmoid(u)) - log_n
        log_not = jax.nn.logsumexp(jax.nn.log_sigmoid(-u)) - log_n
        return log_s - log_not

    def setting_of(z):
        return x_max * jax.nn.sigmoid(z)

    @jax.custom_vjp
    def loss(z):
        return (logit_exceedance(setting_of(z)) - goal) ** 2

    def loss_fwd(z):
        x, dx = jax.jvp(setting_of, (z,), (jnp.ones_like(z),))
        value, slope = jax.jvp(logit_exceedance, (x,), (dx,))
        return (value - goal) ** 2, 2.0 * (value - goal) * slope

    def loss_bwd(saved, g):
        return (g * saved,)

    loss.defvjp(loss_fwd, loss_bwd)
    optimiser = optax.lbfgs()
    value_and_grad = optax.value_and_grad_from_state(loss)

    @jax.jit
    def step(z, state):
        value, grad = value_and_grad(z, state=state)
        updates, state = optimiser.update(grad, state, z, value=value, grad=grad, value_fn=loss)
        return optax.apply_updates(z, updates), state, value

    z = jnp.asarray(0.0, dtype)  # the middle of the range
    state = optimiser.init(z)
    trace = []
    for iteration in range(1, max_iter + 1):
        with jax.numpy_dtype_promotion("standard"):  # optax mixes int32 and int64 counters
            z, state, value = step(z, state)
        trace.append(
            {"iteration": iteration, "setting": float(setting_of(z)), "loss": float(value)}
        )
        if float(value) < 1e-10:
            break
    setting = float(setting_of(z))
    x = jnp.asarray(setting, dtype)

    hard = jax.jit(lambda x, batch: jnp.mean((peaks(x, batch) > t_crit).astype(dtype)))
    smooth = jax.jit(lambda x: jnp.mean(jax.nn.sigmoid((peaks(x, base) - t_crit) / sharpness)))
    out = {
        "setting": setting,
        "unit": unit,
        "parametrisation": parametrisation,
        "target": target,
        "smooth_exceedance": float(smooth(x)),
        "exceedance": float(hard(x, base)),
        "rows": len(ratio),
        "trace": pd.DataFrame(trace),
    }
    if check is not None:
        _, fresh = prepared(check)
        out["check_exceedance"] = float(hard(x, fresh))
        out["check_rows"] = int(fresh.landing.speed.shape[0])
    grid = np.linspace(0.0, x_max, curve_points)
    out["curve"] = pd.DataFrame(
        {"setting": grid, "exceedance": [float(hard(jnp.asarray(g, dtype), base)) for g in grid]}
    )
    return out
