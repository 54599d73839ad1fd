"""The aircraft library (docs/model.md §17): every aircraft lands, its numbers agree with the data
books where they are independent of the rules, the 747-400 is unchanged, bad files are refused."""

import json
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from helpers import FE, SMALL, SMALL_ARGS, SMALL_FIXED

import touchdown as td
from touchdown.core.errors import InputError
from touchdown.core.params import REGISTRY
from touchdown.execution import uncertainty
from touchdown.inputs import aircraft as library
from touchdown.inputs.design import unstable_rows
from touchdown.inputs.scenarios import group_variants
from touchdown.interfaces.cli import main

ROOT = Path(__file__).parents[1]
NAMES = library.names()


def test_the_library_holds_the_fleet_of_the_brief():
    assert set(NAMES) >= {"a320-200", "b737-800", "b777-300er", "a380-800", "b747-400", "b787-9",
                          "atr72-600", "e190"}  # fmt: skip
    for name in NAMES:
        plane = library.load(name)
        assert plane.sources, name  # every file cites what it took its data from
        assert abs(sum(g.load_share for g in plane.groups) - 1.0) < 1e-9


def test_every_envelope_passes_the_stability_checks():
    """The corners of each aircraft's envelope (speed 0.9-1.1 of its touchdown speed, its sink
    rates, pre-spin 0-1), every gear group, at the default resolution."""
    rows = []
    for name in NAMES:
        plane = library.load(name)
        for group in plane.groups:
            for ratio in (0.9, 1.1):
                for sink in plane.sink_rate:
                    for prespin in (0.0, 1.0):
                        rows.append({"aircraft": name, "gear_group": group.name,
                                     "speed_ratio": ratio, "sink_rate": sink,
                                     "prespin": prespin})  # fmt: skip
    table = td.build_table(rows)
    assert not unstable_rows(table).any()


@pytest.mark.slow
def test_every_nominal_landing_ends_ok_and_settled():
    """Each aircraft's nominal landing (its touchdown speed and mass, the default 2.5 m/s sink
    rate) rolls freely within the default 0.2 s, on the default physics: one batch."""
    out = td.simulate([{"aircraft": name} for name in NAMES], overrides=SMALL)
    assert list(out["status"]) == ["ok"] * len(NAMES), out[["aircraft", "status"]]
    assert (out["simulated_time_s"] == SMALL["numerics.t_end"]).all()  # settled, not extended
    assert (out["skid_time_s"] < 0.15).all()


@pytest.mark.slow
def test_friction_energy_is_half_inertia_delta_omega_squared_on_every_aircraft(small):
    """The spin-up theorem of tests/test_friction.py on each wheel's own inertia and radius, to
    that test's tolerance (a rigid rolling radius, no drive torque)."""
    rows = [{"aircraft": name, "prespin": 0.3, "tyre.radius_model": "rigid"} for name in NAMES]
    out = td.simulate(rows, overrides=small)
    table = td.build_table(rows, overrides=small)
    assert (out["status"] == "ok").all()
    omega0 = 0.3 * out["speed"] / table["tyre.radius"]
    expected = 0.5 * table["tyre.inertia"] * (out["final_omega_rad_s"] - omega0) ** 2
    np.testing.assert_allclose(out["friction_energy_j"], expected, rtol=5e-3)


def test_the_loaded_radius_agrees_with_the_data_books_static_loaded_radius():
    """Where a data book gives the static loaded radius at rated load, the model's R - F / k_t
    (its stiffness from the 35 % deflection rule, not from that radius) agrees within 3 %, what
    the standard's +1/-4 points of deflection allow. The 747-400 keeps the thesis's softer tyre
    (6.7 % below); the rule alone agrees for it too."""
    checked = []
    for name in NAMES:
        plane = library.load(name)
        book = plane.data.get("tyre.static_loaded_radius")
        if book is None:
            continue
        if "tyre.vertical_stiffness" in plane.parameters:  # the thesis's 747 stiffness
            assert library.static_loaded_radius(plane) / book - 1 == pytest.approx(-0.067,
                                                                                    abs=0.002)
            rule = library.derived(plane)
            model = rule["tyre.radius"] - plane.data["tyre.rated_load"] / rule[
                "tyre.vertical_stiffness"]  # fmt: skip
        else:
            model = library.static_loaded_radius(plane)
        assert abs(model / book - 1) < 0.03, (name, model, book)
        checked.append(name)
    assert len(checked) >= 6


