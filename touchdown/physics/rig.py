"""What drives the wheel (docs/model.md §6): the option ``rig.mode``.

``off``: a touchdown, the gear falling at the sink rate onto the runway (:mod:`gear`) and the
wheel spun up by friction (:mod:`wheel`). ``on``: a laboratory rig holding the tyre's load
(``rig.load``), the ground speed and the slip (``rig.slip``) constant; it has no gear, no crab
and one axle, and its slip is held by design (never "not settled").
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from touchdown.core.params import GRAVITY, Params
from touchdown.physics._component import component
from touchdown.physics.friction import force_per_load, scaled
from touchdown.physics.gear import GearState, gear_step, initial_gear_state, tyre_load
from touchdown.physics.tyre import rolling_radius

if TYPE_CHECKING:
    from touchdown.physics.model import Model


@component("rig.mode", "off")
class Touchdown:
    """The gear and the wheel of a landing."""

    #: the gear moves (its step has stability limits)
    has_gear = True
    #: the slip is held (a row still slipping at the window's end has settled by design)
    holds_slip = False

    def initial(self, params: Params, model: Model):
        """(gear state, tread speed, rim speed [rad/s]) at first contact: the gear at the sink
        rate, the rim at the pre-spin's share of free rolling on the unloaded radius."""
        landing = params.landing
        gear = initial_gear_state(params, model.layout.axles)
        rim = landing.prespin * landing.speed / params.tyre.radius
        return gear, model.wheel.tread_speed(rim), rim

    def load(self, gear: GearState, params: Params, model: Model):
        """The tyre's vertical load F_R [N]."""
        return tyre_load(gear, params, model.layout.axles)

    def static_load(self, params: Params, model: Model):
        """(m (1 - lift) + m_w) g, plus the wheel's share of a bogie's beam."""
        mass = params.landing.mass * (1.0 - params.gear.lift_fraction) + params.gear.wheel_mass
        return model.layout.beam_share(mass, params) * GRAVITY

    def advance(self, state, radius, params: Params, model: Model, factor, lateral):
        """One dt of gear and spin: (gear, load [N] of the step, tread speed, rim speed
        [rad/s], twist [rad], friction force [N], the axle's fore-aft motion, every axle's
        wheel where their drags pitch a bogie's beam (else None))."""
        if state.wheels is not None:
            return model.layout.advance(state, params, model, factor, lateral)
        dt = model.config.dt
        gear, load = gear_step(state.gear, params, dt, strut=model.strut, axles=model.layout.axles)
        wheel = (state.omega, state.rim_omega, state.twist)
        torque = params.landing.spin_torque
        axle = model.fore_aft.axle(state.fore_aft, params, model)
        omega, rim, twist, force, velocity = model.wheel.spin(
            wheel, load, radius, params, model, torque, factor, lateral, axle
        )
        fore_aft = model.fore_aft.update(state.fore_aft, velocity, dt)
        return gear, load, omega, rim, twist, force, fore_aft, None


@component("rig.mode", "on")
class Rig:
    """Load, ground speed and slip held by the rig."""

    has_gear = False
    holds_slip = True

    def initial(self, params: Params, model: Model):
        """Standing on its static deflection, turning at the held slip."""
        deflection = params.rig.load / params.tyre.vertical_stiffness
        zero = 0.0 * params.landing.speed
        gear = GearState(deflection, zero, deflection, zero)
        radius = rolling_radius(deflection, params, model)
        omega = (1.0 - params.rig.slip) * params.landing.speed / radius
        return gear, omega, omega

    def load(self, gear: GearState, params: Params, model: Model):
        return params.rig.load

    def static_load(self, params: Params, model: Model):
        return params.rig.load

    def advance(self, state, radius, params: Params, model: Model, factor, lateral):
        load = params.rig.load
        slip_speed = params.landing.speed - radius * state.omega
        force = load * scaled(force_per_load(slip_speed, params, model), factor)
        return state.gear, load, state.omega, state.omega, state.twist, force, state.fore_aft, None
