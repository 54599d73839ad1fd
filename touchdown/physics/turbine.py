"""The approach phase's physics: spinning the wheel in the air before touchdown (docs/model.md §13,
docs/approach.md).

Pure JAX functions of one design (a :class:`~touchdown.core.params.Params` whose ``approach`` and
``turbine`` groups say the air speed, the time budget and the Savonius rotor on the rim), vmapped
over rows by :mod:`touchdown.studies.approach`:

- :func:`wheel_aero`: the forces on the isolated wheel at air speed U and wheel speed omega, and
  the torque that resists its rotation;
- :func:`turbine_output`: tip-speed ratio, torque and power coefficients, torque and power of the
  rotor;
- :func:`spin_up`: I domega/dt = T_turbine(omega, U) - T_resist(omega, U) over the time budget,
  integrated by diffrax (Tsit5, adaptive steps under error control) with the works and time
  means riding along, and the time to reach a target speed;
- :func:`size_height`: the smallest rotor height that reaches a target wheel speed within the
  budget (coarse scan + safeguarded Newton on d omega_final / d height from one ``jvp``).
"""

from __future__ import annotations

import dataclasses
from typing import Any

import diffrax
import jax
import jax.numpy as jnp

from touchdown.core.params import GRAVITY, Params
from touchdown.core.status import Status
from touchdown.physics._roots import search

#: air speed at which the side-drag coefficient approach.side_drag_coefficient was found [m/s]
SIDE_DRAG_REF_SPEED = 80.7
#: wheel speed over which the bearing resistance takes its sign [rad/s]: a rotor too weak to beat
#: the bearing leaves the wheel (nearly) at rest instead of turning it backwards
BEARING_SIGN_SCALE = 0.1

