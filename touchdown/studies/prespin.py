"""Minimum pre-spin (docs/model.md §12, docs/prespin.md): the smallest pre-spin fraction p in
[0, p_max] that meets a criterion (:data:`CRITERIA`) for every row of a batch: ``tread``, the
peak reported tread temperature at or below ``t_crit``; ``surface``, the resolved surface's
peak at or below ``t_crit``; ``smoke``, the rubber decomposed per wheel at or below
``smoke_limit`` grams (docs/model.md §22); ``drag``, the peak spin-up drag on the gear at or
below ``drag_limit`` times the peak vertical load (docs/loads.md).

One jitted function per chunk: a coarse scan of p finds the first crossing (so a curve that is not
monotone still gives the *smallest* safe p), then a safeguarded Newton iteration inside the
bracket [a, b] (peak(a) > t_crit >= peak(b)) uses d peak / d p from forward mode (one ``jvp`` in
the pre-spin only). Its first trial is the chord's zero through the scanned ends; a Newton step
that leaves the bracket, or a slope that is not negative, falls back to the chord, or to bisection
after a fallback; a step landing within tol/2 of an end probes tol/2 inside it, so the bracket
closes from both sides (:mod:`touchdown.physics._roots`). The answer is the safe end b once
b - a <= tolerance: its peak is <= t_crit and the true threshold lies within the tolerance below
it. The search keeps the status of the touchdown at the answer: one whose tread still skids at
t_end is ``not_settled``, since its peak may yet rise, or ``hydroplaning`` where the runway's
water carries the whole load (docs/model.md §18).
"""

from __future__ import annotations

import dataclasses
import functools
import json
from dataclasses import dataclass
from typing import Any

import jax
import jax.numpy as jnp
import numpy as np
import pandas as pd

from touchdown.core.errors import InputError
from touchdown.core.params import INPUT_NAMES, Config
from touchdown.core.spec import T_CRIT, T_CRIT_SPEC
from touchdown.core.status import Status, good, labels
from touchdown.execution.batch import (
    axle_column,
    axle_positions,
    axle_rows,
    batched_kernel,
    chunks,
    extend_unsettled,
    params_batch,
    refuse_every_axle,
    refuse_unstable,
    shown_inputs,
)
from touchdown.execution.jobs import job_settings, run_job
from touchdown.execution.options import RunOptions, run_options
from touchdown.execution.runtime import local_devices, row_sharding
from touchdown.inputs.checks import warn_implausible
from touchdown.inputs.design import design_of, single_config
from touchdown.inputs.presets import check_count, check_scalar, check_value
from touchdown.physics._roots import search
from touchdown.studies._optimise import forward_mode_loss, lbfgs

RESULT_COLUMNS = ("min_prespin", "value_at_min", "iterations", "converged", "status")
#: criterion -> (the metrics it reads, its limit's column, the column of its value at the answer)
CRITERIA = {
    "tread": (("peak_temp_c",), "t_crit_c", "peak_temp_at_min_c"),
    "surface": (("peak_surface_temp_c",), "t_crit_c", "peak_surface_temp_at_min_c"),
    "smoke": (("decomposed_g",), "smoke_limit_g", "decomposed_g_at_min"),
    "drag": (("peak_drag_n", "peak_load_n"), "drag_limit", "drag_ratio_at_min"),
}
#: default smoke limit [g of rubber decomposed per wheel]: a user's choice, no published limit
SMOKE_LIMIT = 1.0
#: default drag limit, a fraction of the peak vertical load: 14 CFR 25.479(d)(1)'s level
#: landing takes an aft drag of at least 25 % of the vertical reaction (docs/loads.md)
DRAG_LIMIT = 0.25


def criterion_value(criterion: str, metrics: dict):
    """What ``criterion`` bounds, from a touchdown's metrics: a peak temperature [degC], the
    rubber decomposed [g], or the peak drag over the peak vertical load [-]."""
    if criterion == "drag":
        return metrics["peak_drag_n"] / metrics["peak_load_n"]
    return metrics[CRITERIA[criterion][0][0]]
