"""Approach phase (MODEL.md section 13): spinning the wheel in the air before touchdown.

Pure JAX functions of one design (a :class:`~touchdown.params.Params` whose ``approach`` and
``turbine`` groups say the air speed, the time budget and the Savonius rotor on the rim), vmapped
over rows:

- :func:`wheel_aero`: the forces on the isolated wheel at air speed U and wheel speed omega, and
  the torque that resists its rotation;
- :func:`turbine_output`: tip-speed ratio, torque and power coefficients, torque and power of the
  rotor;
- :func:`spin_up`: I domega/dt = T_turbine(omega, U) - T_resist(omega, U) over the time budget
  (classic RK4 with a fixed number of steps), with its metrics and, on request, the history (the
  table-level entries choose each row's steps by step doubling, :func:`refine_steps`);
- :func:`size_height`: the smallest rotor height that reaches a target wheel speed within the
  budget (coarse scan + safeguarded Newton on d omega_final / d height from one ``jvp``).

The table-level entries (:func:`simulate_turbine`, :func:`size_turbine`,
:func:`turbine_for_landing`) resolve and validate rows like :func:`touchdown.simulate`; the last one
chains minimum pre-spin -> target wheel speed -> rotor height -> touchdown with the rotor's torque
still on. Equations, coefficients and their sources: ``docs/approach.md``.
"""

from __future__ import annotations

import dataclasses
import functools
from collections.abc import Callable
from pathlib import Path
from typing import Any

import jax
import jax.numpy as jnp
import numpy as np
import pandas as pd

from touchdown._roots import NOT_CONVERGED, SAFE_AT_START, SOLVED, UNREACHABLE, search
from touchdown.batch import _bucket, params_batch, resolve_dtype, results_frame, run_table
from touchdown.params import Params
from touchdown.prespin import P_MAX, PRESPIN_STATUS, check_options, solve_table
from touchdown.scenarios import InputError, build_table, check_count, check_scalar, unstable_rows

GRAVITY = 9.81  # m/s^2
#: air speed at which the side-drag coefficient approach.side_drag_coefficient was found [m/s]
SIDE_DRAG_REF_SPEED = 80.7
#: wheel speed over which the bearing resistance takes its sign [rad/s]: a rotor too weak to beat
#: the bearing leaves the wheel (nearly) at rest instead of turning it backwards
BEARING_SIGN_SCALE = 0.1

#: reduced-order torque-coefficient curve C_t = C_t0 (1 - TSR / TSR_run) of the rotor at the
#: best overlap, no shield: (blades, stages) -> (C_t0, TSR_run). Sources in docs/approach.md.
CONFIGURATIONS = {
    (2, 1): (0.45, 1.7),  # MODEL.md 13: C_p,max = 0.19 at TSR 0.85
    (3, 1): (0.40, 1.35),  # three buckets: ~0.7 of the two-bucket C_p,max, at a lower TSR
    (2, 2): (0.495, 1.7),  # two stages turned 90 deg: +10 % torque, no dead angle
    (3, 2): (0.44, 1.35),
}
#: torque gain of an upstream plate shielding the returning blade
SHIELD_GAIN = 1.3
#: overlap ratio of the best rotors, and the curvature of the fall away from it: the factor
#: 1 - k (beta - beta_best)^2 is 0.93 at no overlap and 0.6 at beta = 0.5
OVERLAP_BEST = 0.15
OVERLAP_CURVATURE = 0.4 / (0.5 - OVERLAP_BEST) ** 2

#: statuses of a spin-up row and of a sizing row
SPIN_STATUS = ("ok", "unstable", "nan", "not_converged")
SPIN_OK, SPIN_UNSTABLE, SPIN_NAN, SPIN_NOT_CONVERGED = range(4)
#: (the first four are touchdown._roots.search's codes, in its order)
SIZE_STATUS = ("solved", "safe_at_zero", "unreachable", "not_converged", "unstable", "nan")
UNSTABLE, FAILED = 4, 5
#: RK4 is stable for a decay rate lambda while lambda dt < 2.78; rows beyond this get status
#: unstable
RK4_STABILITY = 2.5
#: the most RK4 steps :func:`refine_steps` gives a row (twice the largest ``n_steps`` allowed)
MAX_STEPS = 200_000
#: relative tolerance between a spin-up and one at half its steps (:func:`spins_agree`); RK4 is
#: fourth order, so the finer run's own error is about 1/15 of the difference
SPIN_RTOL = 1e-4


# --- physics of one design -----------------------------------------------------------------------


def wheel_aero(params: Params, air_speed, omega) -> dict[str, Any]:
    """Forces on the isolated wheel in the air [N] and the torque resisting its spin [N m].

    F_Dt = 1/2 rho C_Dt (2 R D) U^2 (translational drag), F_Dr = 1/2 rho C_Dr(U) (2 pi R^2) R^2
    omega |omega| (side/rotational drag), F_L = lift_correction 2 rho pi R^2 omega U D
    (Kutta-Joukowski; downward for a wheel turning in the rolling sense, so it adds to the
    weight), F_ts = sqrt((m_w g + F_L)^2 + F_Dt^2) (shaft load), F_rol = C_r F_ts (bearing);
    resisting torque (F_Dr + F_rol) r_arm with r_arm = torque_arm_fraction r_rim.
    """
    a, tyre = params.approach, params.tyre
    rho = a.air_density
    radius, width = tyre.radius, tyre.width
    drag = 0.5 * rho * a.drag_coefficient * (2.0 * radius * width) * air_speed**2
    side_coefficient = (
        a.side_drag_coefficient * (air_speed / SIDE_DRAG_REF_SPEED) ** a.side_drag_speed_exponent
    )
    side_area = 2.0 * jnp.pi * radius**2
    side = 0.5 * rho * side_coefficient * side_area * radius**2 * omega * jnp.abs(omega)
    lift = a.lift_correction * 2.0 * rho * jnp.pi * radius**2 * omega * air_speed * width
    shaft = jnp.sqrt((params.gear.wheel_mass * GRAVITY + lift) ** 2 + drag**2)
    bearing = a.bearing_coefficient * shaft * jnp.tanh(omega / BEARING_SIGN_SCALE)
    arm = a.torque_arm_fraction * tyre.rim_radius
    return {
        "drag_n": drag,
        "side_drag_n": side,
        "lift_n": lift,
        "shaft_load_n": shaft,
        "bearing_n": bearing,
        "resisting_torque_n_m": (side + bearing) * arm,
    }


