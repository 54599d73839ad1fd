"""The explicit steps' stability limits, checked per row before launch (docs/model.md §14).

The touchdown scan is explicit in three places: the tread stencil (``thermal.stencil_step``), the
two-mass gear (``gear.gear_step``, symplectic Euler) and the ring wheel's sidewall coupling. Each
has a largest stable step; a row past it is refused by ``simulate`` and marked ``unstable`` in a
sweep, never run into NaN. As jax-cfd keeps a scheme's stable time step beside the scheme, these
limits live here beside the model, and work on a ``Params`` of host arrays, shape ``(rows,)``,
under one static ``Config``: the input layer turns a table into those
(:func:`touchdown.inputs.scenarios.unstable_rows`).
"""

from __future__ import annotations

import jax
import numpy as np

from touchdown.core.params import Config, Params
from touchdown.physics.model import model_of
from touchdown.physics.thermal import depth_cells

#: relative slack on the limits: a step equal to its limit is stable
SLACK = 1e-9


def stable_thermal_step(cells: np.ndarray, conductivity, density, specific_heat, h_air,
                        uptake=0.0):  # fmt: skip
    """Largest explicit thermal step [s] that keeps the stencil monotone, per row.

    The explicit update of cell i is a convex combination of old values when
    dt <= C_i / (sum of the conductances around i) (C_i = rho c dz_i per unit area); the surface
    cell adds the air-convection conductance (the water film's on a wet runway) and half the
    runway's ``uptake`` bound of the `contact` partition (its uptake is taken at the step's mean
    surface-cell temperature: half of it explicit). Arguments broadcast over rows.
    """
    conductivity = np.asarray(conductivity, dtype=float)[..., None]
    capacity = np.asarray(density, dtype=float)[..., None] * np.asarray(specific_heat)[..., None]
    capacity = capacity * cells
    link = conductivity / (0.5 * (cells[:-1] + cells[1:]))
    around = np.zeros(np.broadcast_shapes(link.shape[:-1] + (cells.size,)))
    around[..., :-1] += link
    around[..., 1:] += link
    around[..., 0] += np.asarray(h_air, dtype=float) + 0.5 * np.asarray(uptake, dtype=float)
    return np.min(capacity / around, axis=-1)


def thermal_step_limit(params: Params, config: Config) -> np.ndarray:
    """Largest stable thermal step [s] of each row (:func:`stable_thermal_step` on its grid)."""
    th = params.thermal
    cells = depth_cells(config.n_z, config.depth, config.dz0)
    # the largest conductance outside the patch: the air's, or on water the film's (§18)
    model = model_of(config)
    sink = model.water.stencil_sink(np.asarray(th.h_air, dtype=float), params, cells)
    uptake = model.partition.uptake_bound(params, cells, model)
    return stable_thermal_step(
        cells, th.tread_conductivity, th.tread_density, th.tread_specific_heat, sink, uptake
    )


def gear_step_radius(params: Params, config: Config, dt: np.ndarray) -> np.ndarray:
    """Spectral radius of one symplectic Euler gear step of length ``dt`` [s] (docs/model.md §4),
    linearised with the tyre on the ground: (x, v) -> A (x, v) with
    A = [[I - h^2 B, h (I - h D)], [-h B, I - h D]], B and D the stiffness and damping matrices
    over the masses (the strut: its component's ``linearised``). A bogie (docs/model.md §20) adds
    its beam's pitch, every axle's tyre on the ground, linearised at level."""
    k_s, c_s = model_of(config).strut.linearised(params)
    k_t = np.asarray(params.tyre.vertical_stiffness, float)
    c_t = np.asarray(params.tyre.vertical_damping, float)
    if model_of(config).layout.axles > 1:
        b, d = _bogie_matrices(params, config, (k_s, c_s), (k_t, c_t))
    else:
        per_mass = np.stack([1.0 / params.landing.mass, 1.0 / params.gear.wheel_mass], 1)

        def over_mass(strut, tyre):  # (rows, 2, 2), body then axle: M^-1 [[s, -s], [-s, s + t]]
            matrix = np.stack([np.stack([strut, -strut], 1), np.stack([-strut, strut + tyre], 1)],
                              1)  # fmt: skip
            return matrix * per_mass[:, :, None]

        b, d = over_mass(k_s, k_t), over_mass(c_s, c_t)
    size = b.shape[-1]
    h, eye = np.asarray(dt, dtype=float)[:, None, None], np.eye(size)
    step = np.concatenate(
        [
            np.concatenate([eye - h * h * b, h * (eye - h * d)], 2),
            np.concatenate([-h * b, eye - h * d], 2),
        ],
        1,
    )
    return np.abs(np.linalg.eigvals(step)).max(axis=1)