#: default largest pre-spin considered (docs/model.md §12): the wheel may be over-spun, and a
#: rim-only pre-spin needs more than 1 on fast, hard landings
P_MAX = 1.5


@functools.lru_cache(maxsize=16)
def solver_kernel(
    config: Config,
    n_scan: int,
    max_iter: int,
    devices: int | None = None,
    criterion: str = "tread",
):
    """The jitted solver for a batch: (Params (batch,), limit, p_max, tolerance) ->
    (p, the criterion's value at p, iterations, converged, status), each (batch,); ``limit``
    is ``criterion``'s (:data:`CRITERIA`: t_crit [degC] or the drag's share of the load)."""
    reads = CRITERIA[criterion][0]
    kernel = batched_kernel(config, devices=devices, differentiate=reads)

    def peak_and_status(params, prespin):
        landing = dataclasses.replace(params.landing, prespin=prespin)
        metrics = kernel(dataclasses.replace(params, landing=landing))[0]
        return criterion_value(criterion, metrics), metrics["status"]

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
        # peak is above it already). The search kept the status of the touchdown at its answer:
        # a wheel the runway's water keeps from spinning up is reported as hydroplaning, however
        # cool (pre-spin is then a question of the wheel turning at all, docs/model.md §18)
        safe = (status == Status.SOLVED) | (status == Status.SAFE_AT_ZERO)
        settling = (touchdown_status == Status.NOT_SETTLED) | (
            touchdown_status == Status.HYDROPLANING
        )
        status = jnp.where(safe & settling, touchdown_status, status)
        converged = safe & ~settling
        return p, excess + t_crit, iterations, converged, status

    return jax.jit(solve)


def check_options(t_crit: float, p_max: float, tolerance: float) -> tuple[float, float, float]:
    """The solver's scalar options, checked: t_crit in [-50, 1000] degC (a warning outside its
    plausible range), p_max in (0, 2], tolerance in (0, 0.1]."""
    t_crit = check_scalar("t_crit", t_crit, -50.0, 1000.0)
    warn_implausible("t_crit", t_crit, T_CRIT_SPEC)
    return (
        t_crit,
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
    table: pd.DataFrame, options: RunOptions, *, t_crit: float, p_max: float, tolerance: float,
    n_scan: int, max_iter: int, criterion: str = "tread",
) -> dict[str, np.ndarray]:  # fmt: skip
    """Run the solver on every row of a resolved table (rows past a stability limit are marked
    ``unstable``; ``min_prespin`` is NaN where no pre-spin up to ``p_max`` is safe). A safe
    answer whose tread still slips at ``numerics.t_end`` is solved again over a longer time
    (:func:`touchdown.execution.batch.extend_unsettled`). ``t_crit``: the ``criterion``'s
    limit."""
    dtype = options.dtype

    def solve(rows: pd.DataFrame) -> dict[str, np.ndarray]:
        n = len(rows)
        out = {
            "min_prespin": np.full(n, np.nan),
            "value_at_min": np.full(n, np.nan),
            "iterations": np.zeros(n, np.int32),
            "converged": np.zeros(n, bool),
            "status": np.full(n, int(Status.UNSTABLE), np.int32),
        }
        design = design_of(rows)  # the rows as the kernel takes them, built once
        parts = chunks(
            rows, dtype=dtype, chunk_size=options.rows_per_chunk, skip=design.unstable(),
            devices=options.devices, design=design, full=options.full_chunks,
        )  # fmt: skip
        for config, index, params in parts:
            solver = solver_kernel(config, n_scan, max_iter, options.devices, criterion)
            result = jax.device_get(
                solver(params, dtype.type(t_crit), dtype.type(p_max), dtype.type(tolerance))
            )
            for name, values in zip(RESULT_COLUMNS, result, strict=True):
                out[name][index] = np.asarray(values)[: index.size]
        return out

    out = extend_unsettled(table, solve(table), solve)
    # no pre-spin up to p_max is safe: there is no minimum (the peak at p_max is kept), as the
    # rotor sizing has no height for an unreachable target
    out["min_prespin"][out["status"] == Status.UNREACHABLE] = np.nan
    return out


