"""The tread rubber's decomposition (docs/model.md §22): the option
``thermal.decomposition_model``.

``off``: the rubber only heats. ``arrhenius``: each cell of the top :data:`REACTING_DEPTH` of the
tread holds the remaining fraction a_i of two parallel first-order steps (i = 1: the oils with
the natural rubber; 2: the SBR/BR), each decomposing at k_i = A_i exp(-E_i / (R T)) and taking
its mass share s_i of the compound; the rest (carbon black, ash) stays. Over a thermal step, at
the cell's mean temperature of the step, a_i falls by exp(-k_i dt) (exact for a held
temperature: no step limit, however fast the reaction), the decomposed mass
rho dz sum_i s_i (a_i - a_i') leaves as smoke and deposit, and its heat of decomposition Delta_h
comes out of the cell: the cell's temperature falls by Delta_h sum_i s_i Delta a_i / c. The cell
keeps its thickness and properties (a remaining-mass fraction, not a receding surface:
docs/model.md §22 says why and what that leaves out).
"""

from __future__ import annotations

import math
from typing import Any

import jax.numpy as jnp
import numpy as np

from touchdown.core.params import Params
from touchdown.physics._component import component, summary
from touchdown.physics.thermal import depth_cells

#: the gas constant [J/(mol K)]
GAS_CONSTANT = 8.314462618
#: the cells whose top lies above this depth [m] react: deeper, a touchdown's heat does not
#: decompose rubber (0.5 mm moves the decomposed mass by under 1e-5, docs/model.md §22), and each
#: reacting cell costs two exponentials a step
REACTING_DEPTH = 0.15e-3


@summary
class Remaining:
    """The decomposing cells' state and the decomposition's totals."""

    fraction: Any  # remaining a_i of each step, (2, n_cells, n_theta) [-]
    decomposed: Any  # mass decomposed [kg]
    decomposition_heat: Any  # heat it absorbed [J]


@component("thermal.decomposition_model", "off")
class NoDecomposition:
    """Rubber that only heats."""

    def initial(self, n_theta: int, zero):
        """The option's part of the scan's state: none."""
        return None

    def react(self, remaining, start, temperature, cells, params: Params, dt, column_area):
        """(new temperature [degC], new state) after a thermal step ``dt`` [s] that took the
        field from ``start`` to ``temperature``: unchanged."""
        return temperature, None

    def decomposed(self, remaining, zero):
        """Mass decomposed [kg]."""
        return zero

    def decomposition_heat(self, remaining, zero):
        """Heat absorbed [J]."""
        return zero

    def depth(self, remaining, cells, params: Params, zero):
        """The deepest decomposed depth of any column, the cells' lost shares summed [m]."""
        return zero


@component("thermal.decomposition_model", "arrhenius")
class ArrheniusDecomposition:
    """Two parallel first-order steps in the top cells."""

    cells: int = 1  # the reacting cells

    @classmethod
    def of(cls, config):
        dz = depth_cells(config.n_z, config.depth, config.dz0)
        tops = np.concatenate([[0.0], np.cumsum(dz)[:-1]])
        return cls(int(np.sum(tops < REACTING_DEPTH)))

    def initial(self, n_theta: int, zero):
        ones = jnp.ones((2, self.cells, n_theta), dtype=jnp.result_type(zero))
        return Remaining(ones, zero, zero)

    def _steps(self, params: Params):
        th = params.thermal
        energy = jnp.stack([th.decomposition_energy_1, th.decomposition_energy_2])
        log_rate = jnp.stack([th.decomposition_log10_rate_1, th.decomposition_log10_rate_2])
        share = jnp.stack([th.decomposition_share_1, th.decomposition_share_2])
        return energy[:, None, None], log_rate[:, None, None], share[:, None, None]

    def react(self, remaining: Remaining, start, temperature, cells, params: Params, dt,
              column_area):  # fmt: skip
        th = params.thermal
        energy, log_rate, share = self._steps(params)
        # the rate at the step's mean temperature: at its end temperature the heating surface
        # cell over-reacted by an error first order in the step (docs/model.md §22)
        kelvin = 0.5 * (start[: self.cells] + temperature[: self.cells]) + 273.15
        # k dt = exp(ln(10) log10 A - E / (R T)) dt: two exponentials per step and cell
        exponent = math.log(10.0) * log_rate - energy / (GAS_CONSTANT * kelvin[None])
        fraction = remaining.fraction * jnp.exp(-jnp.exp(exponent) * dt)
        lost = jnp.sum(share * (remaining.fraction - fraction), axis=0)  # of the compound [-]
        cooling = th.decomposition_heat * lost / th.tread_specific_heat
        # padded onto the reacting rows, not written into a new field: the subtraction fuses
        # with the next pass over the field (x - 0 is x: the rows below are unchanged)
        below = temperature.shape[0] - self.cells
        temperature = temperature - jnp.pad(cooling, ((0, below), (0, 0)))
        mass = column_area * th.tread_density * jnp.sum(cells[: self.cells, None] * lost)
        return temperature, Remaining(
            fraction,
            remaining.decomposed + mass,
            remaining.decomposition_heat + th.decomposition_heat * mass,
        )

    def decomposed(self, remaining: Remaining, zero):
        return remaining.decomposed

    def decomposition_heat(self, remaining: Remaining, zero):
        return remaining.decomposition_heat

    def depth(self, remaining: Remaining, cells, params: Params, zero):
        _, _, share = self._steps(params)
        lost = jnp.sum(share * (1.0 - remaining.fraction), axis=0)  # (n_cells, n_theta)
        return jnp.max(jnp.sum(cells[: self.cells, None] * lost, axis=0))
