"""Two-mass vertical gear dynamics (docs/model.md §4).

y is the body displacement downward since contact, delta the axle displacement downward (= tyre
deflection; the tyre just touches at t = 0), s = y - delta the strut compression.

    m   y''     = m g (1 - lift) - k s - c s'
    m_w delta'' = m_w g + k s + c s' - F_R
    F_R = max(k_t delta + c_t delta', 0) while delta > 0, else 0

A bogie (``gear.bogie_model = on``, docs/model.md §20) hangs its axles on a beam that pitches
about a pivot at the strut's foot: ``axle`` is then the pivot's displacement z_p, ``pitch`` the
beam's angle theta (front up), and each axle's tyre deflection follows from both
(:func:`deflections`).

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
import numpy as np

from touchdown.core.params import GRAVITY, Params
from touchdown.physics._component import component


@jax.tree_util.register_dataclass
@dataclass(frozen=True)
class GearState:
    """Vertical state: body and axle (a bogie's: its pivot's) displacement [m] and velocity
    [m/s], both downward; a bogie beam's pitch [rad] (front up) and pitch rate [rad/s], None
    for one axle."""

    body: Any
    body_velocity: Any
    axle: Any
    axle_velocity: Any
    pitch: Any = None
    pitch_rate: Any = None


def initial_gear_state(params: Params, axles: int = 1) -> GearState:
    """Both masses move down at the sink rate; the (lowest) tyre just touches the runway; a
    bogie's beam is at its touchdown pitch, not turning."""
    zero = 0.0 * params.landing.sink_rate
    sink = params.landing.sink_rate
    if axles == 1:
        return GearState(body=zero, body_velocity=sink, axle=zero, axle_velocity=sink)
    pitch = jnp.radians(params.gear.bogie_pitch)
    return GearState(zero, sink, zero, sink, pitch, zero)


def axle_positions(params: Params, axles: int):
    """Each axle's distance x_i [m] forward of the beam's pivot, the front axle first."""
    g = params.gear
    index = jnp.arange(axles, dtype=jnp.result_type(g.bogie_axle_spacing))
    return ((axles - 1) / 2 - index) * g.bogie_axle_spacing - g.bogie_pivot_offset


def deflections(state: GearState, params: Params, axles: int):
    """Tyre deflection delta_i [m] and its rate [m/s] of every axle of a bogie, shape
    ``(axles,)``: delta_i = z_p - x_i sin(theta) + min_j (x_j sin(theta_0)), so the lowest axle
    touches at t = 0."""
    x = axle_positions(params, axles)
    ground = jnp.min(x * jnp.sin(jnp.radians(params.gear.bogie_pitch)))
    delta = state.axle - x * jnp.sin(state.pitch) + ground
    rate = state.axle_velocity - x * jnp.cos(state.pitch) * state.pitch_rate
    return delta, rate


def own_axle(params: Params, axles: int):
    """Index of the row's axle (``gear.axle``, 1 = front) among :func:`deflections`."""
    if axles == 1:
        return 0
    return jnp.clip(params.gear.axle.astype(jnp.int32) - 1, 0, axles - 1)


def wheel_deflection(state: GearState, params: Params, axles: int = 1):
    """(deflection [m], rate [m/s]) of the row's own tyre."""
    if axles == 1:
        return state.axle, state.axle_velocity
    delta, rate = deflections(state, params, axles)
    index = own_axle(params, axles)
    return delta[index], rate[index]


def spring_load(delta, rate, params: Params):
    """Vertical runway force F_R [N] of a tyre at deflection ``delta`` [m] and rate [m/s]:
    spring-damper, never pulling, 0 off the ground."""
    raw = params.tyre.vertical_stiffness * delta + params.tyre.vertical_damping * rate
    return jnp.where(delta > 0, jnp.maximum(raw, 0.0), 0.0)


def tyre_load(state: GearState, params: Params, axles: int = 1):
    """Vertical runway force F_R [N] on the row's own tyre (:func:`spring_load`)."""
    return spring_load(*wheel_deflection(state, params, axles), params)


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


@component("gear.strut_model", "linear")
class LinearStrut:
    """k s + c s'."""

    def force(self, state: GearState, params: Params):
        """Force of the oleo [N], pushing body up and axle down (see the module docstring)."""
        g = params.gear
        compression = state.body - state.axle
        rate = state.body_velocity - state.axle_velocity
        return g.strut_stiffness * compression + g.strut_damping * rate

    def linearised(self, params: Params):
        """(stiffness [N/m], damping [N s/m]) for the step checks: its own."""
        g = params.gear
        return np.asarray(g.strut_stiffness, float), np.asarray(g.strut_damping, float)


@component("gear.strut_model", "polytropic")
class PolytropicStrut:
    """A p0 (V0 / (V0 - A s))^n + c_q s' |s'| while s > 0, a stiff top-out stop below."""

    def force(self, state: GearState, params: Params):
        g = params.gear
        compression = state.body - state.axle
        rate = state.body_velocity - state.axle_velocity
        orifice = g.strut_orifice_damping * rate * jnp.abs(rate)
        extended = compression > 0
        spring = jnp.where(
            extended,
            gas_spring_force(jnp.where(extended, compression, 0.0), params),
            g.strut_stop_stiffness * compression,
        )
        return spring + orifice

    def linearised(self, params: Params):
        """The top-out stop plus the gas spring at full extension, and the orifice as the
        damping 2 c_q |s'| at a strut speed of the sink rate (at least 1 m/s)."""
        g = params.gear
        gas = g.strut_polytropic_index * g.strut_preload_pressure * g.strut_area**2 / (
            g.strut_gas_volume
        )
        orifice = 2.0 * g.strut_orifice_damping * np.maximum(params.landing.sink_rate, 1.0)
        return np.asarray(g.strut_stop_stiffness + gas, float), np.asarray(orifice, float)