@dataclass(frozen=True)
class MinPrespin:
    """The minimum pre-spin solver's settings, checked when made: what :func:`min_prespin` runs,
    and what a sweep of it (``touchdown prespin SPEC --out DIR``) runs on every chunk."""

    t_crit: float = T_CRIT
    p_max: float = P_MAX
    tolerance: float = 1e-3
    n_scan: int = 6
    max_iter: int = 30
    modes: tuple[str, ...] | None = None
    criterion: str = "tread"
    drag_limit: float = DRAG_LIMIT
    smoke_limit: float = SMOKE_LIMIT
    #: what :func:`~touchdown.execution.jobs.run_job` reads (see its module)
    ignores = ("prespin",)
    by_axle = True

    def __post_init__(self):
        t_crit, p_max, tolerance = check_options(self.t_crit, self.p_max, self.tolerance)
        if self.criterion not in CRITERIA:
            raise InputError(
                f"criterion = {self.criterion!r} is not allowed: must be one of "
                f"{', '.join(CRITERIA)}"
            )
        object.__setattr__(self, "drag_limit", check_scalar("drag_limit", self.drag_limit,
                                                            0.0, 2.0, open_low=True))  # fmt: skip
        object.__setattr__(self, "smoke_limit", check_scalar("smoke_limit", self.smoke_limit,
                                                             0.0, 1e4))  # fmt: skip
        object.__setattr__(self, "t_crit", t_crit)
        object.__setattr__(self, "p_max", p_max)
        object.__setattr__(self, "tolerance", tolerance)
        check_count("n_scan", self.n_scan, 2, 200)
        check_count("max_iter", self.max_iter, 1, 200)
        object.__setattr__(self, "modes", check_modes(self.modes))

    @property
    def uncertain(self) -> tuple[str, ...]:
        """The columns --uncertainty gives intervals of."""
        value = CRITERIA[self.criterion][2]
        return ("min_prespin", value, "omega0_at_min_rad_s", "gear_min_prespin")

    @property
    def limit(self) -> float:
        """The criterion's limit: t_crit [degC], smoke_limit [g] or drag_limit [-]."""
        return {"drag": self.drag_limit, "smoke": self.smoke_limit}.get(self.criterion,
                                                                        self.t_crit)  # fmt: skip

    @property
    def kind(self) -> str:
        """The solver and its settings, as a sweep's run hash and metadata name them."""
        settings = {"t_crit": self.t_crit, "p_max": self.p_max, "tolerance": self.tolerance,
                    "modes": self.modes}  # fmt: skip
        if self.criterion != "tread":  # the tread's hash as before
            settings |= {"criterion": self.criterion, "limit": self.limit}
        return f"min_prespin {json.dumps(settings)}"

    def __call__(self, table: pd.DataFrame, options: RunOptions) -> pd.DataFrame:
        """The solved rows of a resolved table: one block of rows per mode, in the order of
        ``modes`` (None: the table's own), with a ``tyre.prespin_mode`` column; a bogie's axles
        a row each (:func:`touchdown.execution.batch.axle_rows`), with the gear's answer beside
        them."""
        if self.criterion == "smoke" and (table["thermal.decomposition_model"] == "off").any():
            raise InputError("criterion = 'smoke' needs thermal.decomposition_model = 'arrhenius' "
                             "(with it off no rubber decomposes: every row is safe at zero)")
        frames = []
        positions = axle_positions(table)
        wheels = axle_rows(table)
        for mode in self.modes or (None,):
            solved_table = wheels
            if mode is not None:
                solved_table = wheels.copy()
                solved_table["tyre.prespin_mode"] = mode
            if (solved_table["tyre.prespin_mode"] == "rim_only").any() and (
                solved_table["tyre.wheel_model"] != "ring"
            ).any():
                raise InputError(
                    "tyre.prespin_mode = 'rim_only' needs tyre.wheel_model = 'ring' (a rigid "
                    "wheel has no rim apart from its tread)"
                )
            solved = solve_table(
                solved_table, options, t_crit=self.limit, p_max=self.p_max,
                tolerance=self.tolerance, n_scan=self.n_scan, max_iter=self.max_iter,
                criterion=self.criterion,
            )  # fmt: skip
            frame = prespin_frame(solved_table, solved, self.limit, self.criterion)
            frame["gear_min_prespin"] = _gear_answer(frame, positions, len(table))
            if "tyre.prespin_mode" not in frame.columns:
                frame.insert(0, "tyre.prespin_mode", solved_table["tyre.prespin_mode"].to_numpy())
            frames.append(frame)
        return pd.concat(frames, ignore_index=True)