def _bogie_matrices(params: Params, config: Config, strut, tyre):
    """M^-1 K and M^-1 C, shape (rows, 3, 3), of body, pivot and pitch (gear.bogie_accelerations
    linearised at level), per wheel of an axle."""
    g, n = params.gear, model_of(config).layout.axles
    x = ((n - 1) / 2 - np.arange(n))[None, :] * np.asarray(g.bogie_axle_spacing, float)[:, None]
    x = x - np.asarray(g.bogie_pivot_offset, float)[:, None]
    first, second = x.mean(axis=1), (x * x).mean(axis=1)
    m_w, beam = np.asarray(g.wheel_mass, float), np.asarray(g.bogie_beam_mass, float)
    mass = m_w + beam
    centre = (m_w * first - beam * np.asarray(g.bogie_pivot_offset, float)) / mass
    inertia = g.bogie_beam_inertia + beam * np.asarray(g.bogie_pivot_offset, float) ** 2 + (
        m_w * second)  # fmt: skip
    zero = np.zeros_like(mass)
    masses = np.stack([
        np.stack([np.asarray(params.landing.mass, float) + zero, zero, zero], 1),
        np.stack([zero, mass, -mass * centre], 1),
        np.stack([zero, -mass * centre, inertia], 1),
    ], 1)  # fmt: skip

    def matrix(s, t, pitch):  # strut s between body and pivot; tyres t at the axles
        s, t = np.asarray(s, float) + zero, np.asarray(t, float) + zero
        return np.stack([
            np.stack([s, -s, zero], 1),
            np.stack([-s, s + t, -t * first], 1),
            np.stack([zero, -t * first, t * second + pitch], 1),
        ], 1)  # fmt: skip

    inverse = np.linalg.inv(masses)
    stiffness = matrix(strut[0], tyre[0], np.asarray(g.pitch_stiffness, float))
    damping = matrix(strut[1], tyre[1], np.asarray(g.pitch_damping, float))
    return inverse @ stiffness, inverse @ damping


#: mechanical steps an elastic gear's fore-aft period needs (symplectic Euler's phase error is
#: then below 1 %)
STEPS_PER_PERIOD = 20


def oscillator_step_limit(w2: np.ndarray, g: np.ndarray) -> np.ndarray:
    """Largest symplectic Euler step [s] for x'' = -w2 x - g x': h^2 w2 + 2 h g < 4."""
    return 4.0 / (g + np.sqrt(g * g + 4.0 * w2))


def mode_step_limit(params: Params, config: Config) -> np.ndarray:
    """The smallest step limit of the wheel's and the gear's own oscillators: the ring's
    torsional mode (twist, I_eff = I_ring I_rim / I) and an elastic gear's fore-aft mode
    (docs/model.md §21), which must also take :data:`STEPS_PER_PERIOD` steps a period to be
    resolved; inf for neither (rigid wheel, rigid gear)."""
    model = model_of(config)
    limit = np.full(np.shape(params.tyre.inertia), np.inf)
    sidewall, fore_aft = model.wheel.sidewall_mode(params), model.fore_aft.mode(params, model)
    for mode in (sidewall, fore_aft):
        if mode is not None:
            limit = np.minimum(limit, np.asarray(oscillator_step_limit(*mode), float))
    if fore_aft is not None:  # resolved, not only stable: STEPS_PER_PERIOD steps a period
        period = 1.0 / np.asarray(params.gear.fore_aft_frequency, float)
        limit = np.minimum(limit, period / STEPS_PER_PERIOD)
    return limit


def _rows(params: Params, index: np.ndarray) -> Params:
    return jax.tree.map(lambda x: np.asarray(x)[index], params)


def mechanically_unstable(params: Params, config: Config) -> np.ndarray:
    """Rows whose mechanical step numerics.dt makes the explicit gear or sidewall step amplify
    (never a rig row: it has no gear). The eigenvalues are computed only where a cheap bound
    (Gershgorin on the two masses, each mode's oscillator limit) leaves doubt."""
    n = np.shape(params.landing.speed)[0]
    if not model_of(config).drive.has_gear:
        return np.zeros(n, bool)
    dt = np.full(n, config.dt)
    unstable = dt > mode_step_limit(params, config)
    if model_of(config).layout.axles > 1:  # the beam's pitch couples the masses: eigenvalues
        return unstable | (gear_step_radius(params, config, dt) > 1.0 + SLACK)
    m, body = params.gear.wheel_mass, params.landing.mass
    (k, c), cross = model_of(config).strut.linearised(params), 1.0 / np.sqrt(m * body)
    k_t, c_t = params.tyre.vertical_stiffness, params.tyre.vertical_damping
    bound = oscillator_step_limit(
        np.maximum((k + k_t) / m + k * cross, k / body + k * cross),
        np.maximum((c + c_t) / m + c * cross, c / body + c * cross),
    )
    doubt = np.flatnonzero(~unstable & (dt > 0.5 * bound))
    if doubt.size:
        radius = gear_step_radius(_rows(params, doubt), config, dt[doubt])
        unstable[doubt] = radius > 1.0 + SLACK
    return unstable


def mechanical_step_limit(params: Params, config: Config) -> np.ndarray:
    """Largest stable numerics.dt [s] of each row: bisection on the gear step's spectral radius,
    and the sidewall limit."""
    n = np.shape(params.landing.speed)[0]
    low, high = np.zeros(n), np.full(n, config.dt)

    def stable(step):
        return gear_step_radius(params, config, step) <= 1.0 + SLACK

    for _ in range(60):  # an unstable high end for every row
        grow = stable(high)
        if not grow.any():
            break
        low, high = np.where(grow, high, low), np.where(grow, 2.0 * high, high)
    for _ in range(50):
        mid = 0.5 * (low + high)
        ok = stable(mid)
        low, high = np.where(ok, mid, low), np.where(ok, high, mid)
    return np.minimum(low, mode_step_limit(params, config))


def unstable(params: Params, config: Config) -> np.ndarray:
    """Boolean mask of the rows whose thermal or mechanical step exceeds its explicit stability
    limit (:func:`thermal_step_limit`, :func:`mechanically_unstable`)."""
    too_long = config.dt_thermal > thermal_step_limit(params, config) * (1 + 1e-12)
    return too_long | mechanically_unstable(params, config)
