# ---
# jupyter:
#   jupytext:
#     formats: py:percent
#     text_representation:
#       extension: .py
#       format_name: percent
# ---

# %% [markdown]
# # The minimum pre-spin
#
# The headline question: how fast must the wheel turn before touchdown so that the peak tread
# temperature stays at or below 200 °C? Two wheels: the physical 747-400 wheel (the default),
# and the thesis's FE wheel (`b747-400-fe`: three times heavier in spin, its own footprint). Two
# assumptions: the whole wheel keeps its pre-spin, or only the rim is spun and shares its
# momentum with a tread at rest (the FE model's).

# %%
import numpy as np
from _setup import FIGURES, NUMERICS, SMALL

import touchdown as td
from touchdown.execution.sweep import default_spec_path
from touchdown.interfaces import plot

speeds = np.linspace(55.0, 95.0, 3 if SMALL else 9)
sinks = np.linspace(0.5, 5.0, 3 if SMALL else 10)
rows = [{"speed": float(v), "sink_rate": float(s)} for s in sinks for v in speeds]
modes = ("whole", "rim_only")
# light landings still skid at the default 0.2 s, where their peak is not yet final: run to 0.3 s
# as the shipped map does (docs/prespin.md, status not_settled)
settled = {**NUMERICS, "numerics.t_end": 0.3}
physical = td.min_prespin(rows, t_crit=200.0, overrides=settled)
print("physical wheel:", physical["status"].value_counts().to_dict())
prespin = td.min_prespin(rows, t_crit=200.0, prespin_modes=modes, preset="b747-400-fe",
                         overrides=settled)  # fmt: skip
print(prespin.groupby("tyre.prespin_mode")["status"].value_counts())

# %%
figure, left_out = plot.prespin_figure(prespin)
plot.save(figure, FIGURES / "03_min_prespin_map")
print("unreachable or failed, left out:", left_out)

# %% [markdown]
# One pre-spin for a whole landing population, so that at most 1 % of the landings exceed
# 200 °C (robust design with optax).

# %%
population = td.load_spec(default_spec_path("monte_carlo"))
landings = population.design().to_dict("records")
size = 24 if SMALL else 256
design = td.design_prespin(
    landings[:size],
    t_crit=200.0,
    target=0.1 if SMALL else 0.01,
    check=landings[1000 : 1000 + 4 * size],
    curve_points=5 if SMALL else 16,  # 0.1 apart over [0, 1.5]
    preset="b747-400-fe",
    overrides={**population.fixed, **NUMERICS},  # its t_end: a peak is final once settled
)
print(
    f"setting {design['setting']:.3f}: exceedance {design['exceedance']:.2%} on the population, "
    f"{design['check_exceedance']:.2%} on a fresh sample"
)
figure = plot.tradeoff_figure(design["curve"], design["setting"], design["target"])
plot.save(figure, FIGURES / "03_robust_design_tradeoff")

# %% [markdown]
# Reading: the physical wheel is safe without pre-spin everywhere (its friction work is a third
# of the FE wheel's, and the runway takes part of the heat). The FE wheel spun whole needs up to
# about a third of the ground speed; with only the rim spun it takes several times more, and the
# fast, hard landings need the rim over-spun (p > 1; the solver looks up to p_max = 1.5). The
# thesis's "50 % is enough" is the FE wheel's rim-only answer for the nominal landing.