#: :func:`min_prespin`'s setting keywords -> :class:`MinPrespin`'s fields
SETTINGS = {"t_crit": "t_crit", "p_max": "p_max", "tolerance": "tolerance", "n_scan": "n_scan",
            "max_iter": "max_iter", "prespin_modes": "modes", "criterion": "criterion",
            "drag_limit": "drag_limit", "smoke_limit": "smoke_limit"}  # fmt: skip


def min_prespin(
    scenarios: Any = None,
    *,
    uncertainty: int | None = None,
    options: RunOptions | None = None,
    **settings: Any,
) -> pd.DataFrame:
    """The minimum pre-spin fraction per row (see the module docstring).

    Args:
        scenarios: rows as for :func:`touchdown.simulate` (their ``prespin`` is ignored).
        settings: the solver's (:class:`MinPrespin`, whose fields hold the defaults):
            ``t_crit``, the critical peak reported tread temperature [degC]; ``p_max``, the
            largest pre-spin considered [-] (1 = tread at ground speed); ``tolerance`` on p [-];
            ``n_scan``, points of the coarse scan over [0, p_max] (>= 2); ``max_iter``,
            evaluations of the peak and its slope after the scan; ``prespin_modes``, the
            ``tyre.prespin_mode`` values to solve for, side by side (long format, a
            ``tyre.prespin_mode`` column; None: the preset's; ``rim_only`` needs the ring
            wheel); ``criterion``, ``tread`` (the default), ``surface``, ``smoke`` or ``drag``
            (:data:`CRITERIA`); ``smoke_limit``, the smoke criterion's grams decomposed per
            wheel (default :data:`SMOKE_LIMIT`); ``drag_limit``, the drag criterion's peak drag
            over peak vertical load [-] (default :data:`DRAG_LIMIT`). The others are the
            run's: :class:`~touchdown.RunOptions`' fields.
        uncertainty: solve for this many parameter sets drawn from what the preset does not
            know exactly as well (:mod:`touchdown.execution.uncertainty`): ``min_prespin_q05`` /
            ``_q50`` / ``_q95`` over the draws that are ``ok`` (solved or safe at zero), and
            ``uncertainty_not_ok``, the share of the others (unreachable ones among them).
        options: a :class:`~touchdown.RunOptions`.

    Returns:
        DataFrame: the inputs, ``min_prespin``, ``peak_temp_at_min_c``, ``iterations``,
        ``converged``, ``status`` (solved, safe_at_zero, unreachable: even ``p_max`` is too hot,
        min_prespin NaN and the peak the one at p_max; not_converged, unstable, not_settled,
        hydroplaning (the wheel does not spin up at the answer, docs/model.md §18): safe up
        to ``numerics.t_end`` but the tread still skids there, so its peak may yet rise: raise
        t_end), ``ok``, ``t_crit_c``, and ``omega0_at_min_rad_s`` = min_prespin * speed / R.
        Under another criterion its limit and value columns (:data:`CRITERIA`) stand for
        ``t_crit_c`` and ``peak_temp_at_min_c``.
    """
    job, run = job_settings(MinPrespin, settings, SETTINGS)
    return run_job(job, scenarios, options=options, uncertainty=uncertainty, **run)


