"""A bogie's axles on a pitching beam (docs/model.md §20): a level bogie gives every axle the
single wheel's result; the beam's force and moment balance holds at every step (checked with
Newton-Euler about its centre of mass, apart from the kernel's Lagrange equations about the
pivot); the rear axle lands first; results come a row per (case, axle), totals over the axles."""

import math

import jax
import numpy as np
import pytest
from helpers import SMALL, SMALL_FIXED, check_gradients, scenario

import touchdown as td
from touchdown.core import errors
from touchdown.core.errors import InputError
from touchdown.core.params import GRAVITY
from touchdown.execution.sweep import load_spec, read_dataset, read_history, run_sweep
from touchdown.inputs import aircraft as library
from touchdown.physics.gear import (
    LINEAR_STRUT,
    bogie_accelerations,
    gear_step,
    initial_gear_state,
)
from touchdown.physics.metrics import EXTRA_METRICS, METRICS

ON = {"gear.bogie_model": "on"}


@pytest.mark.parametrize(
    "axles, gear", [(2, "rigid"), (2, "elastic"), pytest.param(3, "rigid", marks=pytest.mark.slow)]
)
def test_a_level_bogie_gives_every_axle_the_single_wheel(axles, gear):
    """Pitch 0 and a centred pivot: every axle's tyre sees the single wheel's equations with the
    beam's share of mass in its unsprung mass, so every metric agrees to round-off (float64).
    With an elastic gear every axle's drag acts on the level beam with no arm (sin 0)."""
    level = {**ON, "gear.bogie_axles": axles, "gear.bogie_pitch": 0.0,
             "gear.bogie_pivot_offset": 0.0, "sink_rate": 3.0,
             "gear.fore_aft_model": gear}  # fmt: skip
    bogie = td.simulate([level], overrides=SMALL, precision="float64")
    beam = td.build_table([level])["gear.bogie_beam_mass"].iloc[0]
    unsprung = td.build_table([{}])["gear.wheel_mass"].iloc[0]
    single = td.simulate([{"sink_rate": 3.0, "gear.wheel_mass": unsprung + beam,
                           "gear.fore_aft_model": gear}],
                         overrides=SMALL, precision="float64")  # fmt: skip
    assert list(bogie["axle"]) == list(range(1, axles + 1))
    assert (bogie["status"] == "ok").all()
    for name in METRICS + EXTRA_METRICS:
        for axle in range(axles):
            np.testing.assert_allclose(bogie[name].iloc[axle], single[name].iloc[0], rtol=1e-9,
                                       atol=1e-9, err_msg=f"{name}, axle {axle + 1}")  # fmt: skip


def _gear_run(params, axles, steps, dt, drags=None):
    def body(state, _):
        new, _ = gear_step(state, params, dt, axles=axles, drags=drags)
        return new, state

    final, states = jax.lax.scan(body, initial_gear_state(params, axles), None, length=steps)
    return jax.tree.map(np.asarray, states), jax.tree.map(np.asarray, final)


