# ---
# jupyter:
#   jupytext:
#     formats: py:percent
#     text_representation:
#       extension: .py
#       format_name: percent
# ---

# %% [markdown]
# # Spinning the wheel before touchdown: a Savonius rotor on the rim
#
# The minimum pre-spin (notebook 03) says how fast the wheel must turn at touchdown. Here: what
# drag rotor on the rim spins it that fast during the approach (45 s from gear extension at
# 80.7 m/s air speed), and whether the touchdown with that rotor really stays below 200 °C.
# Equations and coefficient sources: `docs/approach.md`.

# %%
import numpy as np
import pandas as pd
from _setup import FIGURES, NUMERICS, SMALL

import touchdown as td
from touchdown.interfaces import plot
from touchdown.physics import turbine
from touchdown.studies import approach

configurations = {
    "2 blades": {},
    "3 blades": {"turbine.blades": 3},
    "2 blades, 2 stages": {"turbine.stages": 2},
    "2 blades, shield": {"turbine.shield": 1},
}
tsr = np.linspace(0.0, 1.8, 91)
curves = []
for name, design in configurations.items():
    batch = td.params_batch(td.build_table([design]), np.float32)
    omega = tsr * 80.7 / (0.5 * float(batch.turbine.diameter[0]))
    out = turbine.turbine_output(batch, 80.7, omega)
    curves.append(pd.DataFrame({"configuration": name, "tsr": tsr, "cp": np.asarray(out["cp"])}))
curves = pd.concat(curves, ignore_index=True)
print(curves.loc[curves.groupby("configuration")["cp"].idxmax()].to_string(index=False))

# %% [markdown]
# The rotor height that reaches the rim-only minimum pre-spin of the nominal landing in 45 s, per
# configuration, and the approach of the sized 2-blade rotor: for the FE-equivalent wheel
# (`b747-400-fe`), since the physical wheel needs no pre-spin at the nominal landing
# (`docs/prespin.md`).

# %%
FE = "b747-400-fe"
landing = approach.turbine_for_landing(
    [dict(design) for design in configurations.values()], preset=FE, overrides=NUMERICS
)
landing.insert(0, "configuration", list(configurations))
columns = ["configuration", "min_prespin", "target_omega_rad_s", "height_m",
           "spin_torque_n_m", "peak_temp_c", "status"]  # fmt: skip
print(landing[columns].to_string(index=False))
# the sized 2-blade rotor against a half and a 1.5 times taller one: only the sized one arrives
sized_height = float(landing["height_m"].iloc[0])
scales = (0.5, 1.0, 1.5)
history = approach.turbine_history([{"turbine.height": k * sized_height} for k in scales],
                                   preset=FE)  # fmt: skip
labels = [f"2 blades, h = {k * sized_height:.2f} m" for k in scales]
figure = plot.turbine_figure(curves, history, labels, float(landing["target_omega_rad_s"].iloc[0]))
plot.save(figure, FIGURES / "05_turbine")

# %% [markdown]
# Sizing over air speeds and time budgets: a faster approach or a longer time with the gear down
# shrinks the rotor.

# %%
speeds = [65.0, 80.7] if SMALL else [60.0, 70.0, 80.7, 90.0, 100.0]
budgets = [30.0, 45.0] if SMALL else [20.0, 30.0, 45.0, 60.0]
grid = [{"approach.air_speed": u, "approach.time": t} for t in budgets for u in speeds]
target = float(landing["target_omega_rad_s"].iloc[0])
heights = approach.size_turbine(grid, target_omega=target, preset=FE)
# NaN: taller than the 2 m the sizer considers (status unreachable)
print(heights.pivot(index="approach.time", columns="approach.air_speed", values="height_m"))