def turbine_curve(turbine) -> tuple[Any, Any]:
    """(C_t0, TSR_run) of the rotor: the configuration's curve times the overlap and shield
    factors and ``turbine.torque_factor``."""
    two = turbine.blades < 2.5
    single = turbine.stages < 1.5

    def pick(i):
        return jnp.where(
            two,
            jnp.where(single, CONFIGURATIONS[2, 1][i], CONFIGURATIONS[2, 2][i]),
            jnp.where(single, CONFIGURATIONS[3, 1][i], CONFIGURATIONS[3, 2][i]),
        )

    overlap = 1.0 - OVERLAP_CURVATURE * (turbine.overlap - OVERLAP_BEST) ** 2
    shield = jnp.where(turbine.shield > 0.5, SHIELD_GAIN, 1.0)
    return pick(0) * overlap * shield * turbine.torque_factor, pick(1)


def turbine_output(params: Params, air_speed, omega) -> dict[str, Any]:
    """The rotor turning with the wheel: TSR = R_t omega / U, C_t = C_t0 (1 - TSR / TSR_run)
    (negative beyond TSR_run: the rotor then brakes), C_p = C_t TSR, torque
    T_t = 1/2 rho C_t (d h) U^2 R_t [N m], power T_t omega [W] = C_p x wind power
    1/2 rho (d h) U^3."""
    turbine = params.turbine
    rho = params.approach.air_density
    radius = 0.5 * turbine.diameter
    area = turbine.diameter * turbine.height
    tsr = radius * omega / air_speed
    ct0, tsr_run = turbine_curve(turbine)
    ct = ct0 * (1.0 - tsr / tsr_run)
    torque = 0.5 * rho * ct * area * air_speed**2 * radius
    return {
        "tsr": tsr,
        "ct": ct,
        "cp": ct * tsr,
        "torque_n_m": torque,
        "power_w": torque * omega,
        "wind_power_w": 0.5 * rho * area * air_speed**3,
    }


def net_torque(params: Params, air_speed, omega):
    """Rotor torque minus resisting torque on the wheel [N m]."""
    return (
        turbine_output(params, air_speed, omega)["torque_n_m"]
        - wheel_aero(params, air_speed, omega)["resisting_torque_n_m"]
    )


def required_torque(params: Params, omega_target, steps: int = 101) -> dict[str, Any]:
    """Drive torque for a constant acceleration from ``approach.omega0`` to ``omega_target``
    within ``approach.time``: T_req(t) = I domega/dt + T_resist(omega(t), U).

    Returns ``time_s`` and ``torque_n_m`` over the profile (``steps`` points) and its peak."""
    a = params.approach
    fraction = jnp.linspace(0.0, 1.0, steps, dtype=jnp.result_type(a.time))
    omega = a.omega0 + (omega_target - a.omega0) * fraction
    rate = (omega_target - a.omega0) / a.time
    resisting = wheel_aero(params, a.air_speed, omega)["resisting_torque_n_m"]
    torque = params.tyre.inertia * rate + resisting
    return {"time_s": fraction * a.time, "torque_n_m": torque, "peak_n_m": jnp.max(torque)}


def terminal_omega(params: Params, iterations: int = 60):
    """The wheel speed where the rotor's torque balances the resistance [rad/s] (net torque
    falls with omega: bisection between 0 and the rotor's runaway speed TSR_run U / R_t)."""
    u = params.approach.air_speed
    _, tsr_run = turbine_curve(params.turbine)
    high = tsr_run * u / (0.5 * params.turbine.diameter)
    low = jnp.zeros_like(high)

    def halve(_, bounds):
        lo, hi = bounds
        mid = 0.5 * (lo + hi)
        up = net_torque(params, u, mid) > 0
        return jnp.where(up, mid, lo), jnp.where(up, hi, mid)

    lo, hi = jax.lax.fori_loop(0, iterations, halve, (low, high))
    return 0.5 * (lo + hi)


def compensated_sum(total, low, increment):
    """(total + increment, its rounding error) with Kahan's compensation ``low`` carried from the
    last sum: a float32 sum of 1e5 step increments stays within a few ulps instead of drifting
    by up to 1e5 of them (the spin-up's speed and integrals over long budgets)."""
    corrected = increment - low
    new = total + corrected
    return new, (new - total) - corrected


def _spin_rate(params: Params):
    """domega/dt [rad/s^2] of the wheel in the approach air stream, as a function of omega."""
    return lambda omega: net_torque(params, params.approach.air_speed, omega) / params.tyre.inertia


def _step(params: Params, n_steps):
    return params.approach.time / jnp.asarray(n_steps, jnp.result_type(params.approach.time))