#: the 747-400 on its two presets, float64, as the pre-library code (git 1564962) gave them,
#: re-recorded once when the thermal step changed (40 sub-steps with a trapezoidal runway
#: uptake) and the presets were refitted at it (K_e +0.09 %, the FE wheel's inertia +0.02 %;
#: the default preset's friction work is the same to the last digit, the mechanics do not read
#: the tread): td.simulate([{"prespin": 0.0}, {"prespin": 0.5, "sink_rate": 1.0}], preset=P, ...)
BEFORE = {
    "default": [(81.56798167197235, 11.16928683733646, 262077.78137159967),
                (30.764537429696734, 2.4086458000804734, 64996.40113718911)],
    FE: [(280.2175075658629, 58.2242660726419, 953854.0472329942),
         (187.03685775499753, 34.72705211997952, 680417.0163625382)],
}  # fmt: skip


@pytest.mark.slow
@pytest.mark.parametrize("preset", list(BEFORE))
def test_the_747_results_on_its_presets_are_unchanged_by_the_library(preset):
    """To 1e-9: the recording ran on one device, the suite on two (a split moves numbers by
    rounding alone)."""
    rows = [{"prespin": 0.0}, {"prespin": 0.5, "sink_rate": 1.0}]
    if preset == "default":  # the recording's wheel: 31.4 kg m^2, before its brake discs
        rows = [{**row, "tyre.inertia": 31.4} for row in rows]
    out = td.simulate(rows, preset=preset, precision="float64")
    got = out[["peak_temp_c", "wear_g", "friction_energy_j"]].to_numpy()
    np.testing.assert_allclose(got, np.asarray(BEFORE[preset]), rtol=1e-9)


def test_the_aircraft_gives_the_hardware_and_the_layers_above_win(tmp_path):
    """Aircraft < preset < parameter file < overrides < the row's column; speed_ratio scales
    the aircraft's touchdown speed; a row's aircraft and gear group pick their wheel."""
    a320 = library.hardware(library.load("a320-200"))
    table = td.build_table(
        [{}, {"aircraft": "b747-400"}, {"speed_ratio": 1.1}, {"tyre.inertia": 20.0}],
        aircraft="a320-200",
        overrides={"gear.strut_damping": 1e5},
    )
    assert list(table["aircraft"]) == ["a320-200", "b747-400", "a320-200", "a320-200"]
    assert table["mass"][0] == a320["mass"] and table["mass"][1] == 18484.0
    assert table["speed"][2] == pytest.approx(1.1 * a320["speed"])
    assert list(table["tyre.inertia"]) == [a320["tyre.inertia"], 33.4, a320["tyre.inertia"], 20.0]
    assert (table["gear.strut_damping"] == 1e5).all()
    a380 = td.build_table([{"aircraft": "a380-800"}, {"aircraft": "a380-800",
                                                      "gear_group": "wing"}])  # fmt: skip
    assert list(a380["gear_group"]) == ["body", "wing"]
    np.testing.assert_allclose(a380["mass"], [394000 * 0.6 / 12, 394000 * 0.4 / 8])
    # a layer's speed_ratio is every row's; an output read back (speed and its ratio) is taken
    every = td.build_table([{}, {"aircraft": "e190"}], overrides={"speed_ratio": 0.95})
    np.testing.assert_allclose(every["speed"], [0.95 * 75.6, 0.95 * (63.79 - 5.14444)])
    td.build_table(every[["aircraft", "speed", "speed_ratio"]])


@pytest.mark.slow
def test_per_aircraft_totals_add_every_gear_group(small):
    """The A380's totals: 12 body wheels and 8 wing wheels, each group's wheel simulated; a
    one-group aircraft: main wheels x its wheel."""
    out = td.simulate([{"aircraft": "a380-800"}, {"aircraft": "a320-200"}], overrides=small,
                      per_aircraft=True)  # fmt: skip
    groups = [{"aircraft": "a380-800", "gear_group": g} for g in ("wing", "body")]
    wing = td.simulate(groups, overrides=small)
    assert list(wing["gear_group"]) == ["wing", "body"]
    body = out.iloc[0]
    expected = 12 * body["wear_g"] + 8 * wing["wear_g"].iloc[0]
    assert body["aircraft_wear_g"] == pytest.approx(expected, rel=1e-6)
    assert out["aircraft_wear_g"].iloc[1] == pytest.approx(4 * out["wear_g"].iloc[1], rel=1e-9)
    assert bool(out["aircraft_groups_ok"].iloc[0])
    ranged = td.simulate([{"aircraft": "a380-800"}], overrides=small, per_aircraft=True,
                         uncertainty=3).iloc[0]  # fmt: skip
    assert ranged["aircraft_wear_g_q05"] <= ranged["aircraft_wear_g_q95"]
    assert ranged["aircraft_wear_g"] == pytest.approx(body["aircraft_wear_g"], rel=1e-6)


