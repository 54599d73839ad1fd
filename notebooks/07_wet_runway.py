# ---
# jupyter:
#   jupytext:
#     formats: py:percent
#     text_representation:
#       extension: .py
#       format_name: percent
# ---

# %% [markdown]
# # A wet or flooded runway
#
# How much cooler is the nominal 747-400 touchdown on a wet runway, and at what speed and water
# depth does the spin-up slow down or fail? Water lowers the friction (14 CFR 25.109(c)), lifts
# the tyre off the runway on standing water (Horne's dynamic hydroplaning) and cools the tread
# (docs/model.md §18).

# %%
import numpy as np
import pandas as pd
from _setup import FIGURES, NUMERICS, SMALL

import touchdown as td
from touchdown.execution.sweep import default_spec_path
from touchdown.interfaces import plot

SHOWN = ["status", "peak_temp_c", "skid_time_s", "wear_g", "friction_energy_j",
         "convection_loss_j", "hydroplaning_time_s", "simulated_time_s"]  # fmt: skip
settings = {**NUMERICS, "numerics.t_max": 2.0 if SMALL else 4.0}
depths = {"dry": 0.0, "damp": 1e-4, "wet": 0.002, "standing 4.5 mm": 0.0045, "flooded": 0.01}
nominal = td.simulate([{"water_depth": d} for d in depths.values()], overrides=settings)
nominal.index = list(depths)
print(nominal[SHOWN].round(3).to_string())

# %% [markdown]
# The cooling apart from the friction: the same wet landings with the film's heat transfer set
# to the air's (`thermal.h_water` = `thermal.h_air`).

# %%
no_film = td.simulate([{"water_depth": d} for d in depths.values()],
                      overrides={**settings, "thermal.h_water": 50.0})  # fmt: skip
no_film.index = list(depths)
print(no_film[["peak_temp_c", "skid_time_s", "convection_loss_j"]].round(3).to_string())

# %% [markdown]
# Over ground speed: `sweeps/wet.toml` (dry, damp 0.1 mm, wet 2 mm, flooded 10 mm).

# %%
spec = td.load_spec(default_spec_path("wet"))
design = spec.design()
if SMALL:
    design = design[design["speed"].isin([40.0, 65.0, 90.0])]
speeds = td.simulate(design.drop(columns="case"), overrides={**spec.fixed, **settings})
speeds["case"] = design["case"].to_numpy()
plt = plot._pyplot()
fig, axes = plt.subplots(1, 3, figsize=(15, 4))
for case, part in speeds.groupby("case", sort=False):
    for ax, metric in zip(axes, ["peak_temp_c", "skid_time_s", "wear_g"], strict=True):
        ax.plot(part["speed"], part[metric], marker="o", label=case)
for ax, metric in zip(axes, ["peak_temp_c", "skid_time_s", "wear_g"], strict=True):
    ax.set_xlabel(plot.label("speed"))
    ax.set_ylabel(plot.label(metric))
    ax.grid(alpha=0.3)
axes[0].legend()
fig.tight_layout()
plot.save(fig, FIGURES / "07_wet_speed")
print(speeds.groupby("case", sort=False)["status"].value_counts().to_string())
for metric in ("peak_temp_c", "skid_time_s"):
    print(speeds.pivot_table(index="case", columns="speed", values=metric, sort=False).round(3))

# %% [markdown]
# Where the spin-up slows and where it fails: speed × depth, with the film's residual traction
# (`friction.hydroplaning_mu` 0.05, AC 25-32) and without it (0: no traction while the water
# carries the whole load).

# %%
grid_speeds = np.linspace(40.0, 90.0, 3 if SMALL else 11)
full_depths = [0.0, 0.001, 0.002, 0.003, 0.0035, 0.004, 0.0045, 0.005, 0.006, 0.01]
grid_depths = np.array([0.0, 0.002, 0.004, 0.006, 0.01] if SMALL else full_depths)
rows = pd.DataFrame([{"speed": v, "water_depth": d} for d in grid_depths for v in grid_speeds])
maps = {}
for floor in (0.05, 0.0):
    maps[floor] = td.simulate(rows, overrides={**settings, "friction.hydroplaning_mu": floor})
fig, axes = plt.subplots(1, 2, figsize=(12, 4.2))
for ax, floor in zip(axes, maps, strict=True):
    frame = maps[floor]
    skid = frame["skid_time_s"].where(frame["status"] == "ok")
    grid = skid.to_numpy().reshape(len(grid_depths), len(grid_speeds))
    mesh = ax.pcolormesh(grid_speeds, 1e3 * grid_depths, grid, shading="nearest", cmap="viridis")
    fig.colorbar(mesh, ax=ax, label="skid time [s]")
    failed = (frame["status"] != "ok").to_numpy().reshape(grid.shape)
    ys, xs = np.nonzero(failed)
    ax.scatter(grid_speeds[xs], 1e3 * grid_depths[ys], marker="x", color="tab:red",
               label="not spun up by t_max")  # fmt: skip
    ax.set_xlabel(plot.label("speed"))
    ax.set_ylabel("water depth [mm]")
    ax.set_title(f"friction.hydroplaning_mu = {floor:g}")
    if failed.any():
        ax.legend(loc="upper left")
fig.tight_layout()
plot.save(fig, FIGURES / "07_wet_spin_up_map")
for floor, frame in maps.items():
    print(f"floor {floor:g}:", frame["status"].value_counts().to_dict())
    failed = frame[frame["status"] != "ok"]
    if len(failed):
        print("  not spun up from", failed.groupby("water_depth")["speed"].min().to_dict())

# %% [markdown]
# Reading: on a wet runway the tread stays far cooler than on a dry one, though the wheel takes
# longer to spin up: the friction that heats it is a quarter of the dry one, the same friction
# work (the spin-up's kinetic energy) is spread over a longer skid and more of the tread, and the
# film cools the tread outside the patch. The wear follows the friction work and hardly changes.
# On standing water the spin-up slows further as the lift grows with speed and depth, and
# without the film's residual traction a wheel landing above its spin-up hydroplaning speed
# (7.7 √p kt, 58 m/s at 215 psi) does not spin up at all: then pre-spin decides whether the
# wheel turns, not how hot it gets.
