# ---
# jupyter:
#   jupytext:
#     formats: py:percent
#     text_representation:
#       extension: .py
#       format_name: percent
# ---

# %% [markdown]
# # One landing: static against pre-spun
#
# A Boeing 747-400 main wheel touches down at 75.6 m/s and 2.5 m/s sink rate. Still, its tread
# skids on the runway until friction has spun it up; pre-spun, it skids less. What do the load,
# the wheel speed, the slip, the heat flux and the wear look like over the first 0.2 s, and where
# on the tread does it get hot?

# %%
from _setup import FIGURES, NUMERICS

import touchdown as td
from touchdown.interfaces import plot

rows = [{"prespin": 0.0}, {"prespin": 0.5}]
histories = td.simulate_history(rows, overrides=NUMERICS)
metrics = td.simulate(rows, overrides=NUMERICS)
print(metrics[["prespin", "peak_temp_c", "wear_g", "skid_time_s", "max_omega_rad_s", "status"]])

# %%
figure = plot.landing_figure(histories, ["static", "pre-spun 50 %"])
plot.save(figure, FIGURES / "01_landing_time_series")

# %%
figure = plot.tread_figure(histories[0], "static wheel")
plot.save(figure, FIGURES / "01_tread_static")
figure = plot.tread_figure(histories[1], "pre-spun 50 % (whole wheel)")
plot.save(figure, FIGURES / "01_tread_prespun")

# %% [markdown]
# Reading: the static tread skids in full for a few hundredths of a second; the same few columns
# stay under the patch and take the heat (the hot band in the tread map). Pre-spun, the skid is
# shorter and the heat is spread round the tread, so the peak reported temperature and the wear
# fall. The default preset is the physical wheel pre-spun whole: its tread starts at half the
# ground speed. With `preset="b747-400-fe"` (the thesis's FE wheel, three times heavier in spin,
# rim-only pre-spin) the tread starts at rest even then and gets far hotter (`docs/prespin.md`).