LINEAR_STRUT = LinearStrut()


def beam_inertia(params: Params, axles: int):
    """(mass mu [kg], centre of mass x_c [m] forward of the pivot, pitch inertia I_p [kg m^2]
    about the pivot) of each wheel's share of a bogie beam with its axles: the wheel's unsprung
    mass at its axle, the beam's share at the beam's middle."""
    g = params.gear
    x = axle_positions(params, axles)
    mass = g.wheel_mass + g.bogie_beam_mass
    centre = (g.wheel_mass * jnp.mean(x) - g.bogie_beam_mass * g.bogie_pivot_offset) / mass
    inertia = (
        g.bogie_beam_inertia
        + g.bogie_beam_mass * g.bogie_pivot_offset**2
        + g.wheel_mass * jnp.mean(x * x)
    )
    return mass, centre, inertia


def bogie_accelerations(state: GearState, params: Params, strut, axles: int, drags=None):
    """(body, pivot [m/s^2], pitch [rad/s^2] accelerations, tyre loads ``(axles,)`` [N]) of a
    bogie, per wheel of an axle (docs/model.md §20). Lagrange's equations of the beam with its
    pivot sliding vertically, for z_p (down) and theta (front up):

        mu z_p'' - mu x_c (cos(theta) theta'' - sin(theta) theta'^2) = mu g + S - mean(F_i)
        I_p theta'' - mu x_c cos(theta) z_p'' = -mu g x_c cos(theta)
                                                + mean(F_i x_i) cos(theta)
                                                + mean(D_i x_i) sin(theta) + M_t

    with M_t = -k (theta - theta_0) - c theta' the pitch trimmer's moment and D_i ``drags``
    ``(axles,)`` [N], the fore-aft loads the axles put on the beam (aft positive; None: none,
    the beam feels vertical forces only, docs/model.md §21)."""
    g = params.gear
    delta, rate = deflections(state, params, axles)
    loads = spring_load(delta, rate, params)
    push = strut.force(state, params)
    body_weight = params.landing.mass * (1.0 - g.lift_fraction) * GRAVITY
    body_accel = (body_weight - push) / params.landing.mass
    mass, centre, inertia = beam_inertia(params, axles)
    cos, sin = jnp.cos(state.pitch), jnp.sin(state.pitch)
    trimmer = -g.pitch_stiffness * (state.pitch - jnp.radians(g.bogie_pitch)) - (
        g.pitch_damping * state.pitch_rate
    )
    x = axle_positions(params, axles)
    heave = mass * GRAVITY + push - jnp.mean(loads) - mass * centre * sin * state.pitch_rate**2
    turn = (jnp.mean(loads * x) - mass * GRAVITY * centre) * cos + trimmer
    if drags is not None:  # an aft load at an axle below the pivot pitches the beam nose-down
        turn = turn + jnp.mean(drags * x) * sin
    coupling = mass * centre * cos
    det = mass * inertia - coupling * coupling
    pivot_accel = (inertia * heave + coupling * turn) / det
    pitch_accel = (coupling * heave + mass * turn) / det
    return body_accel, pivot_accel, pitch_accel, loads


def bogie_step(state: GearState, params: Params, dt, strut, axles: int, drags=None):
    """One symplectic Euler step of a bogie (:func:`bogie_accelerations`): (new state, every
    axle's tyre load ``(axles,)`` [N] used in it)."""
    accelerations = bogie_accelerations(state, params, strut, axles, drags)
    body_accel, pivot_accel, pitch_accel, loads = accelerations
    body_velocity = state.body_velocity + dt * body_accel
    pivot_velocity = state.axle_velocity + dt * pivot_accel
    pitch_rate = state.pitch_rate + dt * pitch_accel
    new = GearState(
        body=state.body + dt * body_velocity,
        body_velocity=body_velocity,
        axle=state.axle + dt * pivot_velocity,
        axle_velocity=pivot_velocity,
        pitch=state.pitch + dt * pitch_rate,
        pitch_rate=pitch_rate,
    )
    return new, loads


def gear_step(
    state: GearState,
    params: Params,
    dt,
    *,
    axle_clamped: bool = False,
    strut=LINEAR_STRUT,
    axles: int = 1,
    drags=None,
):
    """One semi-implicit (symplectic) Euler step of length ``dt`` [s].

    Velocities are updated with the forces at the current positions, then positions with the new
    velocities. ``axle_clamped`` holds delta = 0 (the test of the body on the strut alone).
    ``strut``: the oleo (:class:`LinearStrut`, :class:`PolytropicStrut`). ``axles`` > 1: a
    bogie (:func:`bogie_accelerations`, its axles' fore-aft loads ``drags``).

    Returns:
        (new state, the row's own tyre load F_R [N] used in this step).
    """
    if axles > 1:
        new, loads = bogie_step(state, params, dt, strut, axles, drags)
        return new, loads[own_axle(params, axles)]
    load = tyre_load(state, params)
    push = strut.force(state, params)
    body_weight = params.landing.mass * (1.0 - params.gear.lift_fraction) * GRAVITY
    body_accel = (body_weight - push) / params.landing.mass
    axle_accel = GRAVITY + (push - load) / params.gear.wheel_mass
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
