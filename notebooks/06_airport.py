# ---
# jupyter:
#   jupytext:
#     formats: py:percent
#     text_representation:
#       extension: .py
#       format_name: percent
# ---

# %% [markdown]
# # An airport's rubber: the touchdown deposit of a traffic mix, with and without pre-spin
#
# How much tread rubber do an airport's landings leave on the runway at touchdown in a year, and
# how much would pre-spinning the wheels save? The traffic mix below is an editable example (a
# mid-size hub's daily landings per type, not a real airport's). Each type lands a Monte-Carlo
# population of touchdowns on its own wheel (docs/model.md §17), every main wheel counted
# (`per_aircraft`), and the calibration's uncertainty gives the range (docs/model.md §11).

# %%
import numpy as np
import pandas as pd
from _setup import FIGURES, NUMERICS, SMALL

import touchdown as td
from touchdown.execution.uncertainty import crossed, distribution
from touchdown.interfaces import plot

#: landings per day per type (edit me): one runway end's share of a mid-size hub
TRAFFIC = pd.DataFrame(
    {
        "aircraft": ["a320-200", "b737-800", "e190", "atr72-600", "b787-9", "b777-300er",
                     "a380-800", "b747-400"],
        "landings_per_day": [90, 60, 25, 20, 12, 10, 4, 2],
    }
)  # fmt: skip
LANDINGS = 16 if SMALL else 200  # Monte-Carlo touchdowns per type
DRAWS = 4 if SMALL else 32  # parameter sets from the calibration's uncertainty
PRESPIN = {"none": 0.0, "full": 1.0}  # the tread's speed before contact over ground speed

# %% [markdown]
# The landing population: the assumptions of `sweeps/monte_carlo.toml` (sink rate lognormal,
# median 0.6 m/s, σ 0.5; ground speed normal around each type's nominal touchdown speed with
# the 3 / 75.6 relative spread of that file, truncated at ±14 %; runway 0–50 °C), the same draws
# for every type, so that the types differ by their wheels alone.

# %%
rng = np.random.default_rng(20261218)
population = pd.DataFrame(
    {
        "sink_rate": np.clip(0.6 * np.exp(0.5 * rng.standard_normal(LANDINGS)), 0.05, 5.0),
        "speed_ratio": np.clip(1 + 3 / 75.6 * rng.standard_normal(LANDINGS), 0.86, 1.14),
        "t_runway": rng.uniform(0.0, 50.0, LANDINGS),
    }
)
# the simulated time lets a light landing settle; a row still slipping runs again for longer
settings = {**NUMERICS, "numerics.t_end": 0.3}

# %% [markdown]
# Per type and pre-spin: the nominal rubber per landing (every main wheel), and the same under
# each of the calibration's parameter draws. A draw is one consistent set of the fitted physics
# (K_e drawn with its fit's covariance) and of each wheel's estimated hardware: the yearly total
# of a draw adds all types under that draw, and its 5-95 % range is over the draws.

# %%
rows = []
per_draw = {}  # (prespin label) -> grams a year under each draw
for plane, per_day in zip(TRAFFIC["aircraft"], TRAFFIC["landings_per_day"], strict=True):
    draws = distribution(aircraft=plane).draw(DRAWS)
    for label, prespin in PRESPIN.items():
        table = td.build_table(population.assign(prespin=prespin), aircraft=plane,
                               overrides=settings)  # fmt: skip
        nominal = td.simulate(table, per_aircraft=True)
        drawn = td.simulate(crossed(table, draws), per_aircraft=True)
        grams = drawn["aircraft_wear_g"].to_numpy().reshape(LANDINGS, DRAWS)
        year = 365 * per_day
        per_draw[label] = per_draw.get(label, 0.0) + year * np.nanmean(grams, axis=0)
        rows.append(
            {
                "aircraft": plane,
                "prespin": label,
                "landings_per_year": year,
                "g_per_landing": nominal["aircraft_wear_g"].mean(),
                "g_per_landing_q05": np.quantile(np.nanmean(grams, axis=0), 0.05),
                "g_per_landing_q95": np.quantile(np.nanmean(grams, axis=0), 0.95),
                "peak_temp_c_max": nominal["peak_temp_c"].max(),
                "ok": nominal["ok"].mean(),
                "kg_per_year": year * nominal["aircraft_wear_g"].mean() / 1000,
            }
        )
deposit = pd.DataFrame(rows)
print(deposit.round(2).to_string(index=False))

# %% [markdown]
# The yearly touchdown deposit of the mix, and what full pre-spin would save:

# %%
for label in PRESPIN:
    total = deposit.loc[deposit["prespin"] == label, "kg_per_year"].sum()
    low, high = np.quantile(per_draw[label], [0.05, 0.95]) / 1000
    print(f"pre-spin {label}: {total:,.0f} kg a year ({low:,.0f}-{high:,.0f} kg, 5-95 %)")
saved = 1 - per_draw["full"] / per_draw["none"]
print(f"full pre-spin removes {np.median(saved):.0%} of it "
      f"({np.quantile(saved, 0.05):.0%}-{np.quantile(saved, 0.95):.0%})")  # fmt: skip

# %% [markdown]
# Sanity ranges, not fitting targets: a whole A320 tyre loses 78-230 g per landing over its
# life, braking, turning and taxiing included, so the touchdown share of one tyre must lie below
# it; and the rubber-removal schedule of FAA AC 150/5320-12C (ICAO's Airport Services Manual
# gives the same table) is set by the daily turbojet landings per runway end.

# %%
a320 = deposit[(deposit["aircraft"] == "a320-200") & (deposit["prespin"] == "none")].iloc[0]
per_tyre = a320["g_per_landing"] / 4
print(f"A320 touchdown wear per tyre: {per_tyre:.1f} g per landing (whole-life loss: 78-230 g)")
assert per_tyre < 78, "touchdown wear above a tyre's whole-life loss per landing"

#: AC 150/5320-12C: daily landings per runway end (at most) -> minimum rubber-removal interval
REMOVAL = [(15, "every 2 years"), (30, "every year"), (90, "every 6 months"),
           (150, "every 4 months"), (210, "every 3 months"),
           (np.inf, "every 2 months")]  # fmt: skip
daily = int(TRAFFIC["landings_per_day"].sum())
schedule = next(text for limit, text in REMOVAL if daily <= limit)
print(f"{daily} turbojet and turboprop landings a day on this runway end: rubber removal "
      f"{schedule} (AC 150/5320-12C; the turboprops counted too)")  # fmt: skip

# %%
shares = deposit.pivot(index="aircraft", columns="prespin", values="kg_per_year")
shares = shares.loc[TRAFFIC["aircraft"]]
pyplot = plot._pyplot()
figure, ax = pyplot.subplots(figsize=(7, 3.6))
positions = np.arange(len(shares))
ax.bar(positions - 0.2, shares["none"], 0.4, label="no pre-spin")
ax.bar(positions + 0.2, shares["full"], 0.4, label="full pre-spin")
ax.set_xticks(positions, shares.index, rotation=30, ha="right")
ax.set_ylabel("touchdown rubber deposit [kg/year]")
ax.set_title(f"{daily} landings a day (the example mix), physical wheels, fitted physics")
ax.legend()
figure.tight_layout()
plot.save(figure, FIGURES / "06_airport_deposit")
