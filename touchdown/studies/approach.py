"""The approach phase on tables of designs (docs/model.md §13, docs/approach.md): spin-ups, rotor
sizing and the landing chain, over the pure JAX physics of :mod:`touchdown.physics.turbine`.

- :func:`simulate_turbine`: each design's spin-up over its time budget;
- :func:`size_turbine`: the smallest rotor height reaching a target wheel speed in the budget;
- :func:`turbine_for_landing`: the chain minimum pre-spin -> target wheel speed -> rotor height
  -> touchdown with the rotor's torque still on;
- :func:`turbine_history`: spin-up time series for figures.

Rows resolve and validate like :func:`touchdown.simulate`; :class:`TurbineJob` is what the
command line and a sweep run on each chunk.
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
from touchdown.core.spec import T_CRIT
from touchdown.core.status import Status, good, labels
from touchdown.execution.batch import (
    chunks,
    params_batch,
    refuse_every_axle,
    results_frame,
    run_table,
)
from touchdown.execution.jobs import job_settings, run_job
from touchdown.execution.options import RunOptions, run_options
from touchdown.inputs.design import unstable_rows
from touchdown.inputs.presets import check_count, check_scalar
from touchdown.physics import turbine
from touchdown.studies.prespin import P_MAX, check_options, solve_table

#: design inputs shown in every output table (besides the names a caller sets explicitly)
DESIGN_NAMES = (
    "approach.air_speed",
    "approach.time",
    "turbine.diameter",
    "turbine.height",
    "turbine.blades",
    "turbine.stages",
    "turbine.shield",
    "turbine.overlap",
)
#: wheel parameters the approach uses, shown when set explicitly (by the caller or the preset)
WHEEL_NAMES = (
    "speed", "tyre.inertia", "tyre.radius", "tyre.width", "tyre.rim_radius", "gear.wheel_mass",
)  # fmt: skip
#: what :class:`TurbineJob` can do
MODES = ("simulate", "size", "landing")


# --- kernels over batches -------------------------------------------------------------------------


@functools.lru_cache(maxsize=16)
def spin_kernel(rtol: float):
    """Jitted :func:`~touchdown.physics.turbine.spin_up` metrics over a batch: (Params (rows,),
    omega_target (rows,))."""
    return jax.jit(jax.vmap(lambda p, w: turbine.spin_up(p, w, rtol)[0]))


@functools.lru_cache(maxsize=16)
def history_kernel(samples: int, rtol: float):
    """Jitted :func:`~touchdown.physics.turbine.spin_up` with its history at ``samples`` times."""
    return jax.jit(jax.vmap(lambda p, w: turbine.spin_up(p, w, rtol, samples)))


@functools.lru_cache(maxsize=16)
def size_kernel(n_scan: int, max_iter: int, rtol: float):
    """Jitted :func:`~touchdown.physics.turbine.size_height` over a batch: (Params, omega_target,
    max_height, tolerance)."""
    return jax.jit(
        lambda p, w, h, tol: turbine.size_height(p, w, h, tol, rtol, n_scan, max_iter)
    )


def _rtol(rtol: float | None, dtype) -> float:
    if rtol is None:
        return turbine.default_rtol(dtype)
    return check_scalar("rtol", rtol, float(jnp.finfo(dtype).eps), 1e-2)


def _chunks(table: pd.DataFrame, options: RunOptions):
    """(rows, padded rows, Params batch) over a table, on one device: no static option changes
    the approach phase, so the rows are not grouped."""
    parts = chunks(table, dtype=options.dtype, chunk_size=options.rows_per_chunk, devices=1,
                   by_config=False, full=options.full_chunks)  # fmt: skip
    for _, rows, batch in parts:
        padded = np.concatenate([rows, np.full(batch.landing.speed.shape[0] - rows.size, rows[-1])])
        yield rows, padded, batch


def run_spin(table: pd.DataFrame, omega_target: np.ndarray, options: RunOptions,
             rtol: float) -> dict[str, np.ndarray]:  # fmt: skip
    """:func:`~touchdown.physics.turbine.spin_up` on every row of a resolved table: metric name ->
    (rows,) array, with ``spin_steps`` and ``status``."""
    n = len(table)
    out = {name: np.full(n, np.nan) for name in turbine.SPIN_METRICS}
    out["spin_steps"] = np.zeros(n, np.int32)
    out["status"] = np.zeros(n, np.int32)
    kernel = spin_kernel(rtol)
    for rows, padded, batch in _chunks(table, options):
        metrics = kernel(batch, jnp.asarray(omega_target[padded], options.dtype))
        for name, values in jax.device_get(metrics).items():
            out[name][rows] = np.asarray(values)[: rows.size]
    return out


def size_table(table: pd.DataFrame, omega_target: np.ndarray, options: RunOptions, *,
               max_height: float, tolerance: float, rtol: float, n_scan: int = 8,
               max_iter: int = 40) -> dict[str, Any]:  # fmt: skip
    """:func:`~touchdown.physics.turbine.size_height` on every row, then the spin-up at the sized
    height (at ``max_height`` where the target is unreachable): ``height_m``, ``iterations``,
    ``status`` and ``spin`` (the :func:`run_spin` results). A row whose spin-ups did not
    converge is ``not_converged``; a failed one ``nan``."""
    n = len(table)
    height = np.full(n, np.nan)
    iterations = np.zeros(n, np.int32)
    status = np.full(n, int(Status.NAN), np.int32)
    kernel = size_kernel(n_scan, max_iter, rtol)
    dtype = options.dtype
    for rows, padded, batch in _chunks(table, options):
        result = kernel(batch, jnp.asarray(omega_target[padded], dtype), dtype.type(max_height),
                        dtype.type(tolerance))  # fmt: skip
        h, _, it, st, converged = (np.asarray(v)[: rows.size] for v in jax.device_get(result))
        st = np.where(converged | (st == Status.UNREACHABLE), st, int(Status.NOT_CONVERGED))
        height[rows], iterations[rows], status[rows] = h, it, st
    sized = table.copy()
    sized["turbine.height"] = height
    spun = run_spin(sized, omega_target, options, rtol)
    spin_failed = (spun["status"] != Status.OK) & (status != Status.UNREACHABLE)
    status = np.where(spin_failed, spun["status"], status)
    return {"height_m": height, "iterations": iterations, "status": status, "spin": spun}


# --- tables ---------------------------------------------------------------------------------------


def _per_row(name: str, value: Any, n: int, high: float) -> np.ndarray:
    values = np.atleast_1d(np.asarray(value, dtype=object))
    if values.size not in (1, n):
        raise InputError(f"{name} has {values.size} values for {n} rows: give one, or one per row")
    return np.broadcast_to(
        [check_scalar(name, v, 0.0, high, open_low=True) for v in values], (n,)
    ).astype(float)


def targets(table: pd.DataFrame, target_omega=None, target_prespin=None) -> np.ndarray:
    """Target wheel speed per row [rad/s]: ``target_omega``, or ``target_prespin`` x speed / R
    (the pre-spin fraction of the row's touchdown ground speed); +inf if neither is given."""
    n = len(table)
    if target_omega is not None and target_prespin is not None:
        raise InputError("give target_omega or target_prespin, not both")
    if target_omega is not None:
        return _per_row("target_omega", target_omega, n, 1000.0)
    if target_prespin is not None:
        prespin = _per_row("target_prespin", target_prespin, n, 2.0)
        return prespin * table["speed"].to_numpy() / table["tyre.radius"].to_numpy()
    return np.full(n, np.inf)


def _frame(table: pd.DataFrame, skip: tuple[str, ...] = ()) -> pd.DataFrame:
    """The design inputs, and the approach, turbine and wheel names set explicitly."""
    shown = [
        n
        for n in table.attrs.get("set", [])
        if n.startswith(("approach.", "turbine.")) or n in WHEEL_NAMES
    ]
    chosen = [n for n in DESIGN_NAMES + tuple(shown) if n not in skip and n in table.columns]
    frame = table[list(dict.fromkeys(chosen))].copy()
    frame.attrs = {}
    return frame


def _spin_columns(frame: pd.DataFrame, spun: dict, omega_target: np.ndarray) -> None:
    """The spin-up metrics; a row without a target has NaN target, time and required torque."""
    has_target = np.isfinite(omega_target)
    for name in turbine.SPIN_METRICS:
        frame[name] = spun[name]
    frame["required_torque_n_m"] = np.where(has_target, spun["required_torque_n_m"], np.nan)
    frame["target_omega_rad_s"] = np.where(has_target, omega_target, np.nan)
    frame["reached_target"] = np.isfinite(spun["time_to_target_s"])
    frame["spin_steps"] = spun["spin_steps"]


def touchdown_torque(table: pd.DataFrame, height: np.ndarray, dtype) -> np.ndarray:
    """The rotor's torque once the wheel rolls [N m]: at omega = v / R in an air stream U = v
    (the touchdown ground speed, no wind). The rotor's torque falls with the wheel speed, which
    rises from the pre-spin towards this value after contact."""
    table = table.copy()
    table["turbine.height"] = height
    batch = params_batch(table, dtype)
    speed = batch.landing.speed
    torque = turbine.turbine_output(batch, speed, speed / batch.tyre.radius)["torque_n_m"]
    return np.asarray(torque, dtype=float)


#: each mode's answers, which --uncertainty gives intervals of
UNCERTAIN = {
    "simulate": ("omega_final_rad_s", "prespin_final", "time_to_target_s"),
    "size": ("height_m", "omega_final_rad_s", "time_to_target_s"),
    "landing": ("min_prespin", "height_m", "spin_torque_n_m", "peak_temp_c"),
}


@dataclass(frozen=True)
class TurbineJob:
    """One approach-phase computation with its settings, checked when made.

    ``mode``: ``simulate`` (each row's spin-up, with a target for ``time_to_target_s`` if
    given), ``size`` (the smallest height reaching ``target_omega`` [rad/s] or
    ``target_prespin`` [-] of the touchdown speed) or ``landing`` (the chain of
    :func:`turbine_for_landing`, the target being each landing's minimum pre-spin under
    ``t_crit`` [degC] and ``p_max``). ``max_height`` [m] and ``tolerance`` [m] bound the sizing;
    ``rtol`` is the spin-up's integration tolerance (None: by precision,
    :func:`touchdown.physics.turbine.default_rtol`).
    """

    mode: str = "simulate"
    target_omega: Any = None
    target_prespin: Any = None
    t_crit: float = T_CRIT
    p_max: float = P_MAX
    prespin_tolerance: float = 1e-3
    max_height: float = 2.0
    tolerance: float = 1e-4
    rtol: float | None = None
    n_scan: int = 8
    max_iter: int = 40

    def __post_init__(self):
        if self.mode not in MODES:
            raise InputError(f"mode = {self.mode!r} is not allowed: must be one of "
                             f"{', '.join(MODES)}")  # fmt: skip
        if self.target_omega is not None and self.target_prespin is not None:
            raise InputError("give target_omega or target_prespin, not both")
        if self.mode == "size" and self.target_omega is None and self.target_prespin is None:
            raise InputError("size_turbine needs target_omega or target_prespin")
        if self.mode == "landing":
            check_options(self.t_crit, self.p_max, self.prespin_tolerance)
        check_scalar("max_height", self.max_height, 0.0, 5.0, open_low=True)
        name = "height_tolerance" if self.mode == "landing" else "tolerance"
        check_scalar(name, self.tolerance, 0.0, 0.1, open_low=True)
        check_count("n_scan", self.n_scan, 2, 200)
        check_count("max_iter", self.max_iter, 1, 200)
        if self.rtol is not None:
            check_scalar("rtol", self.rtol, 0.0, 1e-2, open_low=True)

    @classmethod
    def choose(cls, *, target_omega=None, target_prespin=None, height_given: bool = False,
               **settings: Any) -> TurbineJob:  # fmt: skip
        """The mode the targets ask for: ``target_prespin = "min"`` sizes each landing's rotor for
        its minimum pre-spin (``landing``); a target without given heights sizes (``size``);
        otherwise the given rotors are simulated (``simulate``)."""
        if target_omega is not None and target_prespin is not None:
            raise InputError("give --target-omega or --target-prespin, not both")
        prespin = None if target_prespin is None else list(np.atleast_1d(target_prespin))
        if prespin == ["min"]:
            if height_given:
                raise InputError("--target-prespin min sizes the rotor: leave out --height")
            return cls("landing", **settings)
        if prespin is not None and "min" in prespin:
            raise InputError("--target-prespin min cannot be mixed with numbers")
        sizing = (target_omega is not None or target_prespin is not None) and not height_given
        return cls("size" if sizing else "simulate", target_omega, target_prespin, **settings)

    @property
    def uncertain(self) -> tuple[str, ...]:
        """The columns --uncertainty gives intervals of: the mode's answers."""
        return UNCERTAIN[self.mode]

    def repeated(self, n: int) -> TurbineJob:
        """This job for a table of each row ``n`` times in a row (--uncertainty's rows x draws):
        per-row targets repeated with their rows."""

        def per_row(value):
            values = None if value is None else np.atleast_1d(np.asarray(value, dtype=object))
            return value if values is None or values.size == 1 else list(np.repeat(values, n))

        return dataclasses.replace(self, target_omega=per_row(self.target_omega),
                                   target_prespin=per_row(self.target_prespin))  # fmt: skip

    @property
    def kind(self) -> str:
        """The computation and its settings, as a sweep's run hash and metadata name them."""
        settings = {"mode": self.mode, "target_omega": _plain(self.target_omega),
                    "target_prespin": _plain(self.target_prespin), "t_crit": self.t_crit,
                    "p_max": self.p_max, "max_height": self.max_height,
                    "tolerance": self.tolerance, "rtol": self.rtol}  # fmt: skip
        return f"turbine {json.dumps(settings)}"

    def __call__(self, table: pd.DataFrame, options: RunOptions) -> pd.DataFrame:
        rtol = _rtol(self.rtol, options.dtype)
        if self.mode == "landing":  # the one mode that lands the wheel
            refuse_every_axle(table, "touchdown turbine --landing")
            return self._landing(table, options, rtol)
        omega_target = targets(table, self.target_omega, self.target_prespin)
        if self.mode == "size":
            sized = size_table(table, omega_target, options, max_height=self.max_height,
                               tolerance=self.tolerance, rtol=rtol, n_scan=self.n_scan,
                               max_iter=self.max_iter)  # fmt: skip
            frame = _frame(table, skip=("turbine.height",))
            # an unreachable row has no height; its spin metrics are those of the tallest rotor
            unreachable = sized["status"] == Status.UNREACHABLE
            frame["height_m"] = np.where(unreachable, np.nan, sized["height_m"])
            frame["iterations"] = sized["iterations"]
            frame["status"] = labels(sized["status"])
            frame["ok"] = good(sized["status"])
            _spin_columns(frame, sized["spin"], omega_target)
            return frame
        spun = run_spin(table, omega_target, options, rtol)
        frame = _frame(table)
        _spin_columns(frame, spun, omega_target)
        frame["status"] = labels(spun["status"])
        frame["ok"] = good(spun["status"])
        return frame

    def _landing(self, table: pd.DataFrame, options: RunOptions, rtol: float) -> pd.DataFrame:
        solved = solve_table(table, options, t_crit=self.t_crit, p_max=self.p_max,
                             tolerance=self.prespin_tolerance, n_scan=6, max_iter=30)  # fmt: skip
        prespin_status = labels(solved["status"])
        reachable = good(solved["status"])
        speed, radius = table["speed"].to_numpy(), table["tyre.radius"].to_numpy()
        omega_target = np.where(reachable, solved["min_prespin"] * speed / radius, np.inf)
        sized = size_table(table, omega_target, options,
                           max_height=self.max_height, tolerance=self.tolerance, rtol=rtol,
                           n_scan=self.n_scan, max_iter=self.max_iter)  # fmt: skip
        sizing_status = labels(sized["status"])
        fitted = reachable & good(sized["status"])
        height = np.where(fitted, sized["height_m"], 0.0)
        omega_final = np.where(fitted, sized["spin"]["omega_final_rad_s"], np.nan)
        checked = table.copy()
        checked["prespin"] = np.clip(np.nan_to_num(omega_final * radius / speed), 0.0, 2.0)
        # the rotor's torque adds to any drive torque the row already had (the pre-spin was
        # solved with that one); rows without a sized rotor are not checked
        rotor = touchdown_torque(table, height, options.dtype)
        checked["spin_torque"] = table["spin_torque"].to_numpy() + rotor
        skip = unstable_rows(checked) | ~fitted
        touchdown = results_frame(checked, run_table(checked, options, skip=skip))

        frame = _frame(table, skip=("turbine.height", "speed"))
        for name in ("sink_rate", "speed"):
            frame.insert(0, name, table[name].to_numpy())
        frame["t_crit_c"] = self.t_crit
        frame["min_prespin"] = solved["min_prespin"]
        frame["prespin_status"] = prespin_status
        frame["target_omega_rad_s"] = np.where(reachable, omega_target, np.nan)
        frame["height_m"] = np.where(reachable, sized["height_m"], np.nan)
        frame["sizing_status"] = np.where(reachable, sizing_status, Status.NOT_SIZED.label)
        frame["omega_final_rad_s"] = omega_final
        frame["prespin_final"] = omega_final * radius / speed
        frame["cp_mean"] = np.where(fitted, sized["spin"]["cp_mean"], np.nan)
        frame["torque_mean_n_m"] = np.where(fitted, sized["spin"]["torque_mean_n_m"], np.nan)
        frame["spin_torque_n_m"] = np.where(fitted, rotor, np.nan)
        frame["spin_steps"] = sized["spin"]["spin_steps"]
        frame["peak_temp_c"] = np.where(fitted, touchdown["peak_temp_c"].to_numpy(), np.nan)
        frame["wear_g"] = np.where(fitted, touchdown["wear_g"].to_numpy(), np.nan)
        frame["peak_margin_k"] = self.t_crit - frame["peak_temp_c"]
        later = np.where(~fitted, sizing_status, touchdown["status"].to_numpy())
        status = np.where(~reachable, prespin_status, later)
        frame["status"] = status
        frame["ok"] = status == Status.OK.label
        return frame


def _plain(value: Any) -> Any:
    if value is None:
        return None
    values = np.atleast_1d(np.asarray(value, dtype=object)).tolist()
    return values[0] if len(values) == 1 else values


#: each entry point's setting keywords -> :class:`TurbineJob`'s fields (the rest: the run's)
SIMULATE_SETTINGS = {k: k for k in ("target_omega", "target_prespin", "rtol")}
SIZE_SETTINGS = {k: k for k in ("target_omega", "target_prespin", "max_height", "tolerance",
                                "rtol", "n_scan", "max_iter")}  # fmt: skip
LANDING_SETTINGS = {
    **{k: k for k in ("t_crit", "p_max", "prespin_tolerance", "max_height", "rtol")},
    "height_tolerance": "tolerance",
}


def simulate_turbine(
    designs: Any = None, *, options: RunOptions | None = None, **settings: Any
) -> pd.DataFrame:
    """Spin-up of the wheel by its rotor during the approach, per design row.

    Args:
        designs: rows as for :func:`touchdown.simulate`; the ``approach.*`` and ``turbine.*``
            names set the air speed, time budget and rotor (``docs/approach.md``).
        target_omega, target_prespin: optional target (one value or one per row) for
            ``time_to_target_s``, ``required_torque_n_m`` (constant acceleration to the target
            within the budget) and ``reached_target`` (NaN, NaN and False without one).
        rtol: relative tolerance of the adaptive integration (None: 1e-8 in float64, 1.2e-6 in
            float32).
        options: a :class:`~touchdown.RunOptions`, or its fields as keywords.

    Returns:
        DataFrame: the design inputs, :data:`touchdown.physics.turbine.SPIN_METRICS`, ``spin_steps``
        (the integrator's accepted steps), ``status`` (ok, not_converged: more than
        :data:`touchdown.physics.turbine.MAX_STEPS` steps needed, nan), ``ok``.
    """
    job, run = job_settings(functools.partial(TurbineJob, "simulate"), settings,
                            SIMULATE_SETTINGS)  # fmt: skip
    return run_job(job, designs, options=options, **run)


def size_turbine(
    designs: Any = None, *, options: RunOptions | None = None, **settings: Any
) -> pd.DataFrame:
    """The smallest rotor height (for each row's diameter and configuration) that spins the
    wheel up to the target within ``approach.time``.

    Args:
        target_omega: target wheel speed [rad/s] (one value or one per row), or
        target_prespin: target pre-spin fraction of the row's touchdown speed (omega = p v / R).
        max_height: tallest rotor considered [m]; rows that need more are ``unreachable``.
        tolerance: on the height [m]; the answer is the safe end of the final bracket.
        rtol: as for :func:`simulate_turbine`.
        n_scan, max_iter: the bracketing scan's points and the Newton steps after it.

        These settings are :class:`TurbineJob`'s (its fields hold the defaults); the other
        keywords are the run's (:class:`~touchdown.RunOptions`' fields, or ``options``).

    Returns:
        DataFrame: design inputs (the row's height is ignored), ``target_omega_rad_s``,
        ``height_m``, ``iterations``, ``status`` (solved, safe_at_zero, unreachable,
        not_converged, nan), ``ok``, and the spin-up metrics of the sized rotor (of a
        ``max_height`` rotor where the target is unreachable; ``height_m`` is NaN there).
    """
    job, run = job_settings(functools.partial(TurbineJob, "size"), settings, SIZE_SETTINGS)
    return run_job(job, designs, options=options, **run)


def turbine_for_landing(
    landings: Any = None, *, options: RunOptions | None = None, **settings: Any
) -> pd.DataFrame:
    """End to end, per landing and rotor design: the minimum pre-spin (:func:`min_prespin`) ->
    its wheel speed omega = p v / R -> the smallest rotor height reaching it within
    ``approach.time`` -> the touchdown with the pre-spin the rotor really reaches and its torque
    kept on after contact (``spin_torque``, :func:`touchdown_torque`).

    Settings (:class:`TurbineJob`'s fields hold the defaults): ``t_crit`` [degC], ``p_max`` and
    ``prespin_tolerance`` of the pre-spin solver, ``max_height`` [m] and ``height_tolerance``
    [m] of the sizing, ``rtol`` of the spin-up; the other keywords are the run's
    (:class:`~touchdown.RunOptions`' fields, or ``options``).

    Returns:
        DataFrame: landing and design inputs, ``min_prespin``, ``prespin_status``,
        ``target_omega_rad_s``, ``height_m``, ``sizing_status``, ``omega_final_rad_s``,
        ``prespin_final``, ``spin_torque_n_m``, ``spin_steps``, the touchdown's ``peak_temp_c``
        and ``wear_g``, ``peak_margin_k`` (t_crit - peak), ``status`` (the first of prespin /
        sizing / touchdown statuses that is not fine, else ``ok``) and ``ok``.
    """
    job, run = job_settings(functools.partial(TurbineJob, "landing"), settings, LANDING_SETTINGS)
    return run_job(job, landings, options=options, **run)


def turbine_history(
    designs: Any = None,
    *,
    samples: int = 451,
    rtol: float | None = None,
    options: RunOptions | None = None,
    **run: Any,
) -> dict[str, np.ndarray]:
    """Time histories of the spin-up at ``samples`` evenly spaced times over each budget:
    ``time_s``, ``omega_rad_s``, ``torque_n_m`` (rotor), each ``(rows, samples)``, and
    ``status`` ``(rows,)``."""
    samples = check_count("samples", samples, 2, 100_000)
    options = run_options(options, **run)
    dtype = options.dtype
    table = options.table(designs)
    batch = params_batch(table, dtype)
    kernel = history_kernel(samples, _rtol(rtol, dtype))
    metrics, history = kernel(batch, jnp.full(len(table), jnp.inf, dtype))
    history = {k: np.asarray(v) for k, v in jax.device_get(history).items()}
    history["status"] = labels(np.asarray(metrics["status"]))
    budget = table["approach.time"].to_numpy()[:, None]
    history["time_s"] = budget * np.linspace(0.0, 1.0, samples)[None, :]
    return history