def _gear_answer(frame: pd.DataFrame, positions: np.ndarray, n: int) -> np.ndarray:
    """The hottest wheel's criterion on each row of a landing: the largest ``min_prespin`` of
    its axles (one axle: its own), NaN unless every axle is ok (a pre-spin is one for the gear;
    each axle's peak falls as it rises, so the gear is safe from the largest of theirs on)."""
    answer = np.full(n, -np.inf)
    found = frame["min_prespin"].to_numpy(dtype=float)
    failed = np.zeros(n, bool)
    np.logical_or.at(failed, positions, ~frame["ok"].to_numpy(dtype=bool) | np.isnan(found))
    np.maximum.at(answer, positions, np.nan_to_num(found, nan=-np.inf))
    return np.where(failed | ~np.isfinite(answer), np.nan, answer)[positions]


def prespin_frame(table: pd.DataFrame, solved: dict, limit: float, criterion: str = "tread"
                  ) -> pd.DataFrame:  # fmt: skip
    """Inputs (without the ignored ``prespin``) and ``axle`` beside the solver's columns, the
    limit and the value at the answer named by ``criterion`` (:data:`CRITERIA`)."""
    _, limit_column, value_column = CRITERIA[criterion]
    frame = table[shown_inputs(table, skip=("prespin",))].copy()
    frame.attrs = {}
    frame.insert(len(INPUT_NAMES) - 1, "axle", axle_column(table))  # after the inputs
    frame[limit_column] = limit
    frame["min_prespin"] = solved["min_prespin"]
    frame["omega0_at_min_rad_s"] = (
        solved["min_prespin"] * table["speed"].to_numpy() / table["tyre.radius"].to_numpy()
    )
    frame[value_column] = solved["value_at_min"]
    frame["iterations"] = solved["iterations"]
    frame["converged"] = solved["converged"].astype(bool)
    frame["status"] = labels(solved["status"])
    frame["ok"] = good(solved["status"])
    frame["simulated_time_s"] = solved["simulated_time_s"]
    return frame


# --- robust design over a landing population ------------------------------------------------------


