"""One touchdown as a fixed-length scan: gear, spin, heat, wear, and the metrics of
docs/model.md §10.

Data flow: ``Params`` -> initial ``State`` -> ``thermal_every`` mechanical steps (inner scan)
-> one tread-stencil step (outer scan, checkpointed in blocks) -> metrics. Everything here is for a
single scenario; batching is one ``vmap`` in :mod:`touchdown.execution.batch`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import jax
import jax.numpy as jnp
from jax import lax

from touchdown.core.errors import InputError
from touchdown.core.params import Config, Params
from touchdown.core.status import Status
from touchdown.physics import thermal, wear
from touchdown.physics._smooth import safe_divide
from touchdown.physics.friction import (
    crab,
    crabbed_forces,
    force_per_load,
    hydroplaning_lift,
    scaled,
    spin_step,
    temperature_factor,
    water_factor,
)
from touchdown.physics.gear import (
    GearState,
    gear_step,
    initial_gear_state,
    tyre_load,
    wheel_deflection,
)
from touchdown.physics.tyre import contact_patch, rolling_radius, with_static_footprint

#: slip-ratio thresholds of the skid metrics (docs/model.md §10)
FULL_SKID_SLIP = 0.95
SETTLED_SLIP = 0.02

#: metrics of docs/model.md §10 (numeric part), in output order
METRICS = (
    "peak_temp_c",
    "peak_surface_temp_c",
    "time_of_peak_temp_s",
    "full_skid_time_s",
    "full_skid_distance_m",
    "skid_time_s",
    "skid_distance_m",
    "slip_distance_m",
    "max_omega_rad_s",
    "min_omega_rad_s",
    "max_slip",
    "peak_load_n",
    "time_of_peak_load_s",
    "friction_energy_j",
    "tread_energy_j",
    "wear_g",
    "peak_wear_rate_g_s",
)
#: smooth variants for gradients and diagnostics beside the exact metrics
EXTRA_METRICS = (
    "smooth_peak_temp_c",
    "smooth_skid_time_s",
    "final_omega_rad_s",
    "final_slip",
    "tread_heat_stored_j",
    "convection_loss_j",
    # the tread ring's own speed and slip (`ring` wheel; the rim's are in METRICS)
    "max_omega_ring_rad_s",
    "min_omega_ring_rad_s",
    "max_slip_ring",
    # time the water's lift carried the whole load (docs/model.md §18; 0 without water)
    "hydroplaning_time_s",
    # a crabbed touchdown's largest side force and the lateral part of the friction energy
    # (docs/model.md §19; 0 on a straight one)
    "peak_side_force_n",
    "lateral_friction_energy_j",
    # when a bogie axle's tyre first touched, after the gear's first contact (docs/model.md §20;
    # 0 for one axle)
    "contact_time_s",
)

#: the running summaries of the scan behind each metric. The carry's other entries (gear, spin,
#: tread field, the current thermal step's heat input, ...) are the state and always carry
#: derivatives; a summary no requested metric needs is held constant (see simulate_scenario)
SUMMARIES_OF = {
    "peak_temp_c": ("peak_temp",),
    "peak_surface_temp_c": ("peak_surface_temp",),
    "time_of_peak_temp_s": ("time_of_peak_temp",),
    "full_skid_time_s": ("full_skid_time", "slip", "contact_time"),
    "full_skid_distance_m": ("full_skid_time", "slip", "contact_time"),
    "skid_time_s": ("skid_time", "slip", "contact_time"),
    "skid_distance_m": ("skid_time", "slip", "contact_time"),
    "slip_distance_m": ("slip_distance",),
    "max_omega_rad_s": ("max_omega",),
    "min_omega_rad_s": ("min_omega",),
    "max_slip": ("max_slip",),
    "peak_load_n": ("peak_load",),
    "time_of_peak_load_s": ("time_of_peak_load",),
    "friction_energy_j": ("friction_energy",),
    "tread_energy_j": ("tread_energy",),
    "wear_g": ("wear", "slip_work", "hot_temp"),
    "peak_wear_rate_g_s": ("peak_wear_rate", "slip_work", "hot_temp"),
    "smooth_peak_temp_c": ("smooth_peak_max", "smooth_peak_sum"),
    "smooth_skid_time_s": ("smooth_skid_time",),
    "final_omega_rad_s": (),
    "final_slip": ("slip",),
    "tread_heat_stored_j": (),
    "convection_loss_j": ("convection_loss",),
    "max_omega_ring_rad_s": ("max_omega_ring", "max_omega"),
    "min_omega_ring_rad_s": ("min_omega_ring", "min_omega"),
    "max_slip_ring": ("max_slip_ring", "max_slip"),
    "hydroplaning_time_s": ("hydroplaning_time",),
    "peak_side_force_n": ("peak_side_force",),
    "lateral_friction_energy_j": ("lateral_energy",),
    "contact_time_s": ("contact_time",),
}
#: summaries kept for the time histories only
_HISTORY_SUMMARIES = ("flux", "friction_force", "side_force")


def held_summaries(differentiate) -> frozenset:
    """The summaries to hold constant when only the metrics ``differentiate`` (names from
    :data:`METRICS` and :data:`EXTRA_METRICS`) need derivatives; None: none held."""
    if differentiate is None:
        return frozenset()
    unknown = [name for name in differentiate if name not in SUMMARIES_OF]
    if unknown or isinstance(differentiate, str):
        raise InputError(
            f"differentiate = {differentiate!r} is not allowed: must be None or a sequence of "
            f"metric names from {', '.join(SUMMARIES_OF)}"
        )
    every = {key for keys in SUMMARIES_OF.values() for key in keys} | set(_HISTORY_SUMMARIES)
    needed = {key for name in differentiate for key in SUMMARIES_OF[name]}
    return frozenset(every - needed)


def _hold(summaries: dict, held: frozenset) -> dict:
    # a held summary's tangent is a symbolic zero: the scan does not carry it, and XLA drops the
    # operations that computed it
    return {k: lax.stop_gradient(v) if k in held else v for k, v in summaries.items()}


@jax.tree_util.register_dataclass
@dataclass(frozen=True)
class State:
    """Carry of the scan: mechanics, tread field and running summaries (dicts of scalars)."""

    gear: GearState
    rotation: Any  # tread (ring) angle phi [rad]; the tread grid turns with it
    omega: Any  # tread (ring) speed [rad/s]: friction and heat act here
    rim_omega: Any  # rim speed [rad/s] (= omega for the rigid wheel)
    twist: Any  # sidewall twist phi_ring - phi_rim [rad] (0 for the rigid wheel)
    temperature: Any  # tread field [degC], depth-major (n_z, n_theta)
    mech: dict  # running mechanical summaries
    heat: dict  # running thermal and wear summaries


def slip_ratio(omega, axle, params: Params, config: Config, along=None):
    """lambda = |u - r_e omega| / u, u the ground speed along the wheel plane (``along``; None:
    the ground speed v, a straight wheel's)."""
    speed = params.landing.speed if along is None else along
    return jnp.abs(speed - rolling_radius(axle, params, config) * omega) / speed


def _crossing_time(t_prev, dt, before, after, level):
    """Time where a linear interpolation from ``before`` to ``after`` passes ``level``."""
    return t_prev + dt * safe_divide(before - level, before - after)


def _initial_state(params: Params, config: Config, cells) -> State:
    landing = params.landing
    zero = 0.0 * landing.speed
    if config.rig_mode == "on":  # standing on its static deflection, turning at the held slip
        deflection = params.rig.load / params.tyre.vertical_stiffness
        gear0 = GearState(deflection, zero, deflection, zero)
        radius = rolling_radius(deflection, params, config)
        omega0 = rim0 = (1.0 - params.rig.slip) * landing.speed / radius
    else:
        gear0 = initial_gear_state(params, config.axles)
        rim0 = landing.prespin * landing.speed / params.tyre.radius
        rim_only = config.wheel_model == "ring" and config.prespin_mode == "rim_only"
        omega0 = 0.0 * rim0 if rim_only else rim0
    along0 = _crab(zero, params, config)[0]
    deflection0 = wheel_deflection(gear0, params, config.axles)[0]
    slip0 = slip_ratio(omega0, deflection0, params, config, along0)
    rim_slip0 = slip_ratio(rim0, deflection0, params, config, along0)
    load0 = params.rig.load if config.rig_mode == "on" else tyre_load(gear0, params, config.axles)
    temperature = jnp.full((cells.shape[0], config.n_theta), landing.t_tread0, dtype=zero.dtype)
    mech = {
        "step": jnp.zeros((), jnp.int32),
        "slip": slip0,
        "peak_load": load0,
        "time_of_peak_load": zero,
        "max_omega": rim0,
        "min_omega": rim0,
        "max_slip": rim_slip0,
        "full_skid_time": jnp.where(slip0 < FULL_SKID_SLIP, zero, jnp.nan),
        "skid_time": zero,
        "smooth_skid_time": zero,
        "slip_distance": zero,
        "friction_energy": zero,
        "bounced": jnp.zeros((), bool),
        # sums over the current thermal step, reset by the thermal update
        "heat_in": zero,
        "area_dt": zero,
        "length_dt": zero,
        "rotation_dt": zero,
        "slip_work": zero,
    }
    if config.water_model == "on":
        mech["hydroplaning_time"] = zero
    if crabbed(config):
        mech.update(peak_side_force=zero, lateral_energy=zero)
    if config.axles > 1:  # a bogie's axle: on the runway yet, and since when (docs/model.md §20)
        touched = deflection0 >= 0  # NaN: not landed (yet)
        mech.update(touched=touched, contact_time=jnp.where(touched, zero, jnp.nan))
    if config.wheel_model == "ring":  # the tread's own extremes (the rigid wheel's are the rim's)
        mech.update(max_omega_ring=omega0, min_omega_ring=omega0, max_slip_ring=slip0)
    heat = {
        "peak_temp": landing.t_tread0,
        "time_of_peak_temp": zero,
        "peak_surface_temp": landing.t_tread0,
        "smooth_peak_max": landing.t_tread0,  # running log-sum-exp: max and scaled sum
        "smooth_peak_sum": zero,
        "hot_temp": landing.t_tread0,
        "tread_energy": zero,
        "convection_loss": zero,
        "wear": zero,
        "peak_wear_rate": zero,
        "flux": zero,
        "friction_force": zero,
    }
    if config.friction_temperature != "off":
        heat["contact_temp"] = landing.t_tread0  # surface temperature under the patch [degC]
    if crabbed(config):
        heat["side_force"] = zero
    return State(gear0, zero, omega0, rim0, zero, temperature, mech, heat)


def _mechanical_step(state: State, params: Params, config: Config, held=frozenset()) -> State:
    """One dt of gear, spin and slip; accumulates the mechanical metrics and the heat input
    (the summaries in ``held`` without derivatives)."""
    dt = config.dt
    m = state.mech
    speed = params.landing.speed
    time = m["step"].astype(speed.dtype) * dt
    axles = config.axles
    deflection = wheel_deflection(state.gear, params, axles)[0]
    radius = rolling_radius(deflection, params, config)
    factor = temperature_factor(state.heat.get("contact_temp"), params, config)
    torque = params.landing.spin_torque
    along, across = _crab(time + 0.5 * dt, params, config)  # the step's mid-point
    lateral = None if along is None else (along, across)
    if config.rig_mode == "on":  # load, speed and slip held by the rig
        gear_new, load = state.gear, params.rig.load
        omega_new = rim_new = state.omega
        friction_force = load * scaled(
            force_per_load(speed - radius * state.omega, params, config), factor
        )
        twist_new = state.twist
    else:
        gear_new, load = gear_step(
            state.gear, params, dt, strut_model=config.strut_model, axles=axles
        )
        if config.wheel_model == "ring":
            tyre = params.tyre
            ring_inertia = (1.0 - tyre.rim_inertia_fraction) * tyre.inertia
            rim_inertia = tyre.rim_inertia_fraction * tyre.inertia
            # sidewall torque on the rim (minus on the ring), from the current state
            coupling = tyre.sidewall_stiffness * state.twist + tyre.sidewall_damping * (
                state.omega - state.rim_omega
            )
            omega_new, friction_force = spin_step(
                state.omega, load, radius, params, config, dt, -coupling,
                inertia=ring_inertia, mu_factor=factor, crabbed=lateral,
            )  # fmt: skip
            rim_new = state.rim_omega + dt * (coupling + torque) / rim_inertia
            # symplectic: the twist moves with the new speeds, so the free mode neither grows
            # nor decays
            twist_new = state.twist + dt * (omega_new - rim_new)
        else:
            omega_new, friction_force = spin_step(
                state.omega, load, radius, params, config, dt, torque, mu_factor=factor,
                crabbed=lateral,
            )  # fmt: skip
            rim_new, twist_new = omega_new, state.twist
    omega_mid = 0.5 * (state.omega + omega_new)
    slip_speed_mid = (speed if along is None else along) - radius * omega_mid
    # F_x times the mid-step slip speed makes the discrete friction work obey the energy theorem;
    # floored at 0 (P = |F_x| |v_s| >= 0) for a step whose slip changes sign, where a stiff
    # sidewall or a drive torque could otherwise make it negative, and the heat input with it
    power = jnp.maximum(friction_force * slip_speed_mid, 0.0)
    wheel_slip_mid = speed - radius * omega_mid  # v - r_e omega: what the water reads
    sliding = jnp.abs(slip_speed_mid)  # the wear law's sliding speed (docs/model.md §9)
    side_force = lateral_power = None
    if lateral is not None:  # the side force at the mid-step slip, its work all heat (brush)
        _, side, sliding = crabbed_forces(slip_speed_mid, along, across, params, config, factor)
        side_force = load * side
        lateral_power = jnp.maximum(side_force * across, 0.0)
        power = power + lateral_power
    # the wear law's load times sliding distance [N m]
    slip_work = dt * _wear_load(load, wheel_slip_mid, params, config) * sliding
    area, _, length = contact_patch(load, params)
    along_new = None if along is None else _crab(time + dt, params, config)[0]
    deflection_new = wheel_deflection(gear_new, params, axles)[0]
    slip_new = slip_ratio(omega_new, deflection_new, params, config, along_new)
    # one body (rigid wheel, rig): the rim's slip is the tread's
    rim_slip_new = (
        slip_new
        if rim_new is omega_new
        else slip_ratio(rim_new, deflection_new, params, config, along_new)
    )
    # a bogie's axle still in the air neither skids nor bounces (one axle: on the runway)
    touched = m.get("touched", True)
    full_skid_now = (m["slip"] >= FULL_SKID_SLIP) & (slip_new < FULL_SKID_SLIP)
    settles_now = (m["slip"] >= SETTLED_SLIP) & (slip_new < SETTLED_SLIP)
    sharp = config.slip_sharpness
    mech = {
        "step": m["step"] + 1,
        "slip": slip_new,
        "peak_load": jnp.maximum(m["peak_load"], load),
        "time_of_peak_load": jnp.where(load > m["peak_load"], time, m["time_of_peak_load"]),
        "max_omega": jnp.maximum(m["max_omega"], rim_new),
        "min_omega": jnp.minimum(m["min_omega"], rim_new),
        "max_slip": jnp.maximum(m["max_slip"], rim_slip_new),
        "full_skid_time": jnp.where(
            jnp.isnan(m["full_skid_time"]) & full_skid_now,
            _crossing_time(time, dt, m["slip"], slip_new, FULL_SKID_SLIP),
            m["full_skid_time"],
        ),
        "skid_time": jnp.where(
            settles_now,
            _crossing_time(time, dt, m["slip"], slip_new, SETTLED_SLIP),
            m["skid_time"],
        ),
        "smooth_skid_time": m["smooth_skid_time"]
        + jnp.where(touched, dt * jax.nn.sigmoid((slip_new - SETTLED_SLIP) / sharp), 0.0),
        "slip_distance": m["slip_distance"] + jnp.where(touched, dt * jnp.abs(slip_speed_mid), 0.0),
        "friction_energy": m["friction_energy"] + dt * power,
        "bounced": m["bounced"] | (touched & (deflection_new <= 0)),
        "heat_in": m["heat_in"] + dt * power,
        "area_dt": m["area_dt"] + dt * area,
        "length_dt": m["length_dt"] + dt * length,
        "rotation_dt": m["rotation_dt"] + dt * (state.rotation + 0.5 * dt * omega_mid),
        "slip_work": m["slip_work"] + slip_work,
    }
    if side_force is not None:
        mech["peak_side_force"] = jnp.maximum(m["peak_side_force"], jnp.abs(side_force))
        mech["lateral_energy"] = m["lateral_energy"] + dt * lateral_power
    if config.water_model == "on":
        lifted = touched & (params.landing.water_depth > 0.0) & (
            hydroplaning_lift(wheel_slip_mid, params) >= 1.0
        )
        mech["hydroplaning_time"] = m["hydroplaning_time"] + jnp.where(lifted, dt, 0.0)
    if axles > 1:
        lands = ~touched & (deflection_new > 0)
        mech["touched"] = touched | lands
        mech["contact_time"] = jnp.where(
            lands, _crossing_time(time, dt, deflection, deflection_new, 0.0), m["contact_time"]
        )
    if config.wheel_model == "ring":
        mech.update(
            max_omega_ring=jnp.maximum(m["max_omega_ring"], omega_new),
            min_omega_ring=jnp.minimum(m["min_omega_ring"], omega_new),
            max_slip_ring=jnp.maximum(m["max_slip_ring"], slip_new),
        )
    mech = _hold(mech, held)
    heat = {**state.heat, "friction_force": friction_force}
    if side_force is not None:
        heat["side_force"] = side_force
    heat = _hold(heat, held)
    rotation = state.rotation + dt * omega_mid
    return State(gear_new, rotation, omega_new, rim_new, twist_new, state.temperature, mech, heat)


_INTERVAL_KEYS = ("heat_in", "area_dt", "length_dt", "rotation_dt", "slip_work")


def crabbed(config: Config) -> bool:
    """A crabbed touchdown's side force is in the model (a rig holds its own slip)."""
    return config.lateral_model == "brush" and config.rig_mode == "off"


def _crab(time, params: Params, config: Config):
    """(along, across) ground speeds of a crabbed wheel at ``time``, or (None, None)."""
    return crab(time, params) if crabbed(config) else (None, None)


def _wear_load(load, slip_speed, params: Params, config: Config):
    """The load of the wear law [N]: on water the load times the water's factor on friction
    (:func:`~touchdown.physics.friction.water_factor`): rubber's abrasion follows the friction
    work, and
    K_e is a dry contact's (docs/model.md §18)."""
    factor = water_factor(slip_speed, params, config)
    return load if factor is None else load * factor


def _water_sinks(state: State, params: Params, config: Config, cells):
    """The tread's sinks on water (docs/model.md §18), or (None, None) without its model: the
    share of the patch the water holds off the runway (the hydroplaning lift, at most 1), and
    the film outside the patch (``thermal.h_water``, at t_runway) in place of the air."""
    if config.water_model == "off":
        return None, None
    landing = params.landing
    wet = landing.water_depth > 0.0
    deflection = wheel_deflection(state.gear, params, config.axles)[0]
    slip_speed = landing.speed - rolling_radius(deflection, params, config) * state.omega
    share = jnp.where(wet, jnp.minimum(hydroplaning_lift(slip_speed, params), 1.0), 0.0)
    th = params.thermal
    h_out = jnp.where(wet, thermal.film_conductance(th.h_water, cells, params), th.h_air)
    outside = (h_out, jnp.where(wet, landing.t_runway, landing.t_air))
    return share, outside


def _thermal_step(state: State, params: Params, config: Config, cells, held=frozenset()) -> State:
    """``thermal_every`` mechanical steps, then one stencil step with the heat they produced
    (the summaries in ``held`` without derivatives)."""
    state = lax.fori_loop(
        0, config.thermal_every, lambda _, s: _mechanical_step(s, params, config, held), state
    )
    dt = config.dt_thermal
    m, h = state.mech, state.heat
    heat_rate = m["heat_in"] / dt  # mean friction power over the step [W]
    area = m["area_dt"] / dt
    length = m["length_dt"] / dt
    rotation = m["rotation_dt"] / dt
    flux = safe_divide(heat_rate, area)  # mean friction flux over the patch [W/m^2]

    share, covered, arc = thermal.column_weights(rotation, length, params, config.n_theta)
    strip = params.thermal.band_width
    # share of each column's strip that the patch covers: its heat A_c o_j / L over arc * b
    contact_fraction = area * share / (arc * strip)
    water_share, outside = _water_sinks(state, params, config, cells)
    source, uptake = thermal.surface_heating(
        flux, contact_fraction, length, cells, params, config, water_share
    )
    temperature, heat_input, convection = thermal.stencil_step(
        state.temperature, source, uptake, 1.0 - covered, cells, params, dt, outside
    )
    column_area = arc * strip
    surface = thermal.surface_face_temperature(temperature, heat_input - convection, cells, params)
    reported, hottest = thermal.reported_and_hottest(temperature, cells, params, arc)
    t_now = m["step"].astype(rotation.dtype) * config.dt

    wear_step = wear.wear_mass(m["slip_work"], h["hot_temp"], params)
    sharp = config.peak_sharpness
    lse_max = jnp.maximum(h["smooth_peak_max"], hottest)
    lse_sum = h["smooth_peak_sum"] * jnp.exp((h["smooth_peak_max"] - lse_max) / sharp) + jnp.sum(
        jnp.exp((reported - lse_max) / sharp)
    )
    heat = {
        "peak_temp": jnp.maximum(h["peak_temp"], hottest),
        "time_of_peak_temp": jnp.where(hottest > h["peak_temp"], t_now, h["time_of_peak_temp"]),
        "peak_surface_temp": jnp.maximum(h["peak_surface_temp"], thermal.column_max(surface)),
        "smooth_peak_max": lse_max,
        "smooth_peak_sum": lse_sum,
        "hot_temp": hottest,
        "tread_energy": h["tread_energy"] + dt * column_area * jnp.sum(heat_input),
        "convection_loss": h["convection_loss"] + dt * column_area * jnp.sum(convection),
        "wear": h["wear"] + wear_step,
        "peak_wear_rate": jnp.maximum(h["peak_wear_rate"], wear_step / dt),
        "flux": flux,
        "friction_force": h["friction_force"],
    }
    if "side_force" in h:
        heat["side_force"] = h["side_force"]
    heat = _hold(heat, held)
    if "contact_temp" in h:  # what the next interval's friction sees (one thermal step late)
        heat["contact_temp"] = jnp.where(
            jnp.sum(share) > 0, jnp.sum(share * surface), h["contact_temp"]
        )
    mech = {**m, **{k: 0.0 * m[k] for k in _INTERVAL_KEYS}}
    return State(
        state.gear, state.rotation, state.omega, state.rim_omega, state.twist, temperature,
        mech, heat,
    )  # fmt: skip


def _record(state: State, params: Params, config: Config, cells):
    """A snapshot of the state for time histories."""
    m, h = state.mech, state.heat
    deflection = wheel_deflection(state.gear, params, config.axles)[0]
    radius = rolling_radius(deflection, params, config)
    arc = 2.0 * jnp.pi * params.tyre.radius / config.n_theta
    rig = config.rig_mode == "on"
    return {
        "time_s": m["step"].astype(radius.dtype) * config.dt,
        "load_n": params.rig.load if rig else tyre_load(state.gear, params, config.axles),
        "friction_force_n": h["friction_force"],
        "side_force_n": h.get("side_force", 0.0 * h["friction_force"]),
        "omega_rad_s": state.rim_omega,
        "ring_omega_rad_s": state.omega,
        "free_rolling_omega_rad_s": (
            params.landing.speed
            if not crabbed(config)
            else crab(m["step"].astype(radius.dtype) * config.dt, params)[0]
        )
        / radius,
        "slip": m["slip"],
        "axle_m": deflection,  # the tyre's deflection (a bogie's: this axle's)
        "body_m": state.gear.body,
        "pitch_deg": jnp.degrees(state.gear.pitch) if config.axles > 1 else 0.0 * radius,
        "friction_flux_w_m2": h["flux"],
        "friction_energy_j": m["friction_energy"],
        "tread_energy_j": h["tread_energy"],
        "wear_g": 1e3 * h["wear"],
        "reported_temp_c": thermal.reported_temperature(state.temperature, cells, params, arc),
        "temperature_c": state.temperature.T,  # (n_theta, n_z) for readers
    }


def block_length(n_steps: int) -> int:
    """Thermal steps per checkpointed block: the divisor d of ``n_steps`` that stores the fewest
    carries in reverse mode (n_steps / d blocks plus d steps of one block), an even one where
    that costs nothing (the loop runs the steps in pairs: an odd block leaves one step over)."""
    divisors = [d for d in range(1, n_steps + 1) if n_steps % d == 0]
    return min(divisors, key=lambda d: (n_steps // d + d, d % 2))


def simulate_scenario(
    params: Params,
    config: Config,
    history_every: int | None = None,
    differentiate: tuple[str, ...] | None = None,
):
    """Simulate one touchdown.

    Args:
        params: traced parameters of one scenario (scalar leaves). A bogie's row
            (``gear.bogie_model`` on) simulates the axle its ``gear.axle`` names; 0 (every axle,
            which the table layer makes a row each: :func:`touchdown.execution.batch.axle_rows`)
            runs the
            front axle here.
        config: static configuration.
        history_every: if given, also return a snapshot every this many thermal steps (must divide
            the number of thermal steps).
        differentiate: the metrics whose derivatives the caller takes (None: every output).
            Every other output, the history included, is then a constant to JAX's transformations
            (zero derivative) and its tangent is never computed: a jvp of the peak temperature
            alone costs about a quarter less than one of every output (benchmarks/README.md).

    Returns:
        (metrics, history): ``metrics`` maps the names in :data:`METRICS` and
        :data:`EXTRA_METRICS` plus ``bounced`` and ``status`` to scalars; ``history`` maps record
        names to arrays with a leading time axis, or is None.
    """
    held = held_summaries(differentiate)
    params = with_static_footprint(params, config)
    dtype = jnp.result_type(params.landing.speed)
    cells = jnp.asarray(thermal.depth_cells(config.n_z, config.depth, config.dz0), dtype=dtype)
    state = _initial_state(params, config, cells)
    n_steps = config.n_thermal
    per_block = history_every or block_length(n_steps)
    n_blocks = n_steps // per_block

    # checkpointing: reverse mode stores one carry per block and per step of one block
    step = jax.checkpoint(lambda s: _thermal_step(s, params, config, cells, held))

    @jax.checkpoint
    def block(s):
        # two steps per loop iteration: the first writes a fresh buffer and the second writes
        # back into the carry's, so XLA drops the copy of the new field into the carry that one
        # step per iteration needs (the stencil cannot update in place). Primal and jvp gain;
        # a reverse pass gets 1.6x slower (benchmarks/README.md, Derivatives)
        return lax.fori_loop(0, per_block, lambda _, x: step(x), s, unroll=2)

    def constant(tree):  # an output whose derivative was not asked for
        return tree if differentiate is None else jax.tree.map(lax.stop_gradient, tree)

    def body(s, _):
        s = block(s)
        return s, (constant(_record(s, params, config, cells)) if history_every else None)

    state, history = lax.scan(body, state, None, length=n_blocks)
    if history_every:
        first = constant(_record(_initial_state(params, config, cells), params, config, cells))
        history = jax.tree.map(lambda a, b: jnp.concatenate([a[None], b]), first, history)
    metrics = _metrics(state, params, config, cells)
    asked = set(metrics) if differentiate is None else set(differentiate)
    metrics = {k: v if k in asked else constant(v) for k, v in metrics.items()}
    # a barrier keeps every metric live: XLA otherwise prunes the scan for a caller that reads
    # one metric and the loop it is left with runs about 5x slower (benchmarks/README.md)
    return lax.optimization_barrier(metrics), history


def _metrics(state: State, params: Params, config: Config, cells) -> dict:
    m, h = state.mech, state.heat
    speed = params.landing.speed
    settled = m["slip"] < SETTLED_SLIP
    # the steps sample the load at their start; the load at t_end completes the closed interval
    rig = config.rig_mode == "on"
    final_load = params.rig.load if rig else tyre_load(state.gear, params, config.axles)
    peak_load = jnp.maximum(m["peak_load"], final_load)
    time_of_peak_load = jnp.where(
        final_load > m["peak_load"],
        m["step"].astype(speed.dtype) * config.dt,
        m["time_of_peak_load"],
    )
    # a bogie axle's skid is timed from its own first contact (times of peaks: from the gear's)
    contact = m.get("contact_time", 0.0 * speed)
    skid_time = jnp.where(settled, jnp.maximum(m["skid_time"] - contact, 0.0), jnp.nan)
    full_skid_time = jnp.maximum(m["full_skid_time"] - contact, 0.0)
    capacity = params.thermal.tread_density * params.thermal.tread_specific_heat * cells
    arc = 2.0 * jnp.pi * params.tyre.radius / config.n_theta
    rise = state.temperature - params.landing.t_tread0
    stored = arc * params.thermal.band_width * jnp.sum(rise * capacity[:, None])
    out = {
        "peak_temp_c": h["peak_temp"],
        "peak_surface_temp_c": h["peak_surface_temp"],
        "time_of_peak_temp_s": h["time_of_peak_temp"],
        "full_skid_time_s": full_skid_time,
        "full_skid_distance_m": speed * full_skid_time,
        "skid_time_s": skid_time,
        "skid_distance_m": speed * skid_time,
        "slip_distance_m": m["slip_distance"],
        "max_omega_rad_s": m["max_omega"],
        "min_omega_rad_s": m["min_omega"],
        "max_slip": m["max_slip"],
        "peak_load_n": peak_load,
        "time_of_peak_load_s": time_of_peak_load,
        "friction_energy_j": m["friction_energy"],
        "tread_energy_j": h["tread_energy"],
        "wear_g": 1e3 * h["wear"],
        "peak_wear_rate_g_s": 1e3 * h["peak_wear_rate"],
        "smooth_peak_temp_c": h["smooth_peak_max"]
        + config.peak_sharpness * jnp.log(h["smooth_peak_sum"]),
        "smooth_skid_time_s": m["smooth_skid_time"],
        "final_omega_rad_s": state.omega,
        "final_slip": m["slip"],
        "tread_heat_stored_j": stored,
        "convection_loss_j": h["convection_loss"],
        "max_omega_ring_rad_s": m.get("max_omega_ring", m["max_omega"]),
        "min_omega_ring_rad_s": m.get("min_omega_ring", m["min_omega"]),
        "max_slip_ring": m.get("max_slip_ring", m["max_slip"]),
        "hydroplaning_time_s": m.get("hydroplaning_time", 0.0 * speed),
        "peak_side_force_n": m.get("peak_side_force", 0.0 * speed),
        "lateral_friction_energy_j": m.get("lateral_energy", 0.0 * speed),
        "contact_time_s": contact,
        "bounced": m["bounced"],
    }
    finite = jnp.isfinite(state.omega) & jnp.all(jnp.isfinite(state.temperature))
    finite &= jnp.isfinite(m["friction_energy"]) & jnp.isfinite(h["wear"])
    # a rig holds its slip by design: "not settled" is a touchdown's failure only
    unsettled = int(Status.NOT_SETTLED)
    if config.water_model == "on":  # still slipping with the water carrying the whole load
        deflection = wheel_deflection(state.gear, params, config.axles)[0]
        slip_speed = speed - rolling_radius(deflection, params, config) * state.omega
        lifted = (params.landing.water_depth > 0.0) & (hydroplaning_lift(slip_speed, params) >= 1.0)
        unsettled = jnp.where(lifted, int(Status.HYDROPLANING), unsettled)
    status = jnp.where(finite, jnp.where(settled | rig, int(Status.OK), unsettled), int(Status.NAN))
    out["status"] = status.astype(jnp.int32)
    return out
