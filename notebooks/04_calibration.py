# ---
# jupyter:
#   jupytext:
#     formats: py:percent
#     text_representation:
#       extension: .py
#       format_name: percent
# ---

# %% [markdown]
# # Calibration against the thesis's FE results
#
# Several parameters are not published (the wheel's inertia and its rim/tread split, the
# footprint of the reported temperature, the Archard coefficient). The three reference rows fix
# them. How well do the physical estimates and the calibrated preset match, and what does each
# unknown control?

# %%
from _setup import FIGURES, NUMERICS, SMALL

import touchdown as td
from touchdown import plot

for preset in ("b747-400", "b747-400-calibrated"):
    table = td.validate(preset=preset, overrides=NUMERICS)
    print(preset)
    print(table[["case", "peak_temp_c_ref", "peak_temp_c_model", "wear_g_ref", "wear_g_model"]])

# %% [markdown]
# A short fit from the physical estimates (the full fit and its residuals: `docs/validation.md`).

# %%
fit = td.calibrate(
    None,
    ["tyre.inertia", "thermal.report_depth", "wear.archard_k"],
    preset="b747-400",
    overrides={
        **NUMERICS,
        "tyre.wheel_model": "ring",
        "tyre.prespin_mode": "rim_only",
        "tyre.sidewall_damping": 1e5,
        "tyre.rim_inertia_fraction": 0.236,
        "thermal.report_length": 1.67,
    },
    max_iter=5 if SMALL else 40,
)
print(fit.values, "loss", round(fit.loss, 4))

# %%
import matplotlib.pyplot as plt  # noqa: E402  (after touchdown.plot chose the Agg backend)

figure, ax = plt.subplots(figsize=(6, 4))
ax.semilogy([t["iteration"] for t in fit.trace], [t["loss"] for t in fit.trace], marker="o")
ax.set_xlabel("L-BFGS iteration [-]")
ax.set_ylabel("loss: mean squared residual in target bands [-]")
ax.grid(alpha=0.3)
plot.save(figure, FIGURES / "04_calibration_loss")

# %% [markdown]
# Reading: the uncalibrated rigid wheel is far too cool for the pre-spun rows, which lost three
# quarters of their speed on contact in the FE model; the tread-ring wheel with rim-only pre-spin
# and a wheel about three times heavier in spin reproduce them (17 of 18 targets).