def design_prespin(
    population: Any, *, check: Any = None, options: RunOptions | None = None, **settings: Any
) -> dict[str, Any]:
    """One pre-spin setting for a whole landing population, chosen with optax (L-BFGS).

    The smooth exceedance S(x) = mean_i sigmoid((peak_i(x) - t_crit) / sharpness) of the
    population's peak temperatures falls with the setting x; the design is the x where
    logit S(x) = logit(target), found by minimising (logit S - logit target)^2 over
    z = logit(x / x_max). Working with log S and log(1 - S) (log-sum-exp of log-sigmoids) keeps
    the gradient alive where S saturates near 0 or 1: far-off landings still pull, weighted by how
    far they are. dS/dx is one forward-mode tangent (:mod:`touchdown.studies._optimise`).

    Args:
        population: the landings (rows as for :func:`touchdown.physics.simulate`; one static
            configuration).
        t_crit: critical peak reported tread temperature [degC].
        target: the exceedance P(peak > t_crit) to reach, in (0, 1).
        sharpness: temperature scale of the smooth exceedance [K].
        parametrisation: ``fraction`` (every landing pre-spun to x of its ground speed) or
            ``omega`` (every wheel spun to x rad/s before touchdown: p_i = x R / v_i, at most
            ``p_max``).
        max_iter, curve_points: L-BFGS iterations; settings of the exceedance curve.
        check: a fresh sample of landings to measure the design's exceedance on (or None).
        options: a :class:`~touchdown.RunOptions`.

        The settings are :class:`PrespinDesign`'s (its fields hold the defaults); the other
        keywords are the run's (:class:`~touchdown.RunOptions`' fields).

    Returns a dict: ``setting`` (x) and ``unit``, ``smooth_exceedance`` and ``exceedance`` (hard
    indicator) on the population, ``check_exceedance`` on the fresh sample ``check`` (rows) if
    given, ``trace`` (DataFrame: iteration, setting, loss) and ``curve`` (DataFrame: hard
    exceedance on the population at ``curve_points`` settings over [0, x_max]).
    """
    design, run = job_settings(PrespinDesign, settings, DESIGN_SETTINGS)
    t_crit, target, sharpness, p_max = design.t_crit, design.target, design.sharpness, design.p_max
    parametrisation, max_iter, curve_points = (design.parametrisation, design.max_iter,
                                               design.curve_points)  # fmt: skip
    options = run_options(options, **run)
    dtype = options.dtype
    sharding = row_sharding(local_devices(options.devices))

    def prepared(rows) -> tuple[Config, Any]:
        table = options.table(rows)
        refuse_unstable(table)
        refuse_every_axle(table, "design_prespin: the landings")
        config = single_config(table, "design_prespin: the landings")
        return config, jax.device_put(params_batch(table, dtype), sharding)

    config, base = prepared(population)
    kernel = batched_kernel(config, devices=options.devices, differentiate=("peak_temp_c",))
    ratio = np.asarray(base.landing.speed / base.tyre.radius)  # omega0 per unit pre-spin
    x_max = p_max if parametrisation == "fraction" else p_max * float(ratio.min())

    statics = (kernel, parametrisation, p_max)
    setting, trace = _solve_design(statics, base, x_max, t_crit, sharpness, target, max_iter)
    x = jnp.asarray(setting, dtype)
    out = {
        "setting": setting,
        "unit": "-" if parametrisation == "fraction" else "rad/s",
        "parametrisation": parametrisation,
        "target": target,
        "smooth_exceedance": float(_smooth_exceedance(*statics, x, base, t_crit, sharpness)),
        "exceedance": float(_exceedance(*statics, x, base, t_crit)),
        "rows": len(ratio),
        "trace": pd.DataFrame(trace),
    }
    if check is not None:
        _, fresh = prepared(check)
        out["check_exceedance"] = float(_exceedance(*statics, x, fresh, t_crit))
        out["check_rows"] = int(fresh.landing.speed.shape[0])
    out["curve"] = _exceedance_curve(statics, base, t_crit, np.linspace(0.0, x_max, curve_points))
    return out


def _solve_design(statics, base, x_max: float, t_crit: float, sharpness: float, target: float,
                  max_iter: int) -> tuple[float, list]:  # fmt: skip
    """The setting in [0, x_max] whose smooth exceedance on ``base`` is ``target`` (see
    :func:`design_prespin`), and the trace of its iterations."""
    peaks = functools.partial(_peaks, *statics)
    log_n = float(np.log(base.landing.speed.shape[0]))
    goal = float(np.log(target) - np.log1p(-target))

    def setting_of(z):
        return x_max * jax.nn.sigmoid(z)

    def logit_exceedance(z):
        u = (peaks(setting_of(z), base) - t_crit) / sharpness
        log_s = jax.nn.logsumexp(jax.nn.log_sigmoid(u)) - log_n
        log_not = jax.nn.logsumexp(jax.nn.log_sigmoid(-u)) - log_n
        return log_s - log_not

    loss = forward_mode_loss(logit_exceedance, lambda value: (value - goal) ** 2)
    middle = jnp.asarray(0.0, base.landing.speed.dtype)  # of the range
    z, trace = _minimise(loss, middle, max_iter, setting_of)
    return float(setting_of(z)), trace