@pytest.mark.parametrize("drags", [None, (4e4, 8e4, 1.5e5)])
def test_the_beam_balances_force_and_moment_at_every_step(drags):
    """Three axles, 8 deg of pitch, the pivot 0.3 m forward of the middle (its centre of mass
    off the pivot couples heave and pitch): at every step of 0.1 s the accelerations of the
    symplectic step satisfy, with the forces of the step's state computed here from the
    geometry, the body's balance, the beam's vertical balance (its unsprung and beam mass at
    its centre of mass) and its moment balance about the centre of mass, with the pivot's
    horizontal reaction that holds the pivot on the strut; residuals below 1e-9 of the loads.
    ``drags``: aft loads at the axles (an elastic gear's, docs/model.md §21), which the pivot's
    reaction also takes."""
    params, _ = scenario({**ON, "gear.bogie_axles": 3, "gear.bogie_pivot_offset": 0.3})
    dt, steps, n = 1e-5, 10_000, 3
    states, _ = _gear_run(params, n, steps + 1, dt, None if drags is None else np.array(drags))
    drag = np.zeros(n) if drags is None else np.array(drags)
    p = jax.tree.map(float, params)
    g = p.gear
    # state k and the accelerations that carried it to state k + 1
    y, vy = states.body[:-1], states.body_velocity[:-1]
    z, vz = states.axle[:-1], states.axle_velocity[:-1]
    th, w = states.pitch[:-1], states.pitch_rate[:-1]
    ay, az = np.diff(states.body_velocity) / dt, np.diff(states.axle_velocity) / dt
    alpha = np.diff(states.pitch_rate) / dt

    x = np.array([g.bogie_axle_spacing, 0.0, -g.bogie_axle_spacing]) - g.bogie_pivot_offset
    theta0 = math.radians(g.bogie_pitch)
    ground = np.min(x * math.sin(theta0))  # the rear axle just touches at t = 0
    delta = z[:, None] - x * np.sin(th)[:, None] + ground
    rate = vz[:, None] - x * (np.cos(th) * w)[:, None]
    k_t, c_t = p.tyre.vertical_stiffness, p.tyre.vertical_damping
    loads = np.where(delta > 0, np.maximum(k_t * delta + c_t * rate, 0.0), 0.0)
    strut = g.strut_stiffness * (y - z) + g.strut_damping * (vy - vz)
    trimmer = -g.pitch_stiffness * (th - theta0) - g.pitch_damping * w

    mass = g.wheel_mass + g.bogie_beam_mass  # each wheel's share of the beam and its axles
    centre = (g.wheel_mass * x.mean() - g.bogie_beam_mass * g.bogie_pivot_offset) / mass
    inertia = g.bogie_beam_inertia + g.bogie_beam_mass * (g.bogie_pivot_offset + centre) ** 2 + (
        g.wheel_mass * np.mean((x - centre) ** 2))  # fmt: skip
    down = az - centre * (np.cos(th) * alpha - np.sin(th) * w**2)  # the centre of mass's
    forward = -centre * (np.sin(th) * alpha + np.cos(th) * w**2)
    reaction = mass * forward + drag.mean()  # the pivot's horizontal force on the beam
    scale = loads.max()
    assert scale > 1e5 and loads[-1].min() > 0  # every axle on the runway by the end

    body = p.landing.mass * ay - (p.landing.mass * GRAVITY * (1 - g.lift_fraction) - strut)
    vertical = mass * down - (mass * GRAVITY + strut - loads.mean(axis=1))
    moment = inertia * alpha - (
        ((x - centre) * loads).mean(axis=1) * np.cos(th)
        + strut * centre * np.cos(th)
        + reaction * centre * np.sin(th)
        + np.mean((x - centre) * drag) * np.sin(th)  # aft at the axles, forward of the centre
        + trimmer
    )
    for name, residual in (("body", body), ("vertical", vertical), ("moment", moment)):
        assert np.abs(residual).max() < 1e-9 * scale, name
    # the balance is not trivially met: the beam turns through several degrees and back
    assert np.ptp(th) > math.radians(4.0)


def test_the_rear_axle_lands_first_and_the_rows_are_keyed_by_axle():
    """The default 747-400 with its bogie: one row per axle, front first, the rear touching at
    t = 0 and the front when its history's load rises from 0; the aircraft's totals add each
    axle's wheels (16 wheels, 8 at each axle)."""
    frame = td.simulate([{**ON, "sink_rate": 2.0}, {"sink_rate": 2.0}], overrides=SMALL,
                        per_aircraft=True)  # fmt: skip
    assert list(frame["axle"]) == [1, 2, 1]
    front, rear, single = (frame.iloc[i] for i in range(3))
    assert rear["contact_time_s"] == 0.0 and 0.01 < front["contact_time_s"] < 0.15
    assert single["contact_time_s"] == 0.0
    assert (frame["status"] == "ok").all() and not frame["bounced"].any()
    total = 8 * front["wear_g"] + 8 * rear["wear_g"]
    np.testing.assert_allclose(frame["aircraft_wear_g"].iloc[:2], total, rtol=1e-6)
    np.testing.assert_allclose(frame["aircraft_wear_g"].iloc[2], 16 * single["wear_g"], rtol=1e-6)

    history = td.simulate_history([{**ON, "sink_rate": 2.0}], every=1, overrides=SMALL)
    assert len(history) == 2
    time, load = history[0]["time_s"], history[0]["load_n"]
    contact = front["contact_time_s"]
    assert (load[time < contact - 1e-3] == 0).all() and (load[time > contact + 1e-3] > 0).all()
    assert history[1]["load_n"][1] > 0  # the rear axle carries load from the first step
    assert history[0]["pitch_deg"][0] == pytest.approx(8.0)


