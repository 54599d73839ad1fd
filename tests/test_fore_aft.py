"""The gear's fore-aft mode (docs/model.md §21): its free vibration against the closed form, the
energy balance of a touchdown with it, its derivatives, the rigid gear's drag, and refused
inputs."""

from __future__ import annotations

import dataclasses
import math

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from helpers import check_gradients, scenario, with_value

import touchdown as td
from touchdown.physics import thermal
from touchdown.physics.friction import spin_step
from touchdown.physics.model import model_of
from touchdown.physics.simulate import _initial_state, _mechanical_step
from touchdown.physics.tyre import with_static_footprint

ELASTIC = {"gear.fore_aft_model": "elastic"}


def _params(**overrides):
    """One elastic-gear row of the default (747-400) preset: (Params float64, Config)."""
    return scenario(**{**ELASTIC, **overrides})


def test_free_vibration_matches_the_damped_oscillator():
    """The axle off the runway (no load, no friction) rings at the damped natural frequency and
    decays at zeta omega: symplectic Euler at 20 000 steps a period keeps both within 1e-3."""
    params, config = _params()
    model = model_of(config)
    f, zeta = 12.0, 0.05
    gear = dataclasses.replace(params.gear, fore_aft_frequency=f, fore_aft_damping_ratio=zeta)
    params = dataclasses.replace(params, gear=gear)
    dt = 1.0 / (f * 20_000)
    x0 = 0.01

    def step(motion, _):
        velocity, mass, restoring = model.fore_aft.axle(motion, params, model)
        _, force, velocity_new = spin_step(
            0.0, 0.0, 0.6, params, model, dt, 0.0, axle=(velocity, mass, restoring)
        )
        return model.fore_aft.update(motion, velocity_new, dt), (motion.position, force)

    motion = model.fore_aft.initial(jnp.float64(0.0))
    motion = dataclasses.replace(motion, position=jnp.float64(x0))
    n = 3 * 20_000  # three periods
    _, (x, force) = jax.lax.scan(step, motion, None, length=n)
    x = np.asarray(x)
    assert np.all(np.asarray(force) == 0.0)  # no load: no friction
    w = 2 * math.pi * f
    wd = w * math.sqrt(1 - zeta**2)
    t = np.arange(n) * dt
    # x0 e^{-zeta w t} (cos wd t + zeta w / wd sin wd t): released at rest
    exact = x0 * np.exp(-zeta * w * t) * (np.cos(wd * t) + zeta * w / wd * np.sin(wd * t))
    assert np.max(np.abs(x - exact)) < 1e-3 * x0
    # the frequency from the upward zero crossings
    crossings = t[1:][(x[:-1] < 0) & (x[1:] >= 0)]
    measured = 1.0 / np.mean(np.diff(crossings))
    assert measured == pytest.approx(wd / (2 * math.pi), rel=1e-3)


def _touchdown_energy(zeta: float, steps: int = 10_000):
    """Step a 747 touchdown with the elastic gear (0.1 s) and sum the runway's work on the wheel
    in the airframe's frame, F_x v dt, beside where it went."""
    params, config = _params()
    params = dataclasses.replace(
        params, gear=dataclasses.replace(params.gear, fore_aft_damping_ratio=zeta)
    )
    model = model_of(config)
    params = with_static_footprint(params, model)
    cells = jnp.asarray(thermal.depth_cells(config.n_z, config.depth, config.dz0))
    state = _initial_state(params, model, cells)
    mass, stiffness, damping = model.fore_aft._mass_stiffness_damping(params, model)
    v = params.landing.speed

    def step(carry, _):
        s, work, dissipated = carry
        new = _mechanical_step(s, params, model)
        u_mid = 0.5 * (s.fore_aft.velocity + new.fore_aft.velocity)
        work = work + config.dt * new.mech.friction_force * v
        dissipated = dissipated + config.dt * damping * s.fore_aft.velocity * u_mid
        return (new, work, dissipated), None

    zero = jnp.float64(0.0)
    (state, work, dissipated), _ = jax.jit(
        lambda s: jax.lax.scan(step, (s, zero, zero), None, length=steps)
    )(state)
    inertia = params.tyre.inertia
    spin = 0.5 * inertia * (state.omega**2 - (params.landing.prespin * v / params.tyre.radius)**2)
    axle = 0.5 * mass * state.fore_aft.velocity**2 + 0.5 * stiffness * state.fore_aft.position**2
    return dict(work=float(work), heat=float(state.mech.friction_energy), spin=float(spin),
                axle=float(axle), dissipated=float(dissipated))  # fmt: skip


@pytest.mark.parametrize("zeta", [0.0, 0.1])
def test_friction_work_splits_into_heat_spin_and_the_gear(zeta):
    """The runway's work F_x v = slip heat + the wheel's spin energy + the axle's kinetic and
    strain energy + the gear's damping (symplectic Euler keeps a modified energy: the balance
    closes to O(omega dt), here 1e-3 of the work). The gear's share must not be negligible, or
    the test would not test it."""
    e = _touchdown_energy(zeta)
    balance = e["heat"] + e["spin"] + e["axle"] + e["dissipated"]
    assert balance == pytest.approx(e["work"], rel=1e-3)
    assert e["axle"] + e["dissipated"] > 1e-3 * e["work"]