#: reduced-order torque-coefficient curve C_t = C_t0 (1 - TSR / TSR_run) of the rotor at the
#: best overlap, no shield: (blades, stages) -> (C_t0, TSR_run). Sources in docs/approach.md.
CONFIGURATIONS = {
    (2, 1): (0.45, 1.7),  # docs/model.md §13: C_p,max = 0.19 at TSR 0.85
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


# --- the spin-up ODE ------------------------------------------------------------------------------

#: adaptive steps a spin-up may take; a row that needs more ends ``not_converged`` (an approach
#: that holds the wheel at its terminal speed for tens of minutes: docs/approach.md, Integration)
MAX_STEPS = 16_384


def default_rtol(dtype) -> float:
    """The spin-up's relative (and absolute, in SI units) tolerance for ``dtype``: 1e-8 in
    float64, ten float32 epsilons (1.2e-6) in float32."""
    return max(1e-8, 10.0 * float(jnp.finfo(dtype).eps))


def _spin_rate(params: Params):
    """domega/dt [rad/s^2] of the wheel in the approach air stream, as a function of omega."""
    return lambda omega: net_torque(params, params.approach.air_speed, omega) / params.tyre.inertia


def _solve(field, t0, t1, y0, rtol, saveat, adjoint=None):
    """One diffrax solve with this module's solver and controller; never raises (the caller reads
    ``sol.result``)."""
    return diffrax.diffeqsolve(
        diffrax.ODETerm(field), diffrax.Tsit5(), t0, t1, None, y0,
        stepsize_controller=diffrax.PIDController(rtol=rtol, atol=rtol),
        saveat=saveat, max_steps=MAX_STEPS, throw=False,
        adjoint=diffrax.RecursiveCheckpointAdjoint() if adjoint is None else adjoint,
    )  # fmt: skip


def _converged(sol):
    return sol.result == diffrax.RESULTS.successful


def final_speed(params: Params, rtol: float):
    """The wheel speed at the end of ``approach.time`` [rad/s]: the spin-up without its metrics,
    what the sizing iterates on; differentiable in forward mode (``jax.jvp``)."""
    a = params.approach
    rate = _spin_rate(params)
    sol = _solve(lambda t, omega, args: rate(omega), jnp.zeros_like(a.time), a.time, a.omega0,
                 rtol, diffrax.SaveAt(t1=True), adjoint=diffrax.ForwardMode())  # fmt: skip
    return sol.ys[-1], _converged(sol)


def time_to_speed(params: Params, omega_target, omega_final, rtol: float):
    """When the wheel first reaches ``omega_target`` [s]: 0 if it starts there, NaN if it does
    not get there within the budget (``omega_final`` below it).

    The net torque falls with omega, so omega moves monotonically towards its terminal speed and
    the time is the quadrature t = integral of I / T_net(omega) d omega from omega0 to the target
    (finite: the target lies below omega_final, short of the terminal speed), clipped to the
    budget. Returns (time, whether the quadrature converged).
    """
    a = params.approach
    rate = _spin_rate(params)
    starts_there = a.omega0 >= omega_target
    reached = ~starts_there & (omega_final >= omega_target)
    # a zero-length quadrature where there is nothing to integrate
    upper = jnp.where(reached, omega_target, a.omega0)
    sol = _solve(lambda omega, t, args: 1.0 / rate(omega), a.omega0, upper,
                 jnp.zeros_like(a.time), rtol, diffrax.SaveAt(t1=True))  # fmt: skip
    time = jnp.minimum(sol.ys[-1], a.time)
    time = jnp.where(starts_there, 0.0, jnp.where(reached, time, jnp.nan))
    return time, _converged(sol) | ~reached


def spin_up(params: Params, omega_target, rtol: float, samples: int | None = None):
    """Integrate I domega/dt = net torque over ``approach.time`` for one design.

    The state is omega and the four time integrals behind the means and works (rotor torque,
    C_p, rotor power, resisting power), so that the step control covers them too.

    Returns (metrics, history): scalar metrics (see :data:`SPIN_METRICS`, ``spin_steps`` the
    accepted steps, ``status`` ok / not_converged / nan) and, with ``samples``, ``omega_rad_s``
    and ``torque_n_m`` (rotor) at ``samples`` evenly spaced times over the budget (else None).
    """
    a = params.approach
    u = a.air_speed
    rate = _spin_rate(params)

    def field(t, y, args):
        omega = y[0]
        rotor = turbine_output(params, u, omega)
        resisting = wheel_aero(params, u, omega)["resisting_torque_n_m"]
        return jnp.stack(
            [rate(omega), rotor["torque_n_m"], rotor["cp"], rotor["power_w"], resisting * omega]
        )

    zero = jnp.zeros_like(a.time)
    y0 = jnp.stack([a.omega0, zero, zero, zero, zero])
    times = None if samples is None else jnp.linspace(zero, a.time, samples)
    saveat = diffrax.SaveAt(t1=True) if times is None else diffrax.SaveAt(ts=times)
    sol = _solve(field, zero, a.time, y0, rtol, saveat)
    omega, torque_int, cp_int, power_int, resist_work = sol.ys[-1]
    reach_time, reach_converged = time_to_speed(params, omega_target, omega, rtol)
    finite = jnp.isfinite(omega) & jnp.isfinite(power_int) & jnp.isfinite(resist_work)
    status = jnp.where(
        finite,
        jnp.where(_converged(sol) & reach_converged, int(Status.OK), int(Status.NOT_CONVERGED)),
        int(Status.NAN),
    )
    end = turbine_output(params, u, omega)
    metrics = {
        "omega_final_rad_s": omega,
        "prespin_final": omega * params.tyre.radius / params.landing.speed,
        "tsr_final": end["tsr"],
        "terminal_omega_rad_s": terminal_omega(params),
        "time_to_target_s": reach_time,
        "torque_mean_n_m": torque_int / a.time,
        "cp_mean": cp_int / a.time,
        "power_mean_w": power_int / a.time,
        "turbine_work_j": power_int,
        "resisting_work_j": resist_work,
        "required_torque_n_m": required_torque(params, omega_target)["peak_n_m"],
        "spin_steps": sol.stats["num_accepted_steps"].astype(jnp.int32),
        "status": status.astype(jnp.int32),
    }
    if times is None:
        return metrics, None
    history = {
        "omega_rad_s": sol.ys[:, 0],
        "torque_n_m": turbine_output(params, u, sol.ys[:, 0])["torque_n_m"],
    }
    return metrics, history


#: metric columns of :func:`spin_up` (besides ``spin_steps`` and ``status``)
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


def scan_heights(params: Params, grid, rtol):
    """The final wheel speed of every row at every height of ``grid`` [m], shape (rows, n_scan),
    and whether each spin-up converged: the coarse scan that brackets the sizing."""

    def at_heights(p):
        return jax.vmap(lambda h: final_speed(with_height(p, h), rtol))(grid)

    return jax.vmap(at_heights)(params)


def size_height(params: Params, omega_target, max_height, tolerance, rtol, n_scan, max_iter):
    """The smallest rotor height in [0, max_height] whose wheel reaches ``omega_target`` within
    the budget, for a batch (every leaf ``(rows,)``).

    The final wheel speed rises with the height (the rotor's torque is proportional to it, the
    resistance does not depend on it), so a scan of ``n_scan`` heights (:func:`scan_heights`)
    brackets the answer and the safeguarded Newton iteration of :mod:`touchdown.physics._roots`
    closes it
    to ``tolerance`` [m] with d omega_final / d height from a ``jvp``. Returns (height,
    omega_final at it, iterations, status, whether every spin-up behind the answer converged):
    the safe end of the bracket, so omega_final >= omega_target.
    """
    grid = jnp.linspace(0.0, 1.0, n_scan, dtype=omega_target.dtype) * max_height
    scanned, scanned_converged = scan_heights(params, grid, rtol)

    def final(height):
        return jax.vmap(lambda p, h: final_speed(with_height(p, h), rtol))(params, height)

    def shortfall_slope_converged(height):
        (value, converged), (slope, _) = jax.jvp(final, (height,), (jnp.ones_like(height),))
        return omega_target - value, -slope, converged.astype(jnp.int32)

    height, shortfall, iterations, status, converged = search(
        shortfall_slope_converged, grid, omega_target[:, None] - scanned, tolerance, max_iter,
        scanned_aux=scanned_converged.astype(jnp.int32),
    )  # fmt: skip
    return height, omega_target - shortfall, iterations, status, converged.astype(bool)
