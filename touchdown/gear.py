"""Two-mass vertical gear dynamics (docs/model.md §4).

y is the body displacement downward since contact, delta the axle displacement downward (= tyre
deflection; the tyre just touches at t = 0), s = y - delta the strut compression.

    m   y''     = m g (1 - lift) - k s - c s'
    m_w delta'' = m_w g + k s + c s' - F_R
    F_R = max(k_t delta + c_t delta', 0) while delta > 0, else 0

The strut force is linear (k s + c s') or, with ``gear.strut_model = polytropic``, a polytropic
gas spring with preload and orifice damping, A p0 (V0 / (V0 - A s))^n + c_q s' |s'|, acting only
while s > 0: at full extension a stiff top-out stop (k_stop s for s < 0) holds the strut, so the
preload never pushes the wheel down at t = 0.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import jax
import jax.numpy as jnp

from touchdown.params import GRAVITY, Params


@jax.tree_util.register_dataclass
@dataclass(frozen=True)
class GearState:
    """Vertical state: body and axle displacement [m] and velocity [m/s], both downward."""

    body: Any
    body_velocity: Any
    axle: Any
    axle_velocity: Any


def initial_gear_state(params: Params) -> GearState:
    """Both masses move down at the sink rate; the tyre just touches the runway."""
    zero = 0.0 * params.landing.sink_rate
    sink = params.landing.sink_rate
    return GearState(body=zero, body_velocity=sink, axle=zero, axle_velocity=sink)


def tyre_load(state: GearState, params: Params):
    """Vertical runway force F_R [N] on the tyre: spring-damper, never pulling, 0 off the ground."""
    raw = params.tyre.vertical_stiffness * state.axle + params.tyre.vertical_damping * (
        state.axle_velocity
    )
    return jnp.where(state.axle > 0, jnp.maximum(raw, 0.0), 0.0)


def gas_spring_force(compression, params: Params):
    """Polytropic gas force A p0 (V0 / (V0 - A s))^n [N] at compression s > 0 [m]; the gas
    volume is kept above 1e-3 V0 (the strut bottoms out long before)."""
    g = params.gear
    volume = jnp.maximum(g.strut_gas_volume - g.strut_area * compression, 1e-3 * g.strut_gas_volume)
    return (
        g.strut_area
        * g.strut_preload_pressure
        * (g.strut_gas_volume / volume) ** (g.strut_polytropic_index)
    )


def strut_force(state: GearState, params: Params, strut_model: str = "linear"):
    """Force of the oleo [N], pushing body up and axle down (see the module docstring)."""
    g = params.gear
    compression = state.body - state.axle
    rate = state.body_velocity - state.axle_velocity
    if strut_model == "linear":
        return g.strut_stiffness * compression + g.strut_damping * rate
    orifice = g.strut_orifice_damping * rate * jnp.abs(rate)
    extended = compression > 0
    spring = jnp.where(
        extended,
        gas_spring_force(jnp.where(extended, compression, 0.0), params),
        g.strut_stop_stiffness * compression,
    )
    return spring + orifice


def gear_step(
    state: GearState,
    params: Params,
    dt,
    *,
    axle_clamped: bool = False,
    strut_model: str = "linear",
):
    """One semi-implicit (symplectic) Euler step of length ``dt`` [s].

    Velocities are updated with the forces at the current positions, then positions with the new
    velocities. ``axle_clamped`` holds delta = 0 (the test of the body on the strut alone).

    Returns:
        (new state, tyre load F_R [N] used in this step).
    """
    load = tyre_load(state, params)
    strut = strut_force(state, params, strut_model)
    body_weight = params.landing.mass * (1.0 - params.gear.lift_fraction) * GRAVITY
    body_accel = (body_weight - strut) / params.landing.mass
    axle_accel = GRAVITY + (strut - load) / params.gear.wheel_mass
    if axle_clamped:
        axle_accel = 0.0 * axle_accel
    body_velocity = state.body_velocity + dt * body_accel
    axle_velocity = state.axle_velocity + dt * axle_accel
    if axle_clamped:
        axle_velocity = 0.0 * axle_velocity
    new = GearState(
        body=state.body + dt * body_velocity,
        body_velocity=body_velocity,
        axle=state.axle + dt * axle_velocity,
        axle_velocity=axle_velocity,
    )
    return new, load