def test_another_groups_wheel_takes_its_own_mass_and_strut_and_the_callers_values(tmp_path):
    """A twin of two unequal groups: the other group's wheel gets its share of the mass and the
    strut that follows from it, a caller's mass scaled by the shares, a caller's strut kept."""
    twin = tmp_path / "twin.toml"
    text = library.file_path("a320-200").read_text().replace(
        "[aircraft.groups.main]\nwheels = 4\nload_share = 1.0",
        "[aircraft.groups.main]\nwheels = 4\nload_share = 0.7\n\n"
        "[aircraft.groups.wing]\nwheels = 4\nload_share = 0.3")  # fmt: skip
    twin.write_text(text)
    plane = library.load(str(twin))
    table = td.build_table([{}, {"mass": 14000.0}, {"gear.strut_stiffness": 2e5}],
                           aircraft=str(twin))  # fmt: skip
    rows, wheels, others = group_variants(table)
    wing = library.hardware(plane, "wing")
    assert list(rows) == [0, 1, 2] and list(wheels) == [4, 4, 4, 4, 4, 4]
    assert others["mass"][0] == pytest.approx(wing["mass"])
    assert others["gear.strut_stiffness"][0] == pytest.approx(wing["gear.strut_stiffness"])
    assert others["mass"][1] == pytest.approx(14000.0 * 0.3 / 0.7)
    assert others["gear.strut_stiffness"][2] == 2e5


def test_the_fe_preset_is_bound_to_its_aircraft():
    td.build_table([{}], preset=FE)  # the default aircraft, the 747-400
    with pytest.raises(InputError, match=r"preset = 'b747-400-fe' is the FE-equivalent .* "
                                         r"aircraft = 'b747-400', not 'a320-200'"):  # fmt: skip
        td.build_table([{}], preset=FE, aircraft="a320-200")


def test_estimated_hardware_carries_ranges_that_intervals_draw():
    """A rule's estimates (inertia, stiffness, footprint) and the elastic gear's assumptions
    have ranges around the nominal; the draws of --uncertainty stay inside them."""
    plane = library.load("b737-800")
    values = library.hardware(plane)
    for name, (low, high) in plane.uncertainty.items():
        nominal = values.get(name, REGISTRY[name][2].default)  # the gear's: the registry's
        assert low < nominal < high, name
    dist = uncertainty.distribution(aircraft="b737-800")
    draws = dist.draw(200)
    for name, (low, high) in plane.uncertainty.items():
        assert draws[name].between(low, high).all()
    assert draws["wear.archard_k"].std() > 0  # the fitted physics is drawn too


def test_bad_aircraft_input_is_refused_naming_it(tmp_path):
    with pytest.raises(InputError, match=r"^aircraft = 'a321' is not known.* must be one of "
                                         r"a320-200, a380-800"):  # fmt: skip
        td.build_table([{}], aircraft="a321")
    with pytest.raises(InputError, match="row 1: aircraft = 'b737'"):
        td.build_table([{}, {"aircraft": "b737"}])
    mine = tmp_path / "mine.toml"
    text = (library.file_path("a320-200")).read_text()
    mine.write_text(text.replace("rated_load", "# rated_load"))
    with pytest.raises(InputError, match=r"missing tyre.rated_load \[N\]"):
        td.build_table([{}], aircraft=str(mine))
    mine.write_text(text.replace("load_share = 1.0", "load_share = 0.7"))
    with pytest.raises(InputError, match="load_share add up to 0.7"):
        td.build_table([{}], aircraft=str(mine))
    mine.write_text(text.replace("[aircraft.tyre]", "[tyre]\ninertai = 3.0\n\n[aircraft.tyre]"))
    with pytest.raises(InputError, match=r"'tyre.inertai' is not a parameter \(did you mean"):
        td.build_table([{}], aircraft=str(mine))
    mine.write_text(text)  # the user's copy of a library file runs like the original
    a = td.build_table([{}], aircraft=str(mine)).drop(columns="aircraft")
    b = td.build_table([{}], aircraft="a320-200").drop(columns="aircraft")
    pd.testing.assert_frame_equal(a, b)
    with pytest.raises(InputError, match=r"speed = 70 m/s and speed_ratio = 1 .* disagree"):
        td.build_table([{"speed": 70.0, "speed_ratio": 1.0}])
    with pytest.raises(InputError, match=r"speed_ratio = 1.99 gives speed = 150.444 m/s .* "
                                         r"must be \(0, 150\]"):  # fmt: skip
        td.build_table([{"speed_ratio": 1.99}])
    mine.write_text(text.replace("rated_pressure", "rated_presure"))
    with pytest.raises(InputError, match="'tyre.rated_presure' is not a key of an aircraft file"):
        td.build_table([{}], aircraft=str(mine))
    with pytest.raises(InputError, match="gear_group = 'nose' is not a gear group"):
        td.build_table([{"aircraft": "a380-800", "gear_group": "nose"}])
    with pytest.raises(InputError, match="is now the aircraft 'b747-400'"):
        td.build_table([{}], preset="b747-400")