def _rk4_step(rate, omega, dt):
    """One classic RK4 step of domega/dt = rate(omega) from ``omega`` = (speed, its compensation,
    :func:`compensated_sum`): (the new pair, the four stage speeds)."""
    speed, low = omega
    k1 = rate(speed)
    w2 = speed + 0.5 * dt * k1
    k2 = rate(w2)
    w3 = speed + 0.5 * dt * k2
    k3 = rate(w3)
    w4 = speed + dt * k3
    k4 = rate(w4)
    increment = dt / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
    return compensated_sum(speed, low, increment), (speed, w2, w3, w4)


def final_speed(params: Params, n_steps):
    """The wheel speed at the end of ``approach.time`` [rad/s]: :func:`spin_up`'s steps without
    its metrics, what the sizing iterates on (n_steps may be traced)."""
    rate, dt = _spin_rate(params), _step(params, n_steps)
    omega0 = params.approach.omega0 * jnp.ones_like(dt)
    start = (omega0, jnp.zeros_like(omega0))
    return jax.lax.fori_loop(0, n_steps, lambda _, omega: _rk4_step(rate, omega, dt)[0], start)[0]


def spin_up(params: Params, omega_target, n_steps: int, history: bool = False):
    """Integrate I domega/dt = net torque over ``approach.time`` for one design (RK4, ``n_steps``
    equal steps).

    Returns (metrics, history): scalar metrics (see :data:`SPIN_METRICS`) and, if ``history``,
    ``omega_rad_s`` and ``torque_n_m`` at the ``n_steps + 1`` step ends (else None). Time means
    (``torque_mean_n_m``, ``cp_mean``, ``power_mean_w``) and works are integrated with omega, by
    the same RK4 stages (fourth order); ``time_to_target_s`` interpolates linearly in the step
    where omega first reaches ``omega_target`` (0 if it starts there, NaN if it does not get there
    within the budget).
    """
    a = params.approach
    u = a.air_speed
    rate, dt = _spin_rate(params), _step(params, n_steps)

    def sample(omega):
        out = turbine_output(params, u, omega)
        resist = wheel_aero(params, u, omega)["resisting_torque_n_m"]
        return jnp.stack([out["torque_n_m"], out["cp"], out["power_w"], resist * omega])

    def step(carry, k):
        (omega, omega_low), reached, (integrals, integrals_low) = carry
        # the integrals ride along as RK4 quadratures of the stage speeds: fourth order like omega
        (new, omega_low), stages = _rk4_step(rate, (omega, omega_low), dt)
        s1, s2, s3, s4 = (sample(w) for w in stages)
        integrals, integrals_low = compensated_sum(
            integrals, integrals_low, dt / 6.0 * (s1 + 2.0 * s2 + 2.0 * s3 + s4)
        )
        crossing = jnp.isnan(reached) & (new >= omega_target)
        fraction = (omega_target - omega) / (new - omega)
        reached = jnp.where(crossing, (k + jnp.clip(fraction, 0.0, 1.0)) * dt, reached)
        out = jnp.stack([new, sample(new)[0]]) if history else None
        return ((new, omega_low), reached, (integrals, integrals_low)), out

    omega0 = a.omega0 * jnp.ones_like(dt)
    first = sample(omega0)
    reached0 = jnp.where(omega0 >= omega_target, 0.0, jnp.nan) * jnp.ones_like(dt)
    zero = jnp.zeros_like(first)
    init = ((omega0, jnp.zeros_like(omega0)), reached0, (zero, zero))
    if history:
        carry, trace = jax.lax.scan(step, init, jnp.arange(n_steps, dtype=dt.dtype))
    else:  # n_steps may be traced: one compilation serves every count (refine_steps)
        carry = jax.lax.fori_loop(0, n_steps, lambda k, c: step(c, k.astype(dt.dtype))[0], init)
    (omega, _), reached, (integrals, _) = carry
    torque_int, cp_int, power_int, resist_work = integrals
    # the slope at the start and end speeds; where RK4 blew up (omega NaN) the end is the
    # terminal speed, towards which omega moves monotonically (a scalar autonomous ODE)
    terminal = terminal_omega(params)
    end_speed = jnp.where(jnp.isfinite(omega), omega, terminal)
    slope = jnp.maximum(jnp.abs(jax.grad(rate)(omega0)), jnp.abs(jax.grad(rate)(end_speed)))
    finite = jnp.where(jnp.isfinite(omega), SPIN_OK, SPIN_NAN)
    status = jnp.where(slope * dt > RK4_STABILITY, SPIN_UNSTABLE, finite)
    speed = params.landing.speed
    end = turbine_output(params, u, omega)
    metrics = {
        "omega_final_rad_s": omega,
        "prespin_final": omega * params.tyre.radius / speed,
        "tsr_final": end["tsr"],
        "terminal_omega_rad_s": terminal,
        "time_to_target_s": reached,
        "torque_mean_n_m": torque_int / a.time,
        "cp_mean": cp_int / a.time,
        "power_mean_w": power_int / a.time,
        "turbine_work_j": power_int,
        "resisting_work_j": resist_work,
        "required_torque_n_m": required_torque(params, omega_target)["peak_n_m"],
        "status": status.astype(jnp.int32),
    }
    if not history:
        return metrics, None
    omega_trace = jnp.concatenate([omega0[None], trace[:, 0]])
    torque_trace = jnp.concatenate([first[0][None], trace[:, 1]])
    return metrics, {"omega_rad_s": omega_trace, "torque_n_m": torque_trace}


#: metric columns of :func:`spin_up` (besides ``status``)
SPIN_METRICS = (
    "omega_final_rad_s",
    "prespin_final",
    "tsr_final",
    "terminal_omega_rad_s",
    "time_to_target_s",
    "torque_mean_n_m",
    "cp_mean",
    "power_mean_w",
    "turbine_work_j",
    "resisting_work_j",
    "required_torque_n_m",
)


