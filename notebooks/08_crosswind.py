# ---
# jupyter:
#   jupytext:
#     formats: py:percent
#     text_representation:
#       extension: .py
#       format_name: percent
# ---

# %% [markdown]
# # A crabbed touchdown in crosswind
#
# How much does a 5° or 10° crab add to the peak tread temperature and to the rubber lost? The
# ground slides across the wheel at v sin β while the wheel spins up to v cos β; the side force
# follows the friction circle while the tread slides and the brush model once it rolls
# (docs/model.md §19). The crab is held over the simulated time, or decays with a de-crab.

# %%
from _setup import FIGURES, NUMERICS, SMALL

import touchdown as td
from touchdown.interfaces import plot

angles = [0.0, 5.0, 10.0] if SMALL else [0.0, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0, 10.0]
decrab = {"held": 0.0, "de-crab 0.5 s": 2.0, "de-crab 0.1 s": 10.0}
rows = [{"crab_angle": a, "decrab_rate": r} for r in decrab.values() for a in angles]
out = td.simulate(rows, overrides=NUMERICS)
out["crab"] = [label for label in decrab for _ in angles]
shown = ["crab", "crab_angle", "status", "peak_temp_c", "wear_g", "friction_energy_j",
         "lateral_friction_energy_j", "peak_side_force_n", "skid_time_s"]  # fmt: skip
print(out[shown].round(3).to_string())

# %%
plt = plot._pyplot()
fig, axes = plt.subplots(1, 3, figsize=(15, 4))
metrics = ["peak_temp_c", "wear_g", "peak_side_force_n"]
for label, part in out.groupby("crab", sort=False):
    for ax, metric in zip(axes, metrics, strict=True):
        ax.plot(part["crab_angle"], part[metric], marker="o", label=label)
for ax, metric in zip(axes, metrics, strict=True):
    ax.set_xlabel(plot.label("crab_angle"))
    ax.set_ylabel(plot.label(metric))
    ax.grid(alpha=0.3)
axes[0].legend()
fig.tight_layout()
plot.save(fig, FIGURES / "08_crab")

# %% [markdown]
# Reading: at contact the sliding heat rate is μ F v whatever the crab; as the wheel spins up the
# slip speed falls towards v sin β instead of 0. Once the wheel rolls, the side force is carried
# by the tread's deflection and its work F_y v sin β heats the whole circumference, not one spot:
# the peak hardly moves, and the rubber lost grows with the lateral slide as long as the crab
# lasts.