def test_an_elastic_gears_drags_pitch_one_beam_for_every_row():
    """With an elastic gear every row spins every axle's wheel, so each row's beam is the same:
    the front's and the rear's histories of pitch and body agree exactly. On the tilted beam at
    touchdown an aft load at the (low) rear axle turns it nose-down; the hot tread's friction,
    which every axle's wheel would need its own tread for, is refused in one line."""
    elastic = {**ON, "sink_rate": 2.5, "gear.fore_aft_model": "elastic"}
    front, rear = td.simulate_history([elastic], every=1, overrides=SMALL)
    for name in ("pitch_deg", "body_m", "time_s"):
        np.testing.assert_array_equal(front[name], rear[name], err_msg=name)
    assert not np.array_equal(front["drag_load_n"], rear["drag_load_n"])

    params, _ = scenario({**ON, "gear.bogie_axles": 2})
    state = initial_gear_state(params, 2)
    without = bogie_accelerations(state, params, LINEAR_STRUT, 2)[2]
    with_drag = bogie_accelerations(state, params, LINEAR_STRUT, 2, np.array([0.0, 2e5]))[2]
    assert with_drag < without  # front up is positive: the rear's drag turns it nose-down
    with pytest.raises(InputError, match=r"friction.temperature_model = 'exponential' is not "
                                         r"allowed with gear.bogie_model = 'on'"):  # fmt: skip
        td.build_table([{**elastic, "friction.temperature_model": "exponential"}])


@pytest.mark.slow  # over 10 s: the fast tier keeps a shorter test of the same module
def test_a_sweep_writes_a_row_per_case_and_axle(tmp_path):
    """A sweep mixing a bogie aircraft (747-400, two axles) and a one-axle one (A320): its
    dataset has one row per (case_id, axle), equal to simulating the cases alone."""
    text = SMALL_FIXED + '"gear.bogie_model" = "on"\n' + """
[axes]
aircraft = {values = ["b747-400", "a320-200"]}
sink_rate = {values = [1.5, 3.0]}
"""
    path = tmp_path / "spec.toml"
    path.write_text(text)
    run_sweep(load_spec(path), tmp_path / "out", chunk_size=4, devices=1, quiet=True,
              history=(0, 2))  # fmt: skip
    data = read_dataset(tmp_path / "out")
    assert list(zip(data["case_id"], data["axle"], strict=True)) == [
        (0, 1), (0, 2), (1, 1), (1, 2), (2, 1), (3, 1)]  # fmt: skip
    bogie = read_history(tmp_path / "out" / "_history" / "case-000000.parquet")
    single = read_history(tmp_path / "out" / "_history" / "case-000002.parquet")
    assert (np.bincount(bogie["axle"]) == [0, single["axle"].size, single["axle"].size]).all()
    assert (single["axle"] == 1).all()
    alone = td.simulate(load_spec(path).design(), overrides={**SMALL, **ON})
    np.testing.assert_allclose(data["peak_temp_c"], alone["peak_temp_c"], rtol=1e-6)
    np.testing.assert_array_equal(data["axle"], alone["axle"])


def test_a_chosen_axle_runs_alone_and_a_missing_one_is_refused():
    both = td.simulate([ON], overrides=SMALL)
    rear = td.simulate([{**ON, "gear.axle": 2}], overrides=SMALL)
    assert list(rear["axle"]) == [2]
    np.testing.assert_allclose(rear["peak_temp_c"], both["peak_temp_c"].iloc[1], rtol=1e-6)
    with pytest.raises(InputError, match=r"gear.axle = 3 is not allowed with gear.bogie_axles = 2"):
        td.build_table([{**ON, "gear.axle": 3}])
    with pytest.raises(InputError, match="design_prespin: the landings: row 0 has gear.bogie"):
        td.design_prespin([ON], overrides=SMALL)


def test_a_stiff_light_beam_is_refused_as_unstable():
    """A beam whose pitch on its tyres is faster than the step can follow: refused before any
    work, and the step it would take does grow (at a tenth of it, it does not)."""
    stiff = {**ON, "gear.bogie_beam_inertia": 0.0, "gear.bogie_beam_mass": 0.0,
             "gear.wheel_mass": 1.0, "gear.pitch_stiffness": 1e9}  # fmt: skip
    with pytest.raises(InputError, match="unstable"):
        td.simulate([stiff], overrides=SMALL)
    params, _ = scenario(stiff)
    _, grown = _gear_run(params, 2, 2000, 1e-5)
    _, held = _gear_run(params, 2, 20_000, 1e-6)
    assert not np.isfinite(grown.pitch) or abs(grown.pitch) > 1.0
    assert abs(held.pitch) < 1.0


def test_an_aircraft_file_gives_its_bogie_and_refuses_a_bad_one(tmp_path):
    table = td.build_table([{"aircraft": "b777-300er"}, {"aircraft": "a380-800",
                                                         "gear_group": "wing"}])  # fmt: skip
    assert list(table["gear.bogie_axles"]) == [3, 2]
    assert table["gear.bogie_axle_spacing"].iloc[0] == pytest.approx(1.46304)
    assert list(td.build_table([{"aircraft": "a320-200"}])["gear.bogie_axles"]) == [1]
    path = tmp_path / "plane.toml"
    path.write_text(library.file_path("b787-9").read_text().replace("axles = 2", "axles = 4"))
    with pytest.raises(InputError, match=r"bogie.axles = 4 is not allowed: must be in \[2, 3\]"):
        td.build_table([{"aircraft": str(path)}])


