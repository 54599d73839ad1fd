# ---
# jupyter:
#   jupytext:
#     formats: py:percent
#     text_representation:
#       extension: .py
#       format_name: percent
# ---

# %% [markdown]
# # The touchdown envelope
#
# How do the peak tread temperature and the wear vary over sink rate and speed, and where does
# the tread cross 200 °C? The embedded default sweep runs 4352 landings (sink rate × speed ×
# pre-spin); here we look at the static wheel, and at a Monte-Carlo landing population.

# %%
import tempfile
from pathlib import Path

from _setup import FIGURES, NUMERICS, SMALL

import touchdown as td
from touchdown.execution.sweep import default_spec_path
from touchdown.interfaces import plot

work = Path(tempfile.mkdtemp())
spec_text = f"""
name = "static_envelope"
[fixed]
prespin = 0.0
"numerics.t_end" = 0.3  # as the default sweep: light landings still skid at 0.2 s
{"".join(f'"{k}" = {v}' + chr(10) for k, v in NUMERICS.items())}
[axes.sink_rate]
range = [0.5, 5.0, {4 if SMALL else 10}]
[axes.speed]
range = [55.0, 95.0, {4 if SMALL else 9}]
"""
(work / "static.toml").write_text(spec_text)
manifest = td.run_sweep(td.load_spec(work / "static.toml"), work / "static", quiet=True)
print(manifest["rows"], "landings,", manifest["rows_per_s"], "rows/s")
envelope = td.read_dataset(work / "static")

# %%
figure, left_out = plot.map_figure(envelope, "speed", "sink_rate", ["peak_temp_c", "wear_g"])
plot.save(figure, FIGURES / "02_static_envelope")
print("left out:", left_out)

# %% [markdown]
# A landing population: `sweeps/monte_carlo.toml` (its description gives the sources of the
# distributions).

# %%
population = td.load_spec(default_spec_path("monte_carlo"))
rows = population.design().head(64 if SMALL else 2000)
landings = td.simulate(rows, overrides={**population.fixed, **NUMERICS})  # the file's t_end too
figure, dropped = plot.distribution_figure(landings, "peak_temp_c")
plot.save(figure, FIGURES / "02_population_peak_temperature")
print(f"{(landings['peak_temp_c'] > 200).mean():.1%} of the static landings exceed 200 °C")

# %% [markdown]
# Reading: the peak temperature of a static wheel rises with both speed and sink rate (more slip
# energy, a harder patch). The physical wheel (the default) stays below 200 °C over the whole
# envelope, and so does every landing of the population; the FE-equivalent wheel
# (`preset="b747-400-fe"`, three times heavier in spin) crosses it over most of the envelope
# (`docs/prespin.md`).