@dataclass(frozen=True)
class PrespinDesign:
    """The settings of :func:`design_prespin`, checked when made: ``target`` in (0, 1),
    ``sharpness`` in (0, 100] K, ``parametrisation`` fraction or omega, ``max_iter`` and
    ``curve_points`` in [1, 1000] and [2, 1000], ``t_crit`` and ``p_max`` as the solver's."""

    t_crit: float = T_CRIT
    target: float = 0.01
    sharpness: float = 2.0
    parametrisation: str = "fraction"
    p_max: float = P_MAX
    max_iter: int = 30
    curve_points: int = 11

    def __post_init__(self):
        t_crit, p_max, _ = check_options(self.t_crit, self.p_max, 1e-3)
        target = check_scalar("target", self.target, 0.0, 1.0, open_low=True)
        if target >= 1.0:
            raise InputError(f"target = {target!r} is not allowed: must be in (0, 1)")
        if self.parametrisation not in ("fraction", "omega"):
            raise InputError(f"parametrisation = {self.parametrisation!r} is not allowed: must "
                             "be fraction or omega")  # fmt: skip
        checked = {
            "t_crit": t_crit,
            "p_max": p_max,
            "target": target,
            "sharpness": check_scalar("sharpness", self.sharpness, 0.0, 100.0, open_low=True),
            "max_iter": check_count("max_iter", self.max_iter, 1, 1000),
            "curve_points": check_count("curve_points", self.curve_points, 2, 1000),
        }
        for name, value in checked.items():
            object.__setattr__(self, name, value)


#: :func:`design_prespin`'s setting keywords: :class:`PrespinDesign`'s fields
DESIGN_SETTINGS = {f: f for f in ("t_crit", "target", "sharpness", "parametrisation", "p_max",
                                  "max_iter", "curve_points")}  # fmt: skip


def _exceedance_curve(statics, base, t_crit: float, grid: np.ndarray) -> pd.DataFrame:
    """The hard exceedance on the population at each setting of ``grid``."""
    dtype = base.landing.speed.dtype
    curve = [float(_exceedance(*statics, jnp.asarray(g, dtype), base, t_crit)) for g in grid]
    return pd.DataFrame({"setting": grid, "exceedance": curve})


def _minimise(loss, z, max_iter: int, setting_of):
    """L-BFGS on ``loss`` from ``z`` until the loss is below 1e-10: (z, trace of iteration,
    setting, loss)."""
    trace = []
    for iteration, z_now, value, _ in lbfgs(loss, z, max_iter):
        z = z_now
        trace.append({"iteration": iteration, "setting": float(setting_of(z)), "loss": value})
        if value < 1e-10:
            break
    return z, trace


def _peaks(kernel, parametrisation: str, p_max: float, x, batch):
    """The landings' peak temperatures with every one pre-spun to the setting ``x``."""
    if parametrisation == "fraction":
        prespin = jnp.full_like(batch.landing.prespin, x)
    else:
        prespin = jnp.minimum(x * batch.tyre.radius / batch.landing.speed, p_max)
    landing = dataclasses.replace(batch.landing, prespin=prespin)
    return kernel(dataclasses.replace(batch, landing=landing))[0]["peak_temp_c"]


@functools.partial(jax.jit, static_argnums=(0, 1, 2))
def _exceedance(kernel, parametrisation, p_max, x, batch, t_crit):
    """The share of the landings whose peak at setting ``x`` exceeds ``t_crit`` (hard)."""
    peaks = _peaks(kernel, parametrisation, p_max, x, batch)
    return jnp.mean((peaks > t_crit).astype(x.dtype))


@functools.partial(jax.jit, static_argnums=(0, 1, 2))
def _smooth_exceedance(kernel, parametrisation, p_max, x, batch, t_crit, sharpness):
    """The smooth exceedance S(x) the design reaches its target with."""
    peaks = _peaks(kernel, parametrisation, p_max, x, batch)
    return jnp.mean(jax.nn.sigmoid((peaks - t_crit) / sharpness))