@pytest.mark.slow  # over 10 s: the fast tier keeps a shorter test of the same module
def test_a_sweep_over_aircraft_and_speed_ratio_and_its_figures_per_aircraft(tmp_path):
    """An aircraft axis with a speed relative to each one's touchdown speed (the fleet sweep's
    form): the rows' speeds are each aircraft's, and `touchdown plot` draws each aircraft."""
    spec = tmp_path / "fleet.toml"
    spec.write_text(SMALL_FIXED + '[axes.aircraft]\nvalues = ["a320-200", "b777-300er"]\n'
                    "[axes.speed_ratio]\nvalues = [0.9, 1.1]\n"
                    "[axes.sink_rate]\nvalues = [1.0, 3.0]\n")  # fmt: skip
    td.run_sweep(td.load_spec(spec), tmp_path / "out", quiet=True)
    frame = td.read_dataset(tmp_path / "out")
    assert frame["ok"].all() and set(frame["aircraft"]) == {"a320-200", "b777-300er"}
    for plane, rows in frame.groupby("aircraft"):
        nominal = library.hardware(library.load(plane))["speed"]
        np.testing.assert_allclose(sorted(set(rows["speed"])), [0.9 * nominal, 1.1 * nominal])
    code = main(["plot", str(tmp_path / "out"), "--out", str(tmp_path / "fig")])
    assert code == 0
    for plane in ("a320-200", "b777-300er"):
        assert (tmp_path / "fig" / plane / "peak_temp_and_wear_map.png").is_file()
    fleet = td.load_spec(ROOT / "sweeps" / "fleet.toml")
    assert set(fleet.design()["aircraft"]) == set(NAMES)


def test_the_aircraft_command_lists_the_library_and_run_takes_aircraft(capsys):
    assert main(["aircraft", "--format", "json"]) == 0
    rows = json.loads(capsys.readouterr().out)
    assert [r["aircraft"] for r in rows] == list(NAMES)
    a380 = next(r for r in rows if r["aircraft"] == "a380-800")
    assert a380["main_wheels"] == 20 and a380["sources"] and "tyre.mass" in a380["estimated"]
    assert main(["aircraft", "--format", "markdown"]) == 0
    assert capsys.readouterr().out.count("\n| `") == len(NAMES)
    assert main(["run", "--aircraft", "atr72-600", "--format", "json", *SMALL_ARGS]) == 0
    row = json.loads(capsys.readouterr().out)[0]
    assert row["aircraft"] == "atr72-600" and row["mass"] == pytest.approx(22350 / 4)
    assert main(["run", "--aircraft", "a321"]) == 2
    assert "aircraft = 'a321' is not known" in capsys.readouterr().err


def test_the_docs_table_is_the_commands_output(capsys):
    """docs/model.md §17 shows `touchdown aircraft --format markdown` as it is."""
    assert main(["aircraft", "--format", "markdown", "--quiet"]) == 0
    rows = [line for line in capsys.readouterr().out.splitlines() if line.startswith("| `")]
    text = (ROOT / "docs" / "model.md").read_text()
    assert all(row in text.splitlines() for row in rows)


def test_rows_of_several_aircraft_draw_each_from_their_own_ranges():
    """with_uncertainty on a table of two aircraft: each row's drawn inertia stays inside its
    own aircraft's range (a job that returns the drawn values, no simulation)."""
    table = td.build_table([{"aircraft": "a320-200"}, {"aircraft": "b777-300er"}])

    def job(rows):
        return pd.DataFrame({"ok": True, "inertia": rows["tyre.inertia"].to_numpy()})

    out = uncertainty.with_uncertainty(job, table, 64, ["inertia"])
    for i, name in enumerate(["a320-200", "b777-300er"]):
        low, high = library.load(name).uncertainty["tyre.inertia"]
        assert low <= out["inertia_q05"][i] < out["inertia_q95"][i] <= high
