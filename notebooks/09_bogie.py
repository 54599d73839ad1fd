# ---
# jupyter:
#   jupytext:
#     formats: py:percent
#     text_representation:
#       extension: .py
#       format_name: percent
# ---

# %% [markdown]
# # A bogie whose rear axle lands first
#
# Which of a bogie's tyres is the hotter, the rear one that lands first or the front one, and
# what does the minimum pre-spin become if the criterion is the hottest wheel of the gear? The
# 747-400's two-axle trucks land tilted 8° (an estimate), so the rear axle touches first and the
# beam rotates towards level before the front axle lands (docs/model.md §20).
# `gear.bogie_model = on` gives each axle its own row.

# %%
from _setup import FIGURES, NUMERICS, SMALL

import touchdown as td
from touchdown.interfaces import plot

BOGIE = {"gear.bogie_model": "on"}
shown = ["axle", "peak_temp_c", "wear_g", "skid_time_s", "contact_time_s", "peak_load_n",
         "friction_energy_j", "status"]  # fmt: skip
nominal = td.simulate([BOGIE, {}], overrides=NUMERICS)
nominal["gear"] = ["bogie", "bogie", "one axle"]
print(nominal[["gear", *shown]].round(4).to_string())

# %% [markdown]
# Over the sink rates of the fleet's envelope, each axle's peak beside the one-axle wheel's.

# %%
sinks = [1.0, 2.5, 3.5] if SMALL else [0.5, 1.0, 1.5, 2.0, 2.5, 3.0, 3.5]
rows = [{**BOGIE, "sink_rate": s} for s in sinks] + [{"sink_rate": s} for s in sinks]
over_sink = td.simulate(rows, overrides=NUMERICS)
over_sink["gear"] = ["bogie"] * 2 * len(sinks) + ["one axle"] * len(sinks)
print(over_sink[["gear", "sink_rate", *shown]].round(4).to_string())

# %%
history = td.simulate_history([BOGIE], overrides=NUMERICS)
plt = plot._pyplot()
fig, axes = plt.subplots(1, 3, figsize=(15, 4))
for series, name in zip(history, ("front axle", "rear axle"), strict=True):
    axes[0].plot(series["time_s"], series["load_n"] / 1e3, label=name)
    axes[1].plot(series["time_s"], series["reported_temp_c"].max(axis=1), label=name)
axes[2].plot(history[0]["time_s"], history[0]["pitch_deg"], color="k")
axes[0].set_ylabel("tyre load [kN]")
axes[1].set_ylabel("hottest reported tread [°C]")
axes[2].set_ylabel("beam pitch [deg], front up")
for ax in axes:
    ax.set_xlabel("time since the rear axle's contact [s]")
    ax.grid(alpha=0.3)
axes[0].legend()
fig.tight_layout()
plot.save(fig, FIGURES / "09_bogie_history")

fig, ax = plt.subplots(figsize=(6, 4))
for (gear, axle), part in over_sink.groupby(["gear", "axle"], sort=False):
    label = "one axle" if gear == "one axle" else ("front" if axle == 1 else "rear") + " axle"
    ax.plot(part["sink_rate"], part["peak_temp_c"], marker="o", label=label)
ax.set_xlabel(plot.label("sink_rate"))
ax.set_ylabel(plot.label("peak_temp_c"))
ax.grid(alpha=0.3)
ax.legend()
fig.tight_layout()
plot.save(fig, FIGURES / "09_bogie_sink")

# %% [markdown]
# The tilt and the trimmer are estimates (docs/model.md §20): the nominal landing's front and
# rear peaks over the pitch at touchdown and a trimmer up to a hundred times stiffer.

# %%
k_pitch = td.build_table([BOGIE])["gear.pitch_stiffness"].iloc[0]
variants = [(p, f) for p in (4.0, 8.0, 12.0) for f in (1.0, 10.0, 100.0)]
rows = [{**BOGIE, "gear.bogie_pitch": p, "gear.pitch_stiffness": f * k_pitch}
        for p, f in variants]  # fmt: skip
spread = td.simulate(rows, overrides=NUMERICS)
spread["trimmer_x"] = [f for _, f in variants for _ in (1, 2)]
print(spread[["gear.bogie_pitch", "trimmer_x", "axle", "peak_temp_c", "wear_g", "skid_time_s",
              "contact_time_s"]].round(4).to_string())  # fmt: skip

# %% [markdown]
# The minimum pre-spin on the FE-equivalent wheel, whose nominal landing is hot (docs/prespin.md):
# per axle, the gear's (its hottest wheel's criterion) beside the one-axle wheel's.

# %%
speeds = [75.6] if SMALL else [65.0, 75.6, 85.0]
rows = [{**BOGIE, "speed": v} for v in speeds] + [{"speed": v} for v in speeds]
needed = td.min_prespin(rows, preset="b747-400-fe", overrides=NUMERICS)
needed["gear"] = ["bogie"] * 2 * len(speeds) + ["one axle"] * len(speeds)
print(needed[["gear", "speed", "axle", "min_prespin", "gear_min_prespin", "peak_temp_at_min_c",
              "status"]].round(4).to_string())  # fmt: skip