def with_height(params: Params, height) -> Params:
    return dataclasses.replace(params, turbine=dataclasses.replace(params.turbine, height=height))


def size_height(params: Params, omega_target, max_height, tolerance, n_steps, n_scan, max_iter):
    """The smallest rotor height in [0, max_height] whose wheel reaches ``omega_target`` within
    the budget, for a batch (every leaf ``(rows,)``).

    The final wheel speed rises with the height (the rotor's torque is proportional to it, the
    resistance does not depend on it), so a scan of ``n_scan`` heights brackets the answer and
    the safeguarded Newton iteration of :mod:`touchdown._roots` closes it to ``tolerance`` [m]
    with d omega_final / d height from a ``jvp``. Returns (height, omega_final at it, iterations,
    status): the safe end of the bracket, so omega_final >= omega_target.
    """

    def final(batch, height):
        return jax.vmap(lambda p, h: final_speed(with_height(p, h), n_steps))(batch, height)

    n = omega_target.shape[0]
    grid = jnp.linspace(0.0, 1.0, n_scan, dtype=omega_target.dtype) * max_height
    tiled = jax.tree.map(lambda x: jnp.repeat(x, n_scan), params)
    scanned = final(tiled, jnp.tile(grid, n)).reshape(n, n_scan)

    def shortfall_and_slope(height):
        value, slope = jax.jvp(lambda h: final(params, h), (height,), (jnp.ones_like(height),))
        return omega_target - value, -slope

    height, shortfall, iterations, status = search(
        shortfall_and_slope, grid, omega_target[:, None] - scanned, tolerance, max_iter
    )
    return height, omega_target - shortfall, iterations, status


# --- tables of designs ---------------------------------------------------------------------------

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


@functools.cache
def spin_kernel():
    """Jitted :func:`spin_up` metrics over a batch: (Params (rows,), omega_target (rows,),
    n_steps), the step count traced, so that one compilation serves every count."""
    return jax.jit(jax.vmap(lambda p, w, n: spin_up(p, w, n)[0], in_axes=(0, 0, None)))


@functools.lru_cache(maxsize=16)
def history_kernel(n_steps: int):
    """Jitted :func:`spin_up` with its history (``n_steps`` + 1 samples) over a batch."""
    return jax.jit(jax.vmap(lambda p, w: spin_up(p, w, n_steps, True)))


@functools.lru_cache(maxsize=16)
def size_kernel(n_scan: int, max_iter: int):
    """Jitted :func:`size_height` over a batch, the step count traced as in :func:`spin_kernel`."""
    return jax.jit(lambda p, w, h, tol, n: size_height(p, w, h, tol, n, n_scan, max_iter))


def _chunks(table: pd.DataFrame, dtype, chunk_size: int):
    """(rows, Params batch padded to a bucketed length) over the table."""
    if chunk_size < 1:
        raise InputError(f"chunk_size = {chunk_size} is not allowed: must be >= 1")
    for start in range(0, len(table), chunk_size):
        rows = np.arange(start, min(start + chunk_size, len(table)))
        size = _bucket(rows.size, chunk_size)
        padded = np.concatenate([rows, np.full(size - rows.size, rows[-1])])
        yield rows, padded, params_batch(table.iloc[padded], dtype)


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


#: wheel parameters the approach uses, shown when set explicitly (by the caller or the preset)
WHEEL_NAMES = (
    "speed", "tyre.inertia", "tyre.radius", "tyre.width", "tyre.rim_radius", "gear.wheel_mass",
)  # fmt: skip


def _frame(table: pd.DataFrame, skip: tuple[str, ...] = ()) -> pd.DataFrame:
    """The design inputs, and the approach, turbine and wheel names set explicitly."""
    shown = [
        n
        for n in table.attrs.get("set", [])
        if n.startswith(("approach.", "turbine.")) or n in WHEEL_NAMES
    ]
    chosen = [n for n in DESIGN_NAMES + tuple(shown) if n not in skip and n in table.columns]
    return table[list(dict.fromkeys(chosen))].copy()


def refine_steps(evaluate: Callable[[np.ndarray | None, int], dict], n: int, n_steps: int,
                 agree: Callable[[dict, dict, np.ndarray | None], np.ndarray]) -> dict:  # fmt: skip
    """Results of ``n`` rows by step doubling: every row runs at ``n_steps`` and ``2 n_steps`` RK4
    steps, and again at twice the steps while its last two runs disagree, up to
    :data:`MAX_STEPS`. A row keeps its finest run, so its result depends on the row alone.

    ``evaluate(rows, steps)`` gives the results of the rows ``rows`` (an index array; None: all)
    at ``steps`` steps, a dict of per-row arrays (or of such dicts); ``agree(coarse, fine, rows)``
    says per row whether two such results of those rows agree. Adds ``rk4_steps`` (the count of
    the kept run) and ``converged`` (False where the last two runs still disagree at MAX_STEPS).
    """
    coarse = evaluate(None, n_steps)
    steps = 2 * n_steps
    out = evaluate(None, steps)
    out["rk4_steps"] = np.full(n, steps)
    out["converged"] = np.ones(n, bool)
    again = np.flatnonzero(~agree(coarse, out, None))
    while again.size:
        if steps >= MAX_STEPS:
            out["converged"][again] = False
            break
        steps = min(2 * steps, MAX_STEPS)
        finer = evaluate(again, steps)
        disagree = ~agree(_take(out, again), finer, again)
        _assign(out, again, finer)
        out["rk4_steps"][again] = steps
        again = again[disagree]
    return out