@pytest.mark.slow
@pytest.mark.parametrize("name, gear, step", [("gear.bogie_pitch", "rigid", 1e-4),
                                              ("gear.pitch_damping", "rigid", 1e-4),
                                              ("gear.bogie_pitch", "elastic", 1e-5)])  # fmt: skip
def test_the_front_axles_gradients_match_finite_differences(name, gear, step):
    """The front axle's friction work and landing time depend smoothly on the tilt and the
    trimmer: forward mode against central differences, reverse against forward (with the
    elastic gear, through every axle's drag on the beam). Without the tyre's damper: its force
    c_t delta' jumps at first contact, an event whose time moves with the tilt, which
    differentiating the fixed steps leaves out (docs/model.md §20). The elastic gear's slip
    changes sign as the axle springs back, and the friction power's floor at 0 is a kink in
    such a step: a relative step of 1e-4 straddles one (the difference is then 0.4 % off),
    1e-5 does not (within 2e-5 of forward mode)."""
    params, config = scenario({**ON, "gear.axle": 1, "tyre.vertical_damping": 0.0,
                               "gear.fore_aft_model": gear}, **SMALL)  # fmt: skip
    x0 = float(td.params_to_flat(params)[name])
    metrics = ("friction_energy_j", "contact_time_s")
    check_gradients(params, config, name, metrics, step=step * abs(x0), rtol=1e-4)


@pytest.mark.slow
def test_a_refused_case_of_a_bogie_sweep_is_one_row(tmp_path, monkeypatch):
    """Past the full check, a bogie case whose values are refused together (a Burckhardt C3
    above its C1) is one row with status refused; the others have a row per axle, as they run
    alone."""
    import touchdown.execution.sweep.design

    text = SMALL_FIXED + '"gear.bogie_model" = "on"\n"friction.model" = "burckhardt"\n' + """
[axes]
"friction.c1" = {values = [1.1973, 0.6]}
"friction.c3" = {values = [0.5373, 0.9]}
"""
    path = tmp_path / "spec.toml"
    path.write_text(text)
    monkeypatch.setattr(touchdown.execution.sweep.design, "FULL_CHECK_ROWS", 2)
    with pytest.warns(errors.RefusedRowsWarning, match="friction.c3 = 0.9"):
        run_sweep(load_spec(path), tmp_path / "out", chunk_size=4, devices=1, quiet=True)
    data = read_dataset(tmp_path / "out")
    assert list(zip(data["case_id"], data["axle"], data["status"], strict=True)) == [
        (0, 1, "ok"), (0, 2, "ok"), (1, 1, "ok"), (1, 2, "ok"), (2, 1, "ok"), (2, 2, "ok"),
        (3, 1, "refused")]  # fmt: skip
    assert data["friction.c1"].iloc[-1] == 0.6 and data["friction.c3"].iloc[-1] == 0.9
    alone = td.simulate([{**ON, "friction.model": "burckhardt", "friction.c3": 0.9}],
                        overrides=SMALL)  # fmt: skip
    np.testing.assert_allclose(data["peak_temp_c"].iloc[2:4], alone["peak_temp_c"], rtol=1e-6)


@pytest.mark.slow
def test_the_a380s_totals_add_both_groups_axles():
    """The A380's body gear (three axles, 12 wheels) and wing gear (two axles, 8 wheels): the
    totals add 4 wheels at each of the five axles, on each of the landing's rows."""
    body = td.simulate([{**ON, "aircraft": "a380-800"}], overrides=SMALL, per_aircraft=True)
    wing = td.simulate([{**ON, "aircraft": "a380-800", "gear_group": "wing"}], overrides=SMALL)
    assert list(body["axle"]) == [1, 2, 3] and list(wing["axle"]) == [1, 2]
    total = 4 * body["wear_g"].sum() + 4 * wing["wear_g"].sum()
    np.testing.assert_allclose(body["aircraft_wear_g"], total, rtol=1e-6)
    assert body["aircraft_groups_ok"].all()


def test_sensitivity_refuses_a_bogie_of_every_axle_before_it_simulates(tmp_path):
    from touchdown.studies.sensitivity import run_sensitivity

    text = SMALL_FIXED + '"gear.bogie_model" = "on"\n' + """
[sample]
count = 8
seed = 3
[sample.bounds]
prespin = [0.0, 1.0]
"""
    path = tmp_path / "spec.toml"
    path.write_text(text)
    with pytest.raises(InputError, match="touchdown sensitivity: row 0 has gear.bogie_model"):
        run_sensitivity(load_spec(path), tmp_path / "out", quiet=True)
    assert not list((tmp_path / "out").glob("part-*.parquet"))
