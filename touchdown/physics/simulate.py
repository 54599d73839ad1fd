"""One touchdown as a fixed-length scan: gear, spin, heat, wear, and the metrics of
docs/model.md §10.

Data flow: ``Params`` -> initial ``State`` -> ``thermal_every`` mechanical steps (inner scan)
-> one tread-stencil step (outer scan, checkpointed in blocks) -> metrics. Everything here is for a
single scenario; batching is one ``vmap`` in :mod:`touchdown.execution.batch`.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any, NamedTuple

import jax
import jax.numpy as jnp
from jax import lax

from touchdown.core.params import Config, Params
from touchdown.physics import thermal, wear
from touchdown.physics._component import hold, summary
from touchdown.physics._smooth import crossing_time, safe_divide
from touchdown.physics.gear import GearState, wheel_deflection
from touchdown.physics.metrics import FULL_SKID_SLIP, SETTLED_SLIP, held_summaries, summarise
from touchdown.physics.model import Model, model_of
from touchdown.physics.tyre import contact_patch, rolling_radius, with_static_footprint


@summary
class Mechanics:
    """Running mechanical summaries."""

    step: Any  # mechanical steps taken (int32)
    slip: Any  # slip ratio now [-]
    peak_load: Any  # [N]
    time_of_peak_load: Any  # [s]
    max_omega: Any  # rim speed extremes [rad/s]
    min_omega: Any
    max_slip: Any  # the rim's [-]
    full_skid_time: Any  # when the slip fell below FULL_SKID_SLIP [s] (NaN: not yet)
    skid_time: Any  # when it fell below SETTLED_SLIP [s]
    smooth_skid_time: Any  # [s]
    slip_distance: Any  # [m]
    friction_energy: Any  # [J]
    bounced: Any  # a tyre on the runway left it
    friction_force: Any  # F_x of the last step [N]
    peak_drag: Any  # largest aft drag load on the gear [N] (docs/model.md §21)
    time_of_peak_drag: Any  # [s]
    load_at_peak_drag: Any  # the vertical load then [N]
    peak_spring_back: Any  # largest forward load on the gear [N] (>= 0)
    time_of_peak_spring_back: Any  # [s]
    drag: Any  # the gear's drag load of the last step [N]


@summary
class Interval:
    """Sums over the current thermal step (reset by the thermal update)."""

    heat_in: Any  # [J]
    area_dt: Any  # contact area times time [m^2 s]
    length_dt: Any  # [m s]
    slip_work: Any  # the wear law's load times sliding distance [N m]


@summary
class Heat:
    """Running thermal and wear summaries."""

    peak_temp: Any  # reported peak [degC]
    time_of_peak_temp: Any  # [s]
    peak_surface_temp: Any  # [degC]
    smooth_peak_max: Any  # running log-sum-exp: max [degC] and scaled sum
    smooth_peak_sum: Any
    hot_temp: Any  # the hottest reported column now [degC]
    tread_energy: Any  # [J]
    convection_loss: Any  # [J]
    wear: Any  # [kg]
    peak_wear_rate: Any  # [kg/s]
    flux: Any  # mean friction flux over the patch in the last thermal step [W/m^2]


@jax.tree_util.register_dataclass
@dataclass(frozen=True)
class State:
    """Carry of the scan: mechanics, tread field, running summaries and each option's own part
    (None where its component keeps none)."""

    gear: GearState
    rotation: Any  # tread (ring) angle phi [rad]; the tread grid turns with it
    omega: Any  # tread (ring) speed [rad/s]: friction and heat act here
    rim_omega: Any  # rim speed [rad/s] (= omega for the rigid wheel)
    twist: Any  # sidewall twist phi_ring - phi_rim [rad] (0 for the rigid wheel)
    temperature: Any  # tread field [degC], depth-major (n_z, n_theta)
    mech: Mechanics
    interval: Interval
    heat: Heat
    ring: Any  # model.wheel's: the ring's extremes
    contact_temp: Any  # model.hot's: the surface temperature under the patch [degC]
    water: Any  # model.water's: the time hydroplaning
    side: Any  # model.lateral's: the side force
    contact: Any  # model.layout's: a bogie axle's first contact
    fore_aft: Any  # model.fore_aft's: the elastic axle's motion
    decomposition: Any  # model.decomposition's: the top cells' remaining rubber
    wheels: Any  # model.layout's: every axle's wheel, where their drags pitch a bogie's beam

    def held(self, held: frozenset) -> State:
        """This state with the summaries named in ``held`` made constants to JAX."""
        return dataclasses.replace(self, **{k: hold(getattr(self, k), held) for k in _HOLDABLE})


_HOLDABLE = ("mech", "interval", "heat", "ring", "water", "side", "contact", "fore_aft",
             "decomposition")


def slip_ratio(omega, axle, params: Params, model: Model, along=None):
    """lambda = |u - r_e omega| / u, u the ground speed along the wheel plane (``along``; None:
    the ground speed v, a straight wheel's)."""
    speed = params.landing.speed if along is None else along
    return jnp.abs(speed - rolling_radius(axle, params, model) * omega) / speed


def _initial_state(params: Params, model: Model, cells) -> State:
    landing = params.landing
    zero = 0.0 * landing.speed
    axles = model.layout.axles
    gear0, omega0, rim0 = model.drive.initial(params, model)
    along0 = model.lateral.ground(zero, params)[0]
    deflection0 = wheel_deflection(gear0, params, axles)[0]
    slip0 = slip_ratio(omega0, deflection0, params, model, along0)
    rim_slip0 = slip_ratio(rim0, deflection0, params, model, along0)
    load0 = model.drive.load(gear0, params, model)
    temperature = jnp.full(
        (cells.shape[0], model.config.n_theta), landing.t_tread0, dtype=zero.dtype
    )
    mech = Mechanics(
        step=jnp.zeros((), jnp.int32),
        slip=slip0,
        peak_load=load0,
        time_of_peak_load=zero,
        max_omega=rim0,
        min_omega=rim0,
        max_slip=rim_slip0,
        full_skid_time=jnp.where(slip0 < FULL_SKID_SLIP, zero, jnp.nan),
        skid_time=zero,
        smooth_skid_time=zero,
        slip_distance=zero,
        friction_energy=zero,
        bounced=jnp.zeros((), bool),
        friction_force=zero,
        peak_drag=zero,
        time_of_peak_drag=zero,
        load_at_peak_drag=load0,
        peak_spring_back=zero,
        time_of_peak_spring_back=zero,
        drag=zero,
    )
    interval = Interval(zero, zero, zero, zero)
    t0 = landing.t_tread0
    heat = Heat(t0, zero, t0, t0, zero, t0, zero, zero, zero, zero, zero)
    return State(
        gear0, zero, omega0, rim0, zero, temperature, mech, interval, heat,
        ring=model.wheel.initial(omega0, slip0),
        contact_temp=model.hot.initial(params),
        water=model.water.initial(zero),
        side=model.lateral.initial(zero),
        contact=model.layout.initial(deflection0, zero),
        fore_aft=model.fore_aft.initial(zero),
        decomposition=model.decomposition.initial(model.config.n_theta, zero),
        wheels=model.layout.initial_wheels(omega0, rim0, zero, model),
    )  # fmt: skip


def _wear_load(load, slip_speed, params: Params, model: Model):
    """The load of the wear law [N]: on water the load times the water's factor on friction:
    rubber's abrasion follows the friction work, and K_e is a dry contact's (docs/model.md
    §18)."""
    factor = model.water.factor(slip_speed, params, model)
    return load if factor is None else load * factor


def _mechanical_step(state: State, params: Params, model: Model, held=frozenset()) -> State:
    """One dt of gear, spin and slip; accumulates the mechanical metrics and the heat input
    (the summaries in ``held`` without derivatives)."""
    dt = model.config.dt
    m = state.mech
    speed = params.landing.speed
    time = m.step.astype(speed.dtype) * dt
    axles = model.layout.axles
    deflection = wheel_deflection(state.gear, params, axles)[0]
    radius = rolling_radius(deflection, params, model)
    factor = model.hot.factor(state.contact_temp, params)
    along, across = model.lateral.ground(time + 0.5 * dt, params)  # the step's mid-point
    lateral = None if along is None else (along, across)
    advanced = model.drive.advance(state, radius, params, model, factor, lateral)
    gear_new, load, omega_new, rim_new, twist_new, friction_force, fore_aft, wheels = advanced
    omega_mid = 0.5 * (state.omega + omega_new)
    # an elastic gear's axle moves aft at u: its ground speed is the ground's less u
    axle_mid = model.fore_aft.velocity_mid(state.fore_aft, fore_aft)
    ground_mid = speed if axle_mid is None else speed - axle_mid
    along_mid = along if along is None or axle_mid is None else along - axle_mid
    slip_speed_mid = (ground_mid if along is None else along_mid) - radius * omega_mid
    # F_x times the mid-step slip speed makes the discrete friction work obey the energy theorem;
    # floored at 0 (P = |F_x| |v_s| >= 0) for a step whose slip changes sign, where a stiff
    # sidewall or a drive torque could otherwise make it negative, and the heat input with it
    power = jnp.maximum(friction_force * slip_speed_mid, 0.0)
    wheel_slip_mid = ground_mid - radius * omega_mid  # v - r_e omega: what the water reads
    side, lateral_power, sliding = model.lateral.side_work(
        state.side, slip_speed_mid, lateral, load, params, model, factor, dt
    )
    if lateral_power is None:  # straight: the wear law's sliding speed (docs/model.md §9)
        sliding = jnp.abs(slip_speed_mid)
    else:
        power = power + lateral_power
    # the wear law's load times sliding distance [N m]
    slip_work = dt * _wear_load(load, wheel_slip_mid, params, model) * sliding
    area, _, length = contact_patch(load, params)
    along_new = None if along is None else model.lateral.ground(time + dt, params)[0]
    along_new = model.fore_aft.axle_ground(fore_aft, along_new, speed)
    deflection_new = wheel_deflection(gear_new, params, axles)[0]
    slip_new = slip_ratio(omega_new, deflection_new, params, model, along_new)
    # one body (rigid wheel, rig): the rim's slip is the tread's
    rim_slip_new = (
        slip_new
        if rim_new is omega_new
        else slip_ratio(rim_new, deflection_new, params, model, along_new)
    )
    # a bogie's axle still in the air neither skids nor bounces (one axle: on the runway)
    touched = model.layout.touched(state.contact)
    drag = model.fore_aft.drag(fore_aft, params, model, friction_force)
    step = _Step(time, load, slip_new, rim_new, rim_slip_new, touched, slip_speed_mid, power,
                 deflection_new, friction_force, drag)  # fmt: skip
    mech = _mechanics(m, step, dt, model.config.slip_sharpness)
    i = state.interval
    interval = Interval(
        i.heat_in + dt * power,
        i.area_dt + dt * area,
        i.length_dt + dt * length,
        i.slip_work + slip_work,
    )
    new = dataclasses.replace(
        state,
        gear=gear_new,
        rotation=state.rotation + dt * omega_mid,
        omega=omega_new,
        rim_omega=rim_new,
        twist=twist_new,
        mech=mech,
        interval=interval,
        ring=model.wheel.update(state.ring, omega_new, slip_new),
        water=model.water.update(state.water, touched, wheel_slip_mid, params, dt),
        side=side,
        contact=model.layout.update(state.contact, time, dt, deflection, deflection_new),
        fore_aft=fore_aft,
        wheels=wheels,
    )
    return new.held(held)


class _Step(NamedTuple):
    """What one mechanical step produced, for its summaries."""

    time: Any  # at the step's start [s]
    load: Any  # the tyre's load in the step [N]
    slip: Any  # the tread's slip ratio after it [-]
    rim: Any  # the rim's speed after it [rad/s]
    rim_slip: Any  # [-]
    touched: Any  # the axle is on the runway
    slip_speed: Any  # at the step's mid-point [m/s]
    power: Any  # friction power [W]
    deflection: Any  # the tyre's deflection after it [m]
    friction_force: Any  # [N]
    drag: Any  # the gear's drag load after it [N], aft positive


def _mechanics(m: Mechanics, step: _Step, dt, sharp) -> Mechanics:
    """The running mechanical summaries after one step (``sharp``: numerics.slip_sharpness)."""
    time, load, slip_new, touched = step.time, step.load, step.slip, step.touched
    full_skid_now = (m.slip >= FULL_SKID_SLIP) & (slip_new < FULL_SKID_SLIP)
    settles_now = (m.slip >= SETTLED_SLIP) & (slip_new < SETTLED_SLIP)
    return Mechanics(
        step=m.step + 1,
        slip=slip_new,
        peak_load=jnp.maximum(m.peak_load, load),
        time_of_peak_load=jnp.where(load > m.peak_load, time, m.time_of_peak_load),
        max_omega=jnp.maximum(m.max_omega, step.rim),
        min_omega=jnp.minimum(m.min_omega, step.rim),
        max_slip=jnp.maximum(m.max_slip, step.rim_slip),
        full_skid_time=jnp.where(
            jnp.isnan(m.full_skid_time) & full_skid_now,
            crossing_time(time, dt, m.slip, slip_new, FULL_SKID_SLIP),
            m.full_skid_time,
        ),
        skid_time=jnp.where(
            settles_now, crossing_time(time, dt, m.slip, slip_new, SETTLED_SLIP), m.skid_time
        ),
        smooth_skid_time=m.smooth_skid_time
        + jnp.where(touched, dt * jax.nn.sigmoid((slip_new - SETTLED_SLIP) / sharp), 0.0),
        slip_distance=m.slip_distance + jnp.where(touched, dt * jnp.abs(step.slip_speed), 0.0),
        friction_energy=m.friction_energy + dt * step.power,
        bounced=m.bounced | (touched & (step.deflection <= 0)),
        friction_force=step.friction_force,
        peak_drag=jnp.maximum(m.peak_drag, step.drag),
        time_of_peak_drag=jnp.where(step.drag > m.peak_drag, time, m.time_of_peak_drag),
        load_at_peak_drag=jnp.where(step.drag > m.peak_drag, load, m.load_at_peak_drag),
        peak_spring_back=jnp.maximum(m.peak_spring_back, -step.drag),
        time_of_peak_spring_back=jnp.where(
            -step.drag > m.peak_spring_back, time, m.time_of_peak_spring_back
        ),
        drag=step.drag,
    )


def _thermal_step(state: State, params: Params, model: Model, cells, held=frozenset()) -> State:
    """``thermal_every`` mechanical steps, then one stencil step with the heat they produced
    (the summaries in ``held`` without derivatives)."""
    config = model.config
    rotation_start = state.rotation
    state = lax.fori_loop(
        0, config.thermal_every, lambda _, s: _mechanical_step(s, params, model, held), state
    )
    dt = config.dt_thermal
    i, h = state.interval, state.heat
    heat_rate = i.heat_in / dt  # mean friction power over the step [W]
    area = i.area_dt / dt
    length = i.length_dt / dt
    flux = safe_divide(heat_rate, area)  # mean friction flux over the patch [W/m^2]

    sweep = state.rotation - rotation_start  # the columns' means over the step's turn
    share, covered, arc = thermal.column_weights(
        rotation_start, sweep, length, params, config.n_theta
    )
    strip = params.thermal.band_width
    # share of each column's strip that the patch covers: its heat A_c o_j / L over arc * b
    contact_fraction = area * share / (arc * strip)
    water_share, outside = model.water.sinks(state.gear, state.omega, params, model, cells)
    source, uptake = model.partition.heating(
        flux, contact_fraction, length, cells, params, water_share
    )
    temperature, heat_input, convection = thermal.stencil_step(
        state.temperature, source, uptake, 1.0 - covered, cells, params, dt, outside
    )
    column_area = arc * strip
    temperature, decomposition = model.decomposition.react(
        state.decomposition, state.temperature, temperature, cells, params, dt, column_area
    )
    surface = thermal.surface_face_temperature(temperature, heat_input - convection, cells, params)
    reported, hottest = thermal.reported_and_hottest(temperature, cells, params, arc)
    t_now = state.mech.step.astype(length.dtype) * config.dt

    wear_step = wear.wear_mass(i.slip_work, h.hot_temp, params)
    sharp = config.peak_sharpness
    lse_max = jnp.maximum(h.smooth_peak_max, hottest)
    lse_sum = h.smooth_peak_sum * jnp.exp((h.smooth_peak_max - lse_max) / sharp) + jnp.sum(
        jnp.exp((reported - lse_max) / sharp)
    )
    heat = Heat(
        peak_temp=jnp.maximum(h.peak_temp, hottest),
        time_of_peak_temp=jnp.where(hottest > h.peak_temp, t_now, h.time_of_peak_temp),
        peak_surface_temp=jnp.maximum(h.peak_surface_temp, thermal.column_max(surface)),
        smooth_peak_max=lse_max,
        smooth_peak_sum=lse_sum,
        hot_temp=hottest,
        tread_energy=h.tread_energy + dt * column_area * jnp.sum(heat_input),
        convection_loss=h.convection_loss + dt * column_area * jnp.sum(convection),
        wear=h.wear + wear_step,
        peak_wear_rate=jnp.maximum(h.peak_wear_rate, wear_step / dt),
        flux=flux,
    )
    return dataclasses.replace(
        state,
        temperature=temperature,
        interval=jax.tree.map(lambda x: 0.0 * x, i),
        heat=hold(heat, held),
        contact_temp=model.hot.after_stencil(state.contact_temp, share, surface),
        decomposition=hold(decomposition, held),
    )


def _record(state: State, params: Params, model: Model, cells):
    """A snapshot of the state for time histories."""
    m, h = state.mech, state.heat
    config = model.config
    deflection = wheel_deflection(state.gear, params, model.layout.axles)[0]
    radius = rolling_radius(deflection, params, model)
    arc = 2.0 * jnp.pi * params.tyre.radius / config.n_theta
    time = m.step.astype(radius.dtype) * config.dt
    along = model.lateral.ground(time, params)[0]
    return {
        "time_s": time,
        "load_n": model.drive.load(state.gear, params, model),
        "friction_force_n": m.friction_force,
        "drag_load_n": m.drag,
        "fore_aft_m": model.fore_aft.position(state.fore_aft, 0.0 * m.drag),
        "side_force_n": model.lateral.side_force(state.side, 0.0 * m.friction_force),
        "omega_rad_s": state.rim_omega,
        "ring_omega_rad_s": state.omega,
        "free_rolling_omega_rad_s": (params.landing.speed if along is None else along) / radius,
        "slip": m.slip,
        "axle_m": deflection,  # the tyre's deflection (a bogie's: this axle's)
        "body_m": state.gear.body,
        "pitch_deg": jnp.degrees(state.gear.pitch) if model.layout.axles > 1 else 0.0 * radius,
        "friction_flux_w_m2": h.flux,
        "friction_energy_j": m.friction_energy,
        "tread_energy_j": h.tread_energy,
        "wear_g": 1e3 * h.wear,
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
        (metrics, history): ``metrics`` maps the names in :mod:`~touchdown.physics.metrics`'
        ``METRICS`` and ``EXTRA_METRICS`` plus ``bounced`` and ``status`` to scalars; ``history``
        maps record names to arrays with a leading time axis, or is None.
    """
    held = held_summaries(differentiate)
    model = model_of(config)
    params = with_static_footprint(params, model)
    dtype = jnp.result_type(params.landing.speed)
    cells = jnp.asarray(thermal.depth_cells(config.n_z, config.depth, config.dz0), dtype=dtype)
    state = _initial_state(params, model, cells)
    n_steps = config.n_thermal
    per_block = history_every or block_length(n_steps)
    n_blocks = n_steps // per_block

    # checkpointing: reverse mode stores one carry per block and per step of one block
    step = jax.checkpoint(lambda s: _thermal_step(s, params, model, cells, held))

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
        return s, (constant(_record(s, params, model, cells)) if history_every else None)

    state, history = lax.scan(body, state, None, length=n_blocks)
    if history_every:
        first = constant(_record(_initial_state(params, model, cells), params, model, cells))
        history = jax.tree.map(lambda a, b: jnp.concatenate([a[None], b]), first, history)
    metrics = summarise(state, params, model, cells)
    asked = set(metrics) if differentiate is None else set(differentiate)
    metrics = {k: v if k in asked else constant(v) for k, v in metrics.items()}
    # a barrier keeps every metric live: XLA otherwise prunes the scan for a caller that reads
    # one metric and the loop it is left with runs about 5x slower (benchmarks/README.md)
    return lax.optimization_barrier(metrics), history