def _take(results: dict, rows: np.ndarray) -> dict:
    return {k: _take(v, rows) if isinstance(v, dict) else v[rows] for k, v in results.items()}


def _assign(out: dict, rows: np.ndarray, result: dict) -> None:
    for name, values in result.items():
        if isinstance(values, dict):
            _assign(out[name], rows, values)
        else:
            out[name][rows] = values


def _subset(table: pd.DataFrame, rows: np.ndarray | None) -> pd.DataFrame:
    if rows is None:
        return table
    sub = table.iloc[rows]
    sub.attrs = table.attrs
    return sub


def _close(coarse, fine, floor) -> np.ndarray:
    """|fine - coarse| <= SPIN_RTOL max(|fine|, floor), NaN agreeing with NaN only."""
    both_nan = np.isnan(coarse) & np.isnan(fine)
    with np.errstate(invalid="ignore"):
        near = np.abs(fine - coarse) <= SPIN_RTOL * np.maximum(np.abs(fine), floor)
    return both_nan | near


def spins_agree(coarse: dict, fine: dict, budget: np.ndarray) -> np.ndarray:
    """Per row: two spin-ups (:func:`spin_fixed_steps` results) at different step counts agree,
    i.e. both fail alike with a non-finite result (``nan``: more steps would not help), or
    neither is ``unstable`` and the final speed (floor: the bearing's sign scale), the works
    (their common scale, floor 1 J) and the time to target (scale: the time budget ``budget``
    [s]) are within SPIN_RTOL. The time means are quadratures on the same steps as the works."""
    both_nan = (coarse["status"] == SPIN_NAN) & (fine["status"] == SPIN_NAN)
    stable = (coarse["status"] != SPIN_UNSTABLE) & (fine["status"] != SPIN_UNSTABLE)
    work = np.maximum(np.abs(fine["turbine_work_j"]), np.abs(fine["resisting_work_j"]))
    near = (
        _close(coarse["omega_final_rad_s"], fine["omega_final_rad_s"], BEARING_SIGN_SCALE)
        & _close(coarse["turbine_work_j"], fine["turbine_work_j"], np.maximum(work, 1.0))
        & _close(coarse["resisting_work_j"], fine["resisting_work_j"], np.maximum(work, 1.0))
        & _close(coarse["time_to_target_s"], fine["time_to_target_s"], budget)
    )
    return both_nan | (stable & near)


def run_spin(table: pd.DataFrame, omega_target: np.ndarray, *, dtype, n_steps: int,
             chunk_size: int = 4096) -> dict[str, np.ndarray]:  # fmt: skip
    """:func:`spin_up` on every row of a resolved table by step doubling from ``n_steps``
    (:func:`refine_steps`): metric name -> (rows,) array, with ``rk4_steps``; ``status``
    not_converged where the runs still disagree at MAX_STEPS."""
    budget = table["approach.time"].to_numpy()

    def evaluate(rows, steps):
        target = omega_target if rows is None else omega_target[rows]
        return spin_fixed_steps(_subset(table, rows), target, dtype, steps, chunk_size)

    def agree(coarse, fine, rows):
        return spins_agree(coarse, fine, budget if rows is None else budget[rows])

    spun = refine_steps(evaluate, len(table), n_steps, agree)
    settled = spun["converged"] | (spun["status"] != SPIN_OK)
    spun["status"] = np.where(settled, spun["status"], SPIN_NOT_CONVERGED)
    return spun


def spin_fixed_steps(table: pd.DataFrame, omega_target: np.ndarray, dtype, n_steps: int,
             chunk_size: int) -> dict[str, np.ndarray]:  # fmt: skip
    """:func:`spin_up` at ``n_steps`` steps on every row (no step doubling): metric name ->
    (rows,) array, with ``status``."""
    n = len(table)
    out = {name: np.full(n, np.nan) for name in SPIN_METRICS}
    out["status"] = np.zeros(n, np.int32)
    kernel = spin_kernel()
    for rows, padded, batch in _chunks(table, dtype, chunk_size):
        metrics = kernel(batch, jnp.asarray(omega_target[padded], dtype), n_steps)
        for name, values in jax.device_get(metrics).items():
            out[name][rows] = np.asarray(values)[: rows.size]
    return out


def _spin_columns(frame: pd.DataFrame, spun: dict, omega_target: np.ndarray) -> None:
    """The spin-up metrics; a row without a target has NaN target, time and required torque."""
    has_target = np.isfinite(omega_target)
    for name in SPIN_METRICS:
        frame[name] = spun[name]
    frame["required_torque_n_m"] = np.where(has_target, spun["required_torque_n_m"], np.nan)
    frame["target_omega_rad_s"] = np.where(has_target, omega_target, np.nan)
    frame["reached_target"] = np.isfinite(spun["time_to_target_s"])


