"""One axle or a bogie's (docs/model.md §20): the option ``gear.bogie_model``.

The dynamics of the beam are :mod:`touchdown.physics.gear`'s (``axles`` > 1); this component
holds what a bogie adds to the scan: whether the row's axle has touched the runway yet, and
since when (its skid is timed from its own first contact). With an elastic gear
(``gear.fore_aft_model = elastic``, docs/model.md §21) the axles' fore-aft loads pitch the beam,
so every row spins every axle's wheel (:class:`AxleWheels`) and reports its own.
"""

from __future__ import annotations

from typing import Any

import jax
import jax.numpy as jnp

from touchdown.core.params import Params
from touchdown.physics._component import component, summary
from touchdown.physics._smooth import crossing_time
from touchdown.physics.gear import bogie_step, deflections, own_axle
from touchdown.physics.tyre import rolling_radius


@summary
class AxleContact:
    touched: Any  # the axle's tyre is on the runway (or has been)
    contact_time: Any  # when it first touched, after the gear's first contact [s] (NaN: not yet)


@summary
class AxleWheels:
    """Every axle's wheel and fore-aft motion, front first, where their loads pitch the beam."""

    omega: Any  # tread speeds (axles,) [rad/s]
    rim_omega: Any  # rim speeds (axles,) [rad/s]
    twist: Any  # sidewall twists (axles,) [rad]
    motion: Any  # model.fore_aft's state of each axle (fields of shape (axles,))
    drag: Any  # each axle's fore-aft load on the beam after the last step (axles,) [N], aft


@component("gear.bogie_model", "off")
class SingleAxle:
    """One axle under the strut."""

    axles = 1

    @classmethod
    def of(cls, config):
        return cls()

    def beam_share(self, mass, params: Params):
        """The wheel's mass at rest [kg] with its share of the beam: ``mass``."""
        return mass

    def initial_wheels(self, omega, rim_omega, zero, model):
        """Every axle's wheel at touchdown: None, the row's wheel is the only one."""
        return None

    def initial(self, deflection, zero):
        """The option's part of the scan's state: none (the tyre touches at t = 0)."""
        return None

    def touched(self, contact):
        return True

    def update(self, contact, time, dt, deflection, deflection_new):
        return None

    def contact_time(self, contact, zero):
        return zero


@component("gear.bogie_model", "on")
class Bogie:
    """``axles`` axles on a pitching beam."""

    axles: int = 2

    @classmethod
    def of(cls, config):
        """The bogie of ``gear.bogie_axles``: a bogie of one axle is one axle (no beam)."""
        return cls(config.bogie_axles) if config.bogie_axles > 1 else SingleAxle()

    def beam_share(self, mass, params: Params):
        return mass + params.gear.bogie_beam_mass

    def initial_wheels(self, omega, rim_omega, zero, model):
        """Every axle's wheel at touchdown, where their drags pitch the beam (else None): each
        at the row's pre-spin, its gear unbent."""
        if not model.fore_aft.loads_beam:
            return None
        axles = jnp.zeros(self.axles, dtype=jnp.result_type(zero)) + zero
        return AxleWheels(omega + axles, rim_omega + axles, axles,
                          model.fore_aft.initial(axles), axles)  # fmt: skip

    def advance(self, state, params: Params, model, factor, lateral):
        """One dt of the beam, under each axle's drag of the last step, and of every axle's
        wheel and fore-aft motion (the same laws as the row's own, ``model.drive``'s): the
        row's (gear, load [N], tread speed, rim speed [rad/s], twist [rad], friction force
        [N], fore-aft motion) and the new :class:`AxleWheels`. ``factor``: the hot tread's on
        mu, None (every axle's would need its own tread: refused, inputs.checks)."""
        dt = model.config.dt
        w = state.wheels
        gear, loads = bogie_step(state.gear, params, dt, model.strut, self.axles, w.drag)
        radii = rolling_radius(deflections(state.gear, params, self.axles)[0], params, model)
        axle = model.fore_aft.axle(w.motion, params, model)
        omega, rim, twist, force, velocity = model.wheel.spin(
            (w.omega, w.rim_omega, w.twist), loads, radii, params, model,
            params.landing.spin_torque, factor, lateral, axle,
        )  # fmt: skip
        motion = model.fore_aft.update(w.motion, velocity, dt)
        drag = model.fore_aft.drag(motion, params, model, force)
        # the row's own axle by a one-hot sum: a traced index would gather at every step
        mine = jnp.arange(self.axles, dtype=jnp.int32) == own_axle(params, self.axles)
        own = jax.tree.map(lambda a: jnp.sum(jnp.where(mine, a, 0.0)),
                           (loads, omega, rim, twist, force, motion))  # fmt: skip
        if rim is omega:  # one body: keep the rim the tread (the rim's slip is the tread's)
            own = (own[0], own[1], own[1], *own[3:])
        return (gear, *own, AxleWheels(omega, rim, twist, motion, drag))

    def initial(self, deflection, zero):
        touched = deflection >= 0  # NaN: not landed (yet)
        return AxleContact(touched, jnp.where(touched, zero, jnp.nan))

    def touched(self, contact: AxleContact):
        return contact.touched

    def update(self, contact: AxleContact, time, dt, deflection, deflection_new):
        lands = ~contact.touched & (deflection_new > 0)
        first = crossing_time(time, dt, deflection, deflection_new, 0.0)
        return AxleContact(contact.touched | lands, jnp.where(lands, first, contact.contact_time))

    def contact_time(self, contact: AxleContact, zero):
        return contact.contact_time