def test_rigid_gear_carries_the_friction_force():
    """Rigid: the drag is F_x, no deflection; elastic: the gear overshoots the rigid peak and
    springs forward (the spring-back is most of the spin-up drag, NACA TN 863's picture)."""
    frame = td.simulate({"prespin": [0.0]}, aircraft="b747-400")
    elastic = td.simulate({"prespin": [0.0]}, aircraft="b747-400", overrides=ELASTIC)
    # the history samples every thermal step: 20 mechanical steps (the mechanics, with a cold
    # tread's friction, do not depend on the thermal step)
    history = td.simulate_history({"prespin": [0.0]}, aircraft="b747-400", every=1,
                                  overrides={"numerics.thermal_every": 20})  # fmt: skip
    assert frame["max_fore_aft_deflection_m"].iloc[0] == 0.0
    friction = np.asarray(history[0]["friction_force_n"])
    assert frame["peak_drag_n"].iloc[0] >= friction.max()
    assert frame["peak_drag_n"].iloc[0] == pytest.approx(friction.max(), rel=1e-3)
    assert elastic["peak_drag_n"].iloc[0] > frame["peak_drag_n"].iloc[0]
    assert elastic["peak_spring_back_n"].iloc[0] > 0.5 * elastic["peak_drag_n"].iloc[0]
    assert elastic["max_fore_aft_deflection_m"].iloc[0] > 0.0


def test_prespin_lowers_the_drag_loads():
    """The done-when of the issue: spin-up drag and spring-back fall with pre-spin."""
    frame = td.simulate({"prespin": [0.0, 0.5, 1.0]}, aircraft="b777-300er", overrides=ELASTIC)
    for axle, rows in frame.groupby("axle"):
        for name in ("peak_drag_n", "peak_spring_back_n"):
            values = rows[name].to_numpy()
            assert np.all(np.diff(values) < 0), (axle, name, values)


def test_peak_drag_derivative_matches_finite_differences():
    """d drag / d frequency and d drag / d pre-spin by forward mode against central differences
    and reverse mode against forward (float64; the steps keep the peaks' kinks out of the
    stencil: 2 % holds a max taken on a 10 us grid)."""
    params, config = _params(prespin=0.3)
    metrics = ("peak_drag_n", "drag_ratio_at_peak_drag", "peak_spring_back_n")
    check_gradients(params, config, "gear.fore_aft_frequency", metrics, 1e-3, rtol=2e-2)
    # the ratio is read at the drag's peak on the step grid, which jumps a step every ~1e-4 of
    # pre-spin: a stencil whose ends share the peak's time differentiates one smooth branch
    ends = [td.simulate_scenario(with_value(params, "prespin", 0.3 + h), config)[0]
            for h in (-5e-5, 5e-5)]  # fmt: skip
    assert ends[0]["time_of_peak_drag_s"] == ends[1]["time_of_peak_drag_s"]
    check_gradients(params, config, "prespin", metrics[:2], 5e-5, rtol=2e-2)


def test_refused_inputs_name_the_parameter():
    with pytest.raises(td.InputError, match=r"gear\.fore_aft_frequency.*-5"):
        td.build_table({}, overrides={"gear.fore_aft_frequency": -5.0, **ELASTIC})
    # 200 Hz needs 20 steps a period: dt <= 2.5e-4 s
    with pytest.raises(td.InputError, match=r"numerics\.dt = 0\.0005 s.*fore-aft.*<= 0\.00025"):
        td.simulate({}, overrides={"gear.fore_aft_frequency": 200.0, "numerics.dt": 5e-4,
                                   "numerics.thermal_every": 1, **ELASTIC})  # fmt: skip


def test_the_window_goes_on_until_the_vertical_load_has_peaked():
    """A soft landing's vertical peak comes after the default 0.2 s: the row says so, and asked
    to (numerics.extend_to_load_peak) it runs longer and reports the true peak, that of a long
    window from the start; with no room to run longer it still says the load had not peaked."""
    soft = {"sink_rate": 1.0}
    on = {"numerics.extend_to_load_peak": "on"}
    frame = td.simulate([soft], overrides=on)
    long = td.simulate([soft], overrides={"numerics.t_end": 0.6, "numerics.t_max": 0.6})
    held = td.simulate([soft])  # the default: off
    assert held["simulated_time_s"].iloc[0] == pytest.approx(0.2)
    assert not td.simulate([soft], overrides={**on, "numerics.t_max": 0.2})["load_peaked"][0]
    assert frame["simulated_time_s"].iloc[0] > 0.2 and frame["load_peaked"].iloc[0]
    assert frame["time_of_peak_load_s"].iloc[0] > 0.2
    assert frame["peak_load_n"].iloc[0] == pytest.approx(long["peak_load_n"].iloc[0], rel=1e-6)
    assert not held["load_peaked"].iloc[0]
    assert held["time_of_peak_load_s"].iloc[0] == pytest.approx(0.2, abs=1e-4)
    assert held["peak_load_n"].iloc[0] < frame["peak_load_n"].iloc[0]


def test_drag_criterion_finds_the_smallest_prespin():
    """The drag criterion's answer meets its limit, and a pre-spin a little below does not."""
    limit = 0.3
    answer = td.min_prespin([{}], overrides=ELASTIC, criterion="drag", drag_limit=limit)
    p = answer["min_prespin"].iloc[0]
    assert answer["status"].iloc[0] == "solved" and answer["drag_ratio_at_min"].iloc[0] <= limit
    below = td.simulate([{"prespin": p - 0.01}], overrides=ELASTIC).iloc[0]
    assert below["peak_drag_n"] / below["peak_load_n"] > limit
    with pytest.raises(td.InputError, match=r"criterion = 'heat' is not allowed.*smoke, drag"):
        td.min_prespin([{}], criterion="heat")
    with pytest.raises(td.InputError, match=r"drag_limit"):
        td.min_prespin([{}], criterion="drag", drag_limit=-0.1)