def simulate_turbine(
    designs: Any = None,
    *,
    target_omega=None,
    target_prespin=None,
    n_steps: int = 225,
    preset: str = "default",
    params: str | Path | dict | None = None,
    overrides: dict | None = None,
    precision: str | None = None,
    chunk_size: int = 4096,
) -> pd.DataFrame:
    """Spin-up of the wheel by its rotor during the approach, per design row.

    Args:
        designs: rows as for :func:`touchdown.simulate`; the ``approach.*`` and ``turbine.*``
            names set the air speed, time budget and rotor (``docs/approach.md``).
        target_omega, target_prespin: optional target (one value or one per row) for
            ``time_to_target_s``, ``required_torque_n_m`` (constant acceleration to the target
            within the budget) and ``reached_target`` (NaN, NaN and False without one).
        n_steps: RK4 steps over ``approach.time`` of each row's first run: it runs again at
            twice the steps, and again while the last two runs disagree (step doubling up to
            :data:`MAX_STEPS`, :func:`refine_steps`); the finest run is kept.

    Returns:
        DataFrame: the design inputs, :data:`SPIN_METRICS`, ``rk4_steps`` (the count of the
        kept run), ``status`` (ok, unstable, nan, not_converged: the last two runs still differ
        at MAX_STEPS), ``ok``.
    """
    n_steps = check_count("n_steps", n_steps, 10, 100_000)
    dtype = np.dtype(resolve_dtype(precision))
    table = build_table(designs, preset=preset, params=params, overrides=overrides)
    omega_target = targets(table, target_omega, target_prespin)
    return spin_frame(table, omega_target, dtype=dtype, n_steps=n_steps, chunk_size=chunk_size)


def spin_frame(table: pd.DataFrame, omega_target: np.ndarray, *, dtype, n_steps: int,
               chunk_size: int = 4096) -> pd.DataFrame:  # fmt: skip
    """:func:`simulate_turbine` on a resolved table."""
    spun = run_spin(table, omega_target, dtype=dtype, n_steps=n_steps, chunk_size=chunk_size)
    frame = _frame(table)
    _spin_columns(frame, spun, omega_target)
    frame["rk4_steps"] = spun["rk4_steps"]
    frame["status"] = np.asarray(SPIN_STATUS, dtype=object)[spun["status"]]
    frame["ok"] = frame["status"] == "ok"
    return frame


def turbine_history(designs: Any = None, *, n_steps: int = 450, preset: str = "default",
                    params=None, overrides=None, precision: str | None = None) -> dict:  # fmt: skip
    """Time histories of the spin-up at a fixed ``n_steps`` (no step doubling): ``time_s``,
    ``omega_rad_s``, ``torque_n_m`` (rotor), each ``(rows, n_steps + 1)``, and ``status``
    ``(rows,)``, the run's own (ok, unstable, nan): an unstable history is not to be read, and
    :func:`simulate_turbine`'s ``rk4_steps`` says the count that an accurate one needs."""
    n_steps = check_count("n_steps", n_steps, 10, 100_000)
    dtype = np.dtype(resolve_dtype(precision))
    table = build_table(designs, preset=preset, params=params, overrides=overrides)
    batch = params_batch(table, dtype)
    metrics, history = history_kernel(n_steps)(batch, jnp.full(len(table), jnp.inf, dtype))
    history = {k: np.asarray(v) for k, v in jax.device_get(history).items()}
    history["status"] = np.asarray(SPIN_STATUS, dtype=object)[np.asarray(metrics["status"])]
    budget = table["approach.time"].to_numpy()[:, None]
    history["time_s"] = budget * np.linspace(0.0, 1.0, n_steps + 1)[None, :]
    return history


def check_sizing(max_height: float, tolerance: float,
                 tolerance_name: str = "tolerance") -> tuple[float, float]:  # fmt: skip
    """The sizer's options, checked: max_height in (0, 5] m, tolerance in (0, 0.1] m (named in
    the message as the caller's argument ``tolerance_name``)."""
    return (
        check_scalar("max_height", max_height, 0.0, 5.0, open_low=True),
        check_scalar(tolerance_name, tolerance, 0.0, 0.1, open_low=True),
    )


def size_table(table: pd.DataFrame, omega_target: np.ndarray, *, dtype, max_height: float,
               tolerance: float, n_steps: int, n_scan: int, max_iter: int,
               chunk_size: int = 4096) -> dict[str, np.ndarray]:  # fmt: skip
    """:func:`size_height` on every row, then :func:`spin_up` at the sized height, both at one
    step count found by step doubling from ``n_steps`` (:func:`refine_steps`): two runs agree
    where their statuses match, and their heights within ``tolerance`` (sized rows) or their
    spin-ups of the tallest rotor (:func:`spins_agree`, unreachable rows); an unstable spin-up
    never agrees. Status not_converged where they still disagree at MAX_STEPS."""
    budget = table["approach.time"].to_numpy()

    def evaluate(rows, steps):
        target = omega_target if rows is None else omega_target[rows]
        return _size_at(_subset(table, rows), target, dtype, max_height, tolerance, steps,
                        n_scan, max_iter, chunk_size)  # fmt: skip

    def agree(coarse, fine, rows):
        status = fine["status"]
        spins = spins_agree(coarse["spin"], fine["spin"], budget if rows is None else budget[rows])
        with np.errstate(invalid="ignore"):
            heights = np.abs(fine["height_m"] - coarse["height_m"]) <= tolerance
        # a search that ran out of iterations, or a non-finite row: more steps would not help
        settled = np.where(np.isin(status, (SOLVED, SAFE_AT_START)), heights,
                           np.where(status == UNREACHABLE, spins, status != UNSTABLE))  # fmt: skip
        return (coarse["status"] == status) & settled

    sized = refine_steps(evaluate, len(table), n_steps, agree)
    fine = np.isin(sized["status"], (SOLVED, SAFE_AT_START, UNREACHABLE))
    sized["status"] = np.where(~sized["converged"] & fine, NOT_CONVERGED, sized["status"])
    return sized


