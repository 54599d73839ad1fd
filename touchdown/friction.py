"""Slip friction and the semi-implicit wheel-spin update (docs/model.md §6-7).

Slip speed v_s = v - r_e omega (> 0: tread slower than the ground). The longitudinal force is
F_x = F_R * f(v_s) with f(v_s) = mu(lambda) * tanh(v_s / v_eps) and lambda = |v_s| / v.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp

from touchdown.params import Config, Params


def friction_coefficient(slip_speed, params: Params, config: Config):
    """Friction coefficient mu [-] at slip speed ``slip_speed`` [m/s].

    ``constant``: ``mu`` of the row. ``burckhardt``:
    mu(lambda, v) = [C1 (1 - exp(-C2 lambda)) - C3 lambda] exp(-C4 lambda v), with lambda held
    at 1 beyond it.
    """
    if config.friction_model == "constant":
        return params.landing.mu + 0.0 * slip_speed
    speed = params.landing.speed
    slip = jnp.abs(slip_speed) / speed
    # The curve is fitted on 0 <= lambda <= 1 (1: a locked wheel). Past it, a tread faster than
    # twice the ground (a drive torque), its linear term turns mu negative, a friction that
    # drives the slip and runs the wheel away: keep the full-slide value there.
    slip = jnp.where(slip > 1.0, 1.0, slip)
    f = params.friction
    return (f.c1 * (1.0 - jnp.exp(-f.c2 * slip)) - f.c3 * slip) * jnp.exp(-f.c4 * slip * speed)


def force_per_load(slip_speed, params: Params, config: Config):
    """f(v_s) = F_x / F_R = mu * tanh(v_s / v_eps) [-], odd in v_s."""
    regularised_sign = jnp.tanh(slip_speed / params.friction.slip_speed_scale)
    return friction_coefficient(slip_speed, params, config) * regularised_sign


def temperature_factor(surface_temperature, params: Params, config: Config):
    """Friction factor of a hot tread, multiplying mu (docs/model.md §7).

    ``off``: None (no factor: the callers leave mu alone, nothing is computed in the scan).
    ``exponential``: floor + (1 - floor) exp(-max(T_s - T_ref, 0) / T_scale) with T_s [degC] the
    surface temperature under the patch: 1 up to ``friction.temp_ref``, then falling
    towards ``friction.temp_floor`` over ``friction.temp_scale`` kelvin (rubber softening, then
    reversion and decomposition of the surface layer). The form and defaults are an assumption.
    """
    if config.friction_temperature == "off":
        return None
    f = params.friction
    excess = jnp.maximum(surface_temperature - f.temp_ref, 0.0)
    return f.temp_floor + (1.0 - f.temp_floor) * jnp.exp(-excess / f.temp_scale)


def scaled(force_ratio, factor):
    """``force_ratio`` times ``factor``, or unchanged for no factor (None)."""
    return force_ratio if factor is None else factor * force_ratio


def spin_step(
    omega,
    load,
    rolling_radius,
    params: Params,
    config: Config,
    dt,
    drive_torque,
    *,
    inertia=None,
    mu_factor=None,
):
    """Advance wheel speed omega [rad/s] by ``dt`` under friction and a drive torque [N m].

    I omega' = F_x r_e + drive_torque (I: ``inertia``, default ``tyre.inertia``; F_x scaled by
    ``mu_factor`` unless None, see :func:`temperature_factor`), with f linearised around the
    current slip speed (f(v_s + dv) ~ f + f' dv, dv = -r_e d_omega): the backward-Euler-like
    step stays stable as v_eps -> 0 while the step itself remains explicit. f' is clipped at 0
    so a falling friction curve never weakens the implicit damping.

    Returns:
        (new omega [rad/s], the friction force F_x [N] actually applied in the step).
    """
    slip_speed = params.landing.speed - rolling_radius * omega
    f, df = jax.jvp(
        lambda vs: scaled(force_per_load(vs, params, config), mu_factor),
        (slip_speed,),
        (1.0 + 0.0 * slip_speed,),
    )
    df = jnp.maximum(df, 0.0)
    inertia = params.tyre.inertia if inertia is None else inertia
    delta_omega = (
        dt
        * (load * f * rolling_radius + drive_torque)
        / (inertia + dt * load * rolling_radius**2 * df)
    )
    applied_force = load * (f - df * rolling_radius * delta_omega)
    return omega + delta_omega, applied_force
