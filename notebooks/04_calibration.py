# ---
# jupyter:
#   jupytext:
#     formats: py:percent
#     text_representation:
#       extension: .py
#       format_name: percent
# ---

# %% [markdown]
# # Calibration: reference sets, one physics, intervals
#
# Three reference sets of the 747-400 main wheel (`touchdown/data/reference_sets.csv`): the
# thesis's FE touchdowns and its FE slide, and a measured slide. The rubber, heat and wear
# physics is shared; each set has its own set-up (the FE model's wheel and heat share) and its
# own way of reporting a temperature. How does every set compare on its own preset, and how
# sure are the answers?

# %%
from _setup import FIGURES, NUMERICS, SMALL

import touchdown as td
from touchdown.interfaces import plot

table = td.validate(overrides=NUMERICS, uncertainty=8 if SMALL else 64)
columns = ["group", "case", "preset", "peak_temp_c_ref", "peak_temp_c_model",
           "peak_temp_c_model_q05", "peak_temp_c_model_q95", "peak_temp_c_band"]  # fmt: skip
print(table[columns].to_string(index=False))

# %% [markdown]
# The joint fit, re-run from the shipped values (`docs/validation.md` gives the command that
# wrote them): the FE set's own wheel and footprint (`NAME@fe`) and the shared Archard
# coefficient, on the physical preset, each FE row with its set-up columns.

# %%
fe = td.build_table([{}], preset="b747-400-fe").iloc[0]
fitted = ["tyre.inertia@fe", "tyre.rim_inertia_fraction@fe", "thermal.report_depth@fe",
          "thermal.report_length@fe", "wear.archard_k"]  # fmt: skip
fit = td.calibrate(
    None,
    fitted,
    start={label: float(fe[label.split("@")[0]]) for label in fitted},
    preset="default",
    band_weight=30.0,
    overrides=NUMERICS,
    max_iter=3 if SMALL else 20,
)
print(fit.values, "loss", round(fit.loss, 4))
print("\n".join(fit.uncertainty.lines()))

# %%
import matplotlib.pyplot as plt  # noqa: E402  (after touchdown.interfaces.plot chose the Agg backend)

figure, ax = plt.subplots(figsize=(6, 4))
# relative to the first loss: re-run from the shipped values, the fit moves it in its 7th digit
start = fit.trace[0]["loss"]
ax.plot([t["iteration"] for t in fit.trace], [t["loss"] / start - 1.0 for t in fit.trace],
        marker="o")  # fmt: skip
ax.set_xlabel("L-BFGS iteration [-]")
ax.set_ylabel(f"loss change from its start ({start:.4f}) [-]")
ax.grid(alpha=0.3)
plot.save(figure, FIGURES / "04_calibration_loss")

# %% [markdown]
# Reading: on their own presets the FE touchdowns and slide sit inside their bands; the
# measured slide, its rubber decomposing as its set-up says, sits 13 % of its rise below the
# measurement (10 % with the decomposition off). The FE rows' intervals are wide and skewed
# upwards: four temperatures fix the FE footprint's depth and length only together. The measured
# slide's interval is narrow: of the default preset's uncertain values only the footprint's
# shape and the decomposition's kinetics enter a locked slide's temperature (the wheel's inertia
# and K_e do not).