def _size_at(table: pd.DataFrame, omega_target: np.ndarray, dtype, max_height: float,
             tolerance: float, n_steps: int, n_scan: int, max_iter: int,
             chunk_size: int) -> dict[str, np.ndarray]:  # fmt: skip
    n = len(table)
    height = np.full(n, np.nan)
    iterations = np.zeros(n, np.int32)
    status = np.full(n, FAILED, np.int32)
    kernel = size_kernel(n_scan, max_iter)
    for rows, padded, batch in _chunks(table, dtype, chunk_size):
        result = kernel(batch, jnp.asarray(omega_target[padded], dtype),
                        dtype.type(max_height), dtype.type(tolerance), n_steps)  # fmt: skip
        h, _, it, st = (np.asarray(v)[: rows.size] for v in jax.device_get(result))
        height[rows], iterations[rows], status[rows] = h, it, st
    sized = table.copy()
    sized["turbine.height"] = height
    sized.attrs = table.attrs
    spun = spin_fixed_steps(sized, omega_target, dtype, n_steps, chunk_size)
    spin_failed = (spun["status"] != SPIN_OK) & (status != UNREACHABLE)
    spin_status = np.where(spun["status"] == SPIN_UNSTABLE, UNSTABLE, FAILED)
    status = np.where(spin_failed, spin_status, status)
    return {"height_m": height, "iterations": iterations, "status": status, "spin": spun}


def size_turbine(
    designs: Any = None,
    *,
    target_omega=None,
    target_prespin=None,
    max_height: float = 2.0,
    tolerance: float = 1e-4,
    n_steps: int = 225,
    n_scan: int = 8,
    max_iter: int = 40,
    preset: str = "default",
    params: str | Path | dict | None = None,
    overrides: dict | None = None,
    precision: str | None = None,
    chunk_size: int = 4096,
) -> pd.DataFrame:
    """The smallest rotor height (for each row's diameter and configuration) that spins the
    wheel up to the target within ``approach.time``.

    Args:
        target_omega: target wheel speed [rad/s] (one value or one per row), or
        target_prespin: target pre-spin fraction of the row's touchdown speed (omega = p v / R).
        max_height: tallest rotor considered [m]; rows that need more are ``unreachable``.
        tolerance: on the height [m]; the answer is the safe end of the final bracket.
        n_steps: RK4 steps of the first run, as in :func:`simulate_turbine` (sizing and
            spin-up at one count, ``rk4_steps``; :func:`size_table`).

    Returns:
        DataFrame: design inputs (the row's height is ignored), ``target_omega_rad_s``,
        ``height_m``, ``iterations``, ``rk4_steps``, ``status`` (solved, safe_at_zero, unreachable,
        not_converged, unstable, nan), ``ok``, and the :data:`SPIN_METRICS` of the sized rotor
        (of a ``max_height`` rotor where the target is unreachable; ``height_m`` is NaN there).
    """
    if target_omega is None and target_prespin is None:
        raise InputError("size_turbine needs target_omega or target_prespin")
    max_height, tolerance = check_sizing(max_height, tolerance)
    n_steps = check_count("n_steps", n_steps, 10, 100_000)
    n_scan = check_count("n_scan", n_scan, 2, 200)
    max_iter = check_count("max_iter", max_iter, 1, 200)
    dtype = np.dtype(resolve_dtype(precision))
    table = build_table(designs, preset=preset, params=params, overrides=overrides)
    omega_target = targets(table, target_omega, target_prespin)
    return size_frame(table, omega_target, dtype=dtype, max_height=max_height,
                      tolerance=tolerance, n_steps=n_steps, n_scan=n_scan, max_iter=max_iter,
                      chunk_size=chunk_size)  # fmt: skip


def size_frame(table: pd.DataFrame, omega_target: np.ndarray, **options) -> pd.DataFrame:
    """:func:`size_turbine` on a resolved table (``options``: those of :func:`size_table`)."""
    sized = size_table(table, omega_target, **options)
    frame = _frame(table, skip=("turbine.height",))
    # an unreachable row has no height; its spin metrics are those of the tallest rotor
    frame["height_m"] = np.where(sized["status"] == UNREACHABLE, np.nan, sized["height_m"])
    frame["iterations"] = sized["iterations"]
    frame["status"] = np.asarray(SIZE_STATUS, dtype=object)[sized["status"]]
    frame["ok"] = np.isin(frame["status"], ("solved", "safe_at_zero"))
    _spin_columns(frame, sized["spin"], omega_target)
    frame["rk4_steps"] = sized["rk4_steps"]
    return frame


def touchdown_torque(params_table: pd.DataFrame, height: np.ndarray, dtype) -> np.ndarray:
    """The rotor's torque once the wheel rolls [N m]: at omega = v / R in an air stream U = v
    (the touchdown ground speed, no wind). The rotor's torque falls with the wheel speed, which
    rises from the pre-spin towards this value after contact."""
    table = params_table.copy()
    table["turbine.height"] = height
    batch = params_batch(table, dtype)
    speed = batch.landing.speed
    torque = turbine_output(batch, speed, speed / batch.tyre.radius)["torque_n_m"]
    return np.asarray(torque, dtype=float)


