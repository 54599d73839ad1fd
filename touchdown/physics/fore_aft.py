"""The gear's fore-aft freedom (docs/model.md §21): the option ``gear.fore_aft_model``.

``rigid``: the axle moves with the airframe; the drag load the gear carries is the friction force.
``elastic``: the axle moves fore and aft (x, aft positive, from its unloaded position) on the
gear's bending stiffness k and damping c, with an effective mass m (the unsprung mass times
``gear.fore_aft_mass_factor``)::

    m x'' = F_x - k x - c x',   k = m (2 pi f)^2,   c = 2 zeta m (2 pi f)

The axle's ground speed is v - x', so the slip, the heat and the wear feel the compliance; the
gear carries the drag k x + c x' (aft positive), which swings forward once the tyre grips and
the bent gear springs back. On a bogie each axle has its own fore-aft mode, and the elastic
gear's axle loads pitch the beam (:class:`touchdown.physics.bogie.AxleWheels`)."""

from __future__ import annotations

import math
from typing import Any

import jax.numpy as jnp

from touchdown.core.params import Params
from touchdown.physics._component import component, summary


@summary
class AxleMotion:
    """The elastic axle's fore-aft state and its extremes."""

    position: Any  # x, aft of the unloaded axle [m]
    velocity: Any  # x' [m/s]
    max_deflection: Any  # largest |x| [m]


@component("gear.fore_aft_model", "rigid")
class RigidGear:
    """No fore-aft freedom."""

    #: its drag acts on a bogie's beam (docs/model.md §21): no, the beam feels vertical forces
    loads_beam = False

    def initial(self, zero):
        """The option's part of the scan's state: none."""
        return None

    def axle(self, motion, params: Params, model):
        """(velocity [m/s], effective mass [kg], restoring force [N]) for the spin step: None,
        the axle moves with the airframe."""
        return None

    def update(self, motion, velocity_new, dt):
        return None

    def velocity_mid(self, motion, motion_new):
        """The axle's mean fore-aft velocity over a step [m/s]: None, the airframe's."""
        return None

    def axle_ground(self, motion, along, speed):
        """The axle's ground speed along the wheel plane [m/s], from the ground's ``along``
        (None: the straight wheel's ``speed``): ``along`` unchanged."""
        return along

    def position(self, motion, zero):
        return zero

    def drag(self, motion, params: Params, model, friction_force):
        """The drag load on the gear [N], aft positive: the friction force."""
        return friction_force

    def max_deflection(self, motion, zero):
        return zero

    def mode(self, params: Params, model):
        """(omega^2 [1/s^2], 2 zeta omega [1/s]) of the fore-aft mode for the step checks:
        None."""
        return None


@component("gear.fore_aft_model", "elastic")
class ElasticGear:
    """The axle on the gear's fore-aft spring and damper."""

    loads_beam = True

    def initial(self, zero):
        """At rest at touchdown: the airframe's speed, unbent."""
        return AxleMotion(zero, zero, zero)

    def _mass_stiffness_damping(self, params: Params, model):
        g = params.gear
        mass = g.fore_aft_mass_factor * model.layout.beam_share(g.wheel_mass, params)
        omega = 2.0 * math.pi * g.fore_aft_frequency
        return mass, mass * omega**2, 2.0 * g.fore_aft_damping_ratio * mass * omega

    def axle(self, motion: AxleMotion, params: Params, model):
        mass, stiffness, damping = self._mass_stiffness_damping(params, model)
        restoring = stiffness * motion.position + damping * motion.velocity
        return motion.velocity, mass, restoring

    def update(self, motion: AxleMotion, velocity_new, dt):
        """Symplectic Euler: the position moves with the new velocity, so the free mode neither
        grows nor decays."""
        position = motion.position + dt * velocity_new
        return AxleMotion(
            position, velocity_new, jnp.maximum(motion.max_deflection, jnp.abs(position))
        )

    def velocity_mid(self, motion: AxleMotion, motion_new: AxleMotion):
        return 0.5 * (motion.velocity + motion_new.velocity)

    def axle_ground(self, motion: AxleMotion, along, speed):
        return (speed if along is None else along) - motion.velocity

    def position(self, motion: AxleMotion, zero):
        return motion.position

    def drag(self, motion: AxleMotion, params: Params, model, friction_force):
        """k x + c x' [N]: what the bent gear carries."""
        _, stiffness, damping = self._mass_stiffness_damping(params, model)
        return stiffness * motion.position + damping * motion.velocity

    def max_deflection(self, motion: AxleMotion, zero):
        return motion.max_deflection

    def mode(self, params: Params, model):
        omega = 2.0 * math.pi * params.gear.fore_aft_frequency
        return omega**2, 2.0 * params.gear.fore_aft_damping_ratio * omega
