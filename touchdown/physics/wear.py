"""Archard wear with temperature-dependent hardness (docs/model.md §9).

    dW/dt = rho K_e F_R |v_s| / H(T_hot)   [kg/s]

Shore A falls linearly from ``wear.shore_20`` at 20 degC to ``wear.shore_200`` at 200 degC, clamped
to [40, 80]; H [Pa] follows Gent's relation
E[MPa] = 0.0981 (56 + 7.62336 S) / (0.137505 (254 - 2.54 S)).
"""

from __future__ import annotations

import jax.numpy as jnp

from touchdown.core.params import Params


def shore_hardness(temperature, params: Params):
    """Shore A hardness [-] at ``temperature`` [degC]."""
    w = params.wear
    shore = w.shore_20 + (w.shore_200 - w.shore_20) * (temperature - 20.0) / 180.0
    return jnp.clip(shore, 40.0, 80.0)


def hardness(temperature, params: Params):
    """Indentation hardness H [Pa] from Gent's Shore-A-to-modulus relation."""
    shore = shore_hardness(temperature, params)
    modulus_mpa = 0.0981 * (56.0 + 7.62336 * shore) / (0.137505 * (254.0 - 2.54 * shore))
    return 1e6 * modulus_mpa


def wear_mass(slip_work, hot_temperature, params: Params):
    """Rubber mass [kg] lost for slip work integral F_R |v_s| dt [J] at tread temperature T_hot."""
    density = params.thermal.tread_density
    return density * params.wear.archard_k * slip_work / hardness(hot_temperature, params)