def turbine_for_landing(
    landings: Any = None,
    *,
    t_crit: float = 200.0,
    p_max: float = P_MAX,
    prespin_tolerance: float = 1e-3,
    max_height: float = 2.0,
    height_tolerance: float = 1e-4,
    n_steps: int = 225,
    preset: str = "default",
    params: str | Path | dict | None = None,
    overrides: dict | None = None,
    precision: str | None = None,
    chunk_size: int = 1024,
    devices: int | None = None,
) -> pd.DataFrame:
    """End to end, per landing and rotor design: the minimum pre-spin (:func:`min_prespin`) ->
    its wheel speed omega = p v / R -> the smallest rotor height reaching it within
    ``approach.time`` -> the touchdown with the pre-spin the rotor really reaches and its torque
    kept on after contact (``spin_torque``, :func:`touchdown_torque`).

    Returns:
        DataFrame: landing and design inputs, ``min_prespin``, ``prespin_status``,
        ``target_omega_rad_s``, ``height_m``, ``sizing_status``, ``omega_final_rad_s``,
        ``prespin_final``, ``spin_torque_n_m``, ``rk4_steps`` (of the sizing:
        :func:`size_table`), the touchdown's ``peak_temp_c`` and ``wear_g``,
        ``peak_margin_k`` (t_crit - peak), ``status`` (the first of prespin / sizing /
        touchdown statuses that is not fine, else ``ok``) and ``ok``.
    """
    t_crit, p_max, prespin_tolerance = check_options(t_crit, p_max, prespin_tolerance)
    max_height, height_tolerance = check_sizing(max_height, height_tolerance, "height_tolerance")
    n_steps = check_count("n_steps", n_steps, 10, 100_000)
    dtype = np.dtype(resolve_dtype(precision))
    table = build_table(landings, preset=preset, params=params, overrides=overrides)
    return landing_frame(table, dtype=dtype, t_crit=t_crit, p_max=p_max,
                         prespin_tolerance=prespin_tolerance, max_height=max_height,
                         height_tolerance=height_tolerance, n_steps=n_steps,
                         chunk_size=chunk_size, devices=devices)  # fmt: skip


def landing_frame(table: pd.DataFrame, *, dtype, t_crit: float, p_max: float,
                  prespin_tolerance: float, max_height: float, height_tolerance: float,
                  n_steps: int, chunk_size: int, devices: int | None) -> pd.DataFrame:  # fmt: skip
    """:func:`turbine_for_landing` on a resolved table, options checked."""
    solved = solve_table(table, t_crit=t_crit, p_max=p_max, tolerance=prespin_tolerance,
                         n_scan=6, max_iter=30, dtype=dtype, chunk_size=chunk_size,
                         devices=devices)  # fmt: skip
    prespin_status = np.asarray(PRESPIN_STATUS, dtype=object)[solved["status"]]
    reachable = np.isin(prespin_status, ("solved", "safe_at_zero"))
    speed, radius = table["speed"].to_numpy(), table["tyre.radius"].to_numpy()
    omega_target = np.where(reachable, solved["min_prespin"] * speed / radius, np.inf)
    sized = size_table(table, omega_target, dtype=dtype, max_height=max_height,
                       tolerance=height_tolerance, n_steps=n_steps, n_scan=8, max_iter=40,
                       chunk_size=4096)  # fmt: skip
    sizing_status = np.asarray(SIZE_STATUS, dtype=object)[sized["status"]]
    fitted = reachable & np.isin(sizing_status, ("solved", "safe_at_zero"))
    height = np.where(fitted, sized["height_m"], 0.0)
    omega_final = np.where(fitted, sized["spin"]["omega_final_rad_s"], np.nan)
    checked = table.copy()
    checked.attrs = table.attrs
    checked["prespin"] = np.clip(np.nan_to_num(omega_final * radius / speed), 0.0, 2.0)
    # the rotor's torque adds to any drive torque the row already had (the pre-spin was solved
    # with that one); rows without a sized rotor are not checked
    rotor = touchdown_torque(table, height, dtype)
    checked["spin_torque"] = table["spin_torque"].to_numpy() + rotor
    skip = unstable_rows(checked) | ~fitted
    results = run_table(checked, dtype=dtype, chunk_size=chunk_size, skip=skip, devices=devices)
    touchdown = results_frame(checked, results)

    frame = _frame(table, skip=("turbine.height", "speed"))
    for name in ("sink_rate", "speed"):
        frame.insert(0, name, table[name].to_numpy())
    frame["t_crit_c"] = t_crit
    frame["min_prespin"] = solved["min_prespin"]
    frame["prespin_status"] = prespin_status
    frame["target_omega_rad_s"] = np.where(reachable, omega_target, np.nan)
    frame["height_m"] = np.where(reachable, sized["height_m"], np.nan)
    frame["sizing_status"] = np.where(reachable, sizing_status, "not_sized")
    frame["omega_final_rad_s"] = omega_final
    frame["prespin_final"] = omega_final * radius / speed
    frame["cp_mean"] = np.where(fitted, sized["spin"]["cp_mean"], np.nan)
    frame["torque_mean_n_m"] = np.where(fitted, sized["spin"]["torque_mean_n_m"], np.nan)
    frame["spin_torque_n_m"] = np.where(fitted, rotor, np.nan)
    frame["rk4_steps"] = sized["rk4_steps"]
    frame["peak_temp_c"] = np.where(fitted, touchdown["peak_temp_c"].to_numpy(), np.nan)
    frame["wear_g"] = np.where(fitted, touchdown["wear_g"].to_numpy(), np.nan)
    frame["peak_margin_k"] = t_crit - frame["peak_temp_c"]
    status = np.where(~reachable, prespin_status,
                      np.where(~fitted, sizing_status, touchdown["status"].to_numpy()))  # fmt: skip
    frame["status"] = status
    frame["ok"] = status == "ok"
    return frame


__all__ = [
    "CONFIGURATIONS",
    "DESIGN_NAMES",
    "SIZE_STATUS",
    "SPIN_METRICS",
    "SPIN_STATUS",
    "net_torque",
    "required_torque",
    "simulate_turbine",
    "size_height",
    "size_turbine",
    "spin_up",
    "terminal_omega",
    "turbine_curve",
    "turbine_for_landing",
    "turbine_history",
    "turbine_output",
    "wheel_aero",
]
