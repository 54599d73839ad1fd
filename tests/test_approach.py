"""Approach phase (MODEL.md section 13): wheel aerodynamics, the Savonius rotor, the spin-up ODE,
the sizing solver and the chain to the touchdown."""

import dataclasses
import math

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from helpers import scenario

import touchdown as td
from touchdown import approach as ap
from touchdown.cli import main


def design(**values):
    params, _ = scenario(values)
    return params


def riccati_coefficients(p):
    """a, b, c of the net torque a - b w - c w^2 [N m] for a design without lift, written from
    the spec's formulas (not the package's), for w well above the bearing's sign scale."""
    rho, u = 1.225, float(p.approach.air_speed)
    radius, width = float(p.tyre.radius), float(p.tyre.width)
    r_t, area = 0.5 * float(p.turbine.diameter), float(p.turbine.diameter * p.turbine.height)
    ct0, tsr_run = 0.45, 1.7  # two blades, one stage, best overlap, no shield
    a_t = 0.5 * rho * ct0 * area * u**2 * r_t
    b_t = a_t * r_t / (u * tsr_run)
    arm = 0.8 * float(p.tyre.rim_radius)
    c_dr = 0.05 * (u / 80.7) ** float(p.approach.side_drag_speed_exponent)
    c = 0.5 * rho * c_dr * 2 * math.pi * radius**2 * radius**2 * arm
    drag = 0.5 * rho * 0.58 * 2 * radius * width * u**2
    bearing = 0.0015 * math.hypot(float(p.gear.wheel_mass) * 9.81, drag) * arm
    return a_t - bearing, b_t, c


def riccati(a, b, c, inertia, omega0, t):
    """Closed form of I dw/dt = a - b w - c w^2 from w(0) = omega0."""
    root = math.sqrt(b * b + 4 * a * c)
    w1, w2 = (-b + root) / (2 * c), (-b - root) / (2 * c)
    k = (omega0 - w1) / (omega0 - w2) * np.exp(-c * (w1 - w2) * t / inertia)
    return (w1 - k * w2) / (1 - k)


@pytest.mark.parametrize("air_speed", [60.0, 80.7, 100.0])
def test_spin_up_matches_the_closed_form_and_converges_at_fourth_order(air_speed):
    p = design(**{"approach.lift_correction": 0.0, "approach.omega0": 5.0,
                  "approach.air_speed": air_speed, "turbine.height": 0.6})  # fmt: skip
    a, b, c = riccati_coefficients(p)
    inertia = float(p.tyre.inertia)
    errors = []
    for n in (45, 90, 450):
        metrics, history = ap.spin_up(p, jnp.inf, n, history=True)
        t = np.linspace(0.0, 45.0, n + 1)
        exact = riccati(a, b, c, inertia, 5.0, t)
        errors.append(np.max(np.abs(np.asarray(history["omega_rad_s"]) - exact)))
        assert float(metrics["omega_final_rad_s"]) == pytest.approx(exact[-1], rel=1e-4)
    # RK4: halving the step divides the error by 2^4 = 16 (here ~15-16)
    assert 12 < errors[0] / errors[1] < 20
    # the default 450 steps: far below anything a user reads (1e-8 rad/s on ~60 rad/s)
    assert errors[2] < 1e-8


def test_constant_torque_gives_w_equals_t_t_over_i(monkeypatch):
    torque = 40.0
    monkeypatch.setattr(ap, "net_torque", lambda params, u, omega: torque + 0.0 * omega)
    p = design(**{"approach.time": 30.0})
    inertia = float(p.tyre.inertia)
    target = torque * 12.5 / inertia  # reached at exactly 12.5 s
    metrics, history = ap.spin_up(p, target, 300, history=True)
    t = np.linspace(0.0, 30.0, 301)
    np.testing.assert_allclose(history["omega_rad_s"], torque * t / inertia, rtol=1e-12, atol=1e-12)
    assert float(metrics["time_to_target_s"]) == pytest.approx(12.5, rel=1e-12)


def test_terminal_speed_solves_the_torque_balance_and_is_the_long_time_limit():
    p = design(**{"approach.time": 3000.0, "turbine.height": 0.4})
    terminal = ap.terminal_omega(p)
    scale = float(ap.turbine_output(p, p.approach.air_speed, 0.0)["torque_n_m"])
    assert abs(float(ap.net_torque(p, p.approach.air_speed, terminal))) < 1e-9 * scale
    metrics, _ = ap.spin_up(p, jnp.inf, 30_000)
    assert float(metrics["omega_final_rad_s"]) == pytest.approx(float(terminal), rel=1e-6)


#: a wheel spun far above its terminal speed under a strong rotor (a row of a random stress test)
STIFF = {
    "approach.air_speed": 124.8, "approach.time": 34.9, "approach.omega0": 379.9,
    "approach.air_density": 1.9, "approach.side_drag_coefficient": 1.48,
    "approach.side_drag_speed_exponent": 1.05, "approach.torque_arm_fraction": 1.82,
    "turbine.diameter": 2.2, "turbine.height": 2.93, "turbine.blades": 3,
    "turbine.shield": 1, "turbine.torque_factor": 9.86,
}  # fmt: skip
#: a wheel at 885 rad/s, about three times its rotor's runaway speed, braked back by the rotor
#: over a long budget (a stress-test row cut down to the values that matter)
OVERSPUN = {
    "approach.air_speed": 70.2, "approach.time": 2567.0, "approach.omega0": 885.0,
    "approach.air_density": 0.742, "turbine.diameter": 2.46, "turbine.height": 1.02,
    "turbine.shield": 1, "turbine.torque_factor": 1.83,
}  # fmt: skip


def test_a_step_too_long_for_rk4_is_unstable_not_nan_and_more_steps_solve_it():
    """At 450 steps RK4 diverges on STIFF. The check read the slope at the final speed, NaN
    there, so the row said `nan`; the end speed is now the terminal one where the run blew up."""
    p = design(**STIFF)
    diverged, _ = ap.spin_up(p, jnp.inf, 450)
    assert not np.isfinite(float(diverged["omega_final_rad_s"]))
    assert ap.SPIN_STATUS[int(diverged["status"])] == "unstable"
    metrics, _ = ap.spin_up(p, jnp.inf, 2000)
    assert ap.SPIN_STATUS[int(metrics["status"])] == "ok"
    final, terminal = float(metrics["omega_final_rad_s"]), float(metrics["terminal_omega_rad_s"])
    assert final == pytest.approx(terminal, rel=1e-9)


@pytest.mark.calibrated
def test_a_stable_but_coarse_step_is_refined_until_two_runs_agree():
    """OVERSPUN (the default, calibrated preset) at 900 fixed steps (2.85 s): RK4 is stable and
    the final speed right, but the braking transient lasts a few steps and the rotor's work comes
    out 2.4x the converged one (-7.0e7 J against -2.9e7 J), a row that said `ok` before session
    13. The table entries run each row at 225 and 450 steps, and double while its last two runs
    differ by more than SPIN_RTOL; the finer run is kept. The time means are not in that
    criterion, but they are quadratures on the works' steps: they refine with them (checked
    relative to themselves, which OVERSPUN's mean torque, 0.45 N m, makes strict)."""
    p = design(**OVERSPUN)
    coarse, _ = ap.spin_up(p, jnp.inf, 900)
    converged, _ = ap.spin_up(p, jnp.inf, 100_000)
    assert ap.SPIN_STATUS[int(coarse["status"])] == "ok"
    assert float(coarse["omega_final_rad_s"]) == pytest.approx(
        float(converged["omega_final_rad_s"]), rel=1e-12
    )
    assert float(coarse["turbine_work_j"]) / float(converged["turbine_work_j"]) > 2.0

    rows = [{}, OVERSPUN, STIFF]
    frame = ap.simulate_turbine(rows)
    assert list(frame["status"]) == ["ok"] * 3
    steps = frame["rk4_steps"].to_numpy()
    assert steps[0] == 450  # the default design: its runs at 225 and 450 steps agree
    assert steps[1] > 900 and steps[2] > 450
    for i, row in enumerate(rows):
        p = design(**row)
        kept, _ = ap.spin_up(p, jnp.inf, int(steps[i]))
        finer, _ = ap.spin_up(p, jnp.inf, 4 * int(steps[i]))
        work = max(abs(float(finer["turbine_work_j"])), abs(float(finer["resisting_work_j"])))
        scales = {"turbine_work_j": work, "resisting_work_j": work}
        for name in ("omega_final_rad_s", "cp_mean", "torque_mean_n_m"):
            scales[name] = abs(float(finer[name]))
        for name, scale in scales.items():
            # the row's result is spin_up's at its own count, whatever the other rows need
            assert frame[name][i] == pytest.approx(float(kept[name]), rel=1e-12, abs=1e-9)
            # and within SPIN_RTOL of a run at 4x the steps (RK4: its error ~ 1/15 the change)
            assert abs(frame[name][i] - float(finer[name])) <= ap.SPIN_RTOL * scale
    alone = ap.simulate_turbine([OVERSPUN])
    assert alone["rk4_steps"][0] == steps[1]
    assert alone["turbine_work_j"][0] == frame["turbine_work_j"][1]


@pytest.mark.calibrated
def test_sizing_refines_its_steps_like_the_spin_up():
    """Sizing and the sized spin-up share one step count, doubled until two runs agree: a
    sized height within the tolerance of the height at 4x the steps; OVERSPUN, out of reach at
    120 rad/s, keeps the tallest rotor's spin-up, which refines exactly as simulate_turbine's."""
    sized = ap.size_turbine([{}, OVERSPUN], target_omega=120.0, max_height=2.0)
    assert list(sized["status"]) == ["solved", "unreachable"]
    assert sized["rk4_steps"][0] == 450 and sized["rk4_steps"][1] > 900
    finer = ap.size_turbine([{}], target_omega=120.0, max_height=2.0, n_steps=900)
    assert finer["rk4_steps"][0] == 1800
    assert abs(sized["height_m"][0] - finer["height_m"][0]) <= 1e-4
    tallest = ap.simulate_turbine([{**OVERSPUN, "turbine.height": 2.0}])
    assert tallest["rk4_steps"][0] == sized["rk4_steps"][1]
    for name in ("omega_final_rad_s", "turbine_work_j", "cp_mean"):
        assert sized[name][1] == pytest.approx(tallest[name][0], rel=1e-12)


@pytest.mark.calibrated
def test_float32_spin_up_over_max_steps_keeps_float32_accuracy():
    """At MAX_STEPS steps in float32 the speed and the integrals stay within 2e-7 of float64
    (Kahan-compensated sums); plain float32 sums drifted by up to 4.5e-3 (turbine work of
    OVERSPUN) and 1.6e-4 (final speed of an hour-long spin-up)."""
    table = td.build_table([OVERSPUN, {"approach.time": 3600.0, "turbine.height": 0.3}])
    target = np.full(2, np.inf)
    single = ap.spin_fixed_steps(table, target, np.dtype("float32"), ap.MAX_STEPS, 16)
    double = ap.spin_fixed_steps(table, target, np.dtype("float64"), ap.MAX_STEPS, 16)
    for name in ("omega_final_rad_s", "turbine_work_j", "resisting_work_j", "cp_mean"):
        np.testing.assert_allclose(single[name], double[name], rtol=1e-6, err_msg=name)


def test_history_is_the_fixed_count_spin_up_and_says_when_it_is_unstable():
    """turbine_history at 450 steps: the default design's speed ends where simulate_turbine's
    does (which keeps 450 steps for it), starts at omega0, and its times span the budget; STIFF,
    whose step is too long at 450, is marked unstable in the history too."""
    history = ap.turbine_history([{}, STIFF], n_steps=450)
    assert history["omega_rad_s"].shape == (2, 451)
    assert list(history["status"]) == ["ok", "unstable"]
    spun = ap.simulate_turbine([{}])
    assert spun["rk4_steps"][0] == 450
    assert history["omega_rad_s"][0, -1] == pytest.approx(spun["omega_final_rad_s"][0], rel=1e-12)
    assert history["omega_rad_s"][0, 0] == 0.0
    np.testing.assert_allclose(history["time_s"][:, -1], [45.0, STIFF["approach.time"]])


def test_step_doubling_stops_each_row_at_its_first_agreeing_pair_or_at_max_steps():
    """Rows whose result stops changing at 450, 900 and 3600 steps keep 900, 1800 and 7200 (the
    first pair that agrees); a row that never settles ends at MAX_STEPS, not converged. Only
    the rows still pending run again."""
    settles_at = np.array([450, 900, 3600, 10**9])
    calls = []

    def evaluate(rows, steps):
        rows = np.arange(4) if rows is None else rows
        calls.append((tuple(rows), steps))
        return {"value": np.minimum(steps, settles_at[rows]).astype(float)}

    def agree(coarse, fine, rows):
        return coarse["value"] == fine["value"]

    out = ap.refine_steps(evaluate, 4, 225, agree)
    assert list(out["rk4_steps"]) == [900, 1800, 7200, ap.MAX_STEPS]
    assert list(out["converged"]) == [True, True, True, False]
    assert list(out["value"][:3]) == [450.0, 900.0, 3600.0]
    assert calls[:4] == [((0, 1, 2, 3), 225), ((0, 1, 2, 3), 450), ((0, 1, 2, 3), 900),
                         ((1, 2, 3), 1800)]  # fmt: skip
    assert calls[-1] == ((3,), ap.MAX_STEPS)


def test_energy_balance_of_the_spin_up():
    """1/2 I (w_T^2 - w_0^2) = rotor work - resisting work. The works are integrated by the same
    RK4 stages as omega, fourth order: 5.8e-12 relative at 450 steps, 16x less at 900 (the
    trapezoid rules over the steps they replaced gave 3.5e-6, second order)."""
    p = design(**{"turbine.height": 0.8, "approach.omega0": 3.0})
    errors = []
    for n in (450, 900):
        metrics, _ = ap.spin_up(p, jnp.inf, n)
        kinetic = 0.5 * float(p.tyre.inertia) * (float(metrics["omega_final_rad_s"]) ** 2 - 9.0)
        work = float(metrics["turbine_work_j"] - metrics["resisting_work_j"])
        errors.append(abs(work - kinetic) / kinetic)
    assert errors[0] < 1e-10
    assert 12 < errors[0] / errors[1] < 20


def test_rotor_curve_and_configurations():
    """C_p,max ~ 0.19 near TSR 0.85 for two blades (MODEL.md 13); three blades weaker, two
    stages and a shield stronger; the best overlap is the reference; C_t = C_p / TSR."""
    tsr = jnp.linspace(0.0, 1.7, 1701)
    p = design()
    omega = tsr * p.approach.air_speed / (0.5 * p.turbine.diameter)
    out = ap.turbine_output(p, p.approach.air_speed, omega)
    best = int(jnp.argmax(out["cp"]))
    assert float(out["cp"][best]) == pytest.approx(0.19, abs=0.01)
    assert float(tsr[best]) == pytest.approx(0.85, abs=0.01)
    np.testing.assert_allclose(out["cp"][1:] / out["tsr"][1:], out["ct"][1:], rtol=1e-12)
    power = out["torque_n_m"] * omega
    np.testing.assert_allclose(power, out["cp"] * out["wind_power_w"], rtol=1e-12, atol=1e-9)

    def cp_max(**values):
        q = design(**values)
        w = tsr * q.approach.air_speed / (0.5 * q.turbine.diameter)
        return float(jnp.max(ap.turbine_output(q, q.approach.air_speed, w)["cp"]))

    base = cp_max()
    assert cp_max(**{"turbine.blades": 3}) < base
    assert cp_max(**{"turbine.stages": 2}) > base
    assert cp_max(**{"turbine.shield": 1}) > base
    assert cp_max(**{"turbine.overlap": 0.0}) < base > cp_max(**{"turbine.overlap": 0.4})


def test_wheel_aero_forces_follow_the_spec():
    p = design()
    u, omega = 80.7, 60.0
    f = ap.wheel_aero(p, u, omega)
    radius, width = 0.6223, 0.4826
    assert float(f["drag_n"]) == pytest.approx(0.5 * 1.225 * 0.58 * 2 * radius * width * u**2)
    side = 0.5 * 1.225 * 0.05 * 2 * math.pi * radius**4 * omega**2
    assert float(f["side_drag_n"]) == pytest.approx(side)
    lift = 0.05 * 2 * 1.225 * math.pi * radius**2 * omega * u * width
    assert float(f["lift_n"]) == pytest.approx(lift)
    shaft = math.hypot(184.4 * 9.81 + lift, float(f["drag_n"]))
    assert float(f["shaft_load_n"]) == pytest.approx(shaft)
    resisting = (side + 0.0015 * shaft) * 0.8 * 0.255
    assert float(f["resisting_torque_n_m"]) == pytest.approx(resisting, rel=1e-12)
    # the required torque of a constant acceleration peaks at the target: I dw/dt + resistance
    req = ap.required_torque(p, omega)
    assert float(req["peak_n_m"]) == pytest.approx(31.4 * omega / 45.0 + resisting, rel=1e-12)


def test_final_speed_derivative_in_height_matches_finite_differences():
    p = design()

    def final(h):
        return ap.spin_up(ap.with_height(p, h), jnp.inf, 450)[0]["omega_final_rad_s"]

    h = jnp.asarray(0.3)
    _, slope = jax.jvp(final, (h,), (jnp.ones_like(h),))
    fd = (final(h + 1e-5) - final(h - 1e-5)) / 2e-5
    assert float(slope) == pytest.approx(float(fd), rel=1e-7)


def test_sizing_agrees_with_a_brute_force_scan_of_heights():
    rows = [{}, {"turbine.blades": 3, "approach.air_speed": 70.0},
            {"turbine.stages": 2, "turbine.shield": 1, "approach.time": 30.0}]  # fmt: skip
    target = 40.0
    sized = ap.size_turbine(rows, target_omega=target, tolerance=1e-5)
    assert (sized["status"] == "solved").all()
    assert (sized["omega_final_rad_s"] >= target).all()  # the safe end of the bracket
    heights = np.linspace(0.0, 2.0, 20_001)  # 1e-4 m apart
    kernel = jax.jit(jax.vmap(lambda p, h: ap.spin_up(ap.with_height(p, h), jnp.inf, 450)[0]))
    for i, row in enumerate(rows):
        p = design(**row)
        batch = jax.tree.map(lambda x: jnp.full(heights.size, x), p)
        final = np.asarray(kernel(batch, jnp.asarray(heights))["omega_final_rad_s"])
        brute = heights[np.argmax(final >= target)]
        assert sized["height_m"][i] == pytest.approx(brute, abs=1e-4 + 1e-5)


def test_sizing_statuses():
    """Solved; safe at zero (a wheel spun to 50 rad/s loses < 10 rad/s to drag in 1 s); out of
    reach within 1 m of rotor in 1 s."""
    sized = ap.size_turbine(
        [{}, {"approach.omega0": 50.0, "approach.time": 1.0}, {"approach.time": 1.0}],
        target_omega=40.0,
        max_height=1.0,
    )
    assert list(sized["status"]) == ["solved", "safe_at_zero", "unreachable"]
    assert sized["height_m"][1] == 0.0
    assert np.isnan(sized["height_m"][2])  # no height, and the tallest rotor falls short
    assert sized["omega_final_rad_s"][2] < 40.0
    # a target above the runaway speed of the rotor is out of reach at any height
    runaway = 1.7 * 80.7 / 0.255
    far = ap.size_turbine([{}], target_omega=runaway * 1.01, max_height=5.0)
    assert far["status"][0] == "unreachable"


def test_sized_rotor_keeps_the_touchdown_below_t_crit():
    """The chain: minimum pre-spin -> target speed -> height -> touchdown with the rotor's
    torque on: the peak is at or below t_crit + 1 K (the solvers return safe ends)."""
    landings = [
        {},
        {"sink_rate": 3.0, "turbine.blades": 3},
        {"sink_rate": 3.5, "spin_torque": 500.0},
    ]
    frame = ap.turbine_for_landing(landings)
    assert (frame["status"] == "ok").all()
    assert (frame["prespin_status"] == "solved").all()
    assert (frame["peak_temp_c"] <= 200.0 + 1.0).all()
    assert (frame["omega_final_rad_s"] >= frame["target_omega_rad_s"]).all()
    assert (frame["spin_torque_n_m"] > 0).all()
    # the rotor's own torque after contact helps: without it the same pre-spin is hotter
    # (the third row's own drive torque stays on in both: the rotor's adds to it)
    torques = [row.get("spin_torque", 0.0) for row in landings]
    without = td.simulate(
        [{"sink_rate": s, "prespin": p, "spin_torque": q}
         for s, p, q in zip(frame["sink_rate"], frame["prespin_final"], torques, strict=True)]
    )  # fmt: skip
    assert (without["peak_temp_c"].to_numpy() >= frame["peak_temp_c"].to_numpy() - 1e-3).all()


@pytest.mark.parametrize(
    "row, message",
    [
        (
            {"turbine.diameter": 0.0},
            "turbine.diameter = 0.0 is out of range: must be in (0, 2.5] m",
        ),
        ({"turbine.height": -0.1}, "turbine.height = -0.1 is out of range"),
        ({"turbine.overlap": 0.6}, "turbine.overlap = 0.6 is out of range: must be in [0, 0.5]"),
        ({"turbine.blades": 4}, "turbine.blades = 4 is out of range: must be an integer in [2, 3]"),
        ({"turbine.stages": 1.5}, "turbine.stages = 1.5 is not an integer"),
        ({"approach.time": 0.0}, "approach.time = 0.0 is out of range"),
    ],
)
def test_bad_geometry_is_refused_before_any_work(row, message):
    with pytest.raises(td.InputError, match=message.replace("(", r"\(").replace(")", r"\)")
                       .replace("[", r"\[").replace("]", r"\]")):  # fmt: skip
        ap.simulate_turbine([row])


def test_sizing_options_are_checked():
    """Each message names the argument as the caller spelled it."""
    with pytest.raises(td.InputError, match="max_height = 0"):
        ap.size_turbine([{}], target_omega=40.0, max_height=0.0)
    with pytest.raises(td.InputError, match=r"^tolerance = 0 is not allowed: must be in \(0, 0.1"):
        ap.size_turbine([{}], target_omega=40.0, tolerance=0)
    with pytest.raises(td.InputError, match=r"^height_tolerance = 0.5 is not allowed"):
        td.turbine_for_landing([{}], height_tolerance=0.5)
    with pytest.raises(td.InputError, match="target_omega"):
        ap.size_turbine([{}], target_omega=-1.0)
    with pytest.raises(td.InputError, match="needs target_omega or target_prespin"):
        ap.size_turbine([{}])


def test_cli_turbine_modes(capsys):
    assert main(["turbine", "--height", "0.3,0.6", "--format", "json"]) == 0
    rows = __import__("json").loads(capsys.readouterr().out)
    assert [r["turbine.height"] for r in rows] == [0.3, 0.6]
    assert rows[1]["omega_final_rad_s"] > rows[0]["omega_final_rad_s"]
    api = ap.simulate_turbine([{"turbine.height": 0.3}, {"turbine.height": 0.6}])
    assert rows[0]["omega_final_rad_s"] == pytest.approx(api["omega_final_rad_s"][0], rel=1e-6)

    assert main(["turbine", "--target-prespin", "0.3", "--blades", "2,3", "--shield", "no,yes",
                 "--format", "csv"]) == 0  # fmt: skip
    import io

    import pandas as pd

    sized = pd.read_csv(io.StringIO(capsys.readouterr().out))
    assert list(sized["status"]) == ["solved", "solved"]
    assert {"omega_final_rad_s", "time_to_target_s", "height_m", "cp_mean",
            "torque_mean_n_m"} <= set(sized.columns)  # fmt: skip
    target = 0.3 * 75.6 / 0.6223
    assert sized["target_omega_rad_s"][0] == pytest.approx(target)

    assert main(["turbine", "--shield", "maybe"]) == 2
    assert "--shield = 'maybe' is not allowed: must be yes or no" in capsys.readouterr().err
    assert main(["turbine", "--target-prespin", "min", "--height", "0.3"]) == 2
    assert "leave out --height" in capsys.readouterr().err
    assert main(["turbine", "--target-prespin", "min", "--p-max", "2.5"]) == 2
    assert "p_max = 2.5 is not allowed: must be in (0, 2]" in capsys.readouterr().err


def test_turbine_sweep_file_writes_parquet(tmp_path, capsys):
    spec = tmp_path / "turbines.toml"
    spec.write_text(
        'name = "turbines"\n[axes]\n"turbine.blades" = {values = [2, 3]}\n'
        '"approach.air_speed" = {values = [70, 90]}\n'
    )
    out = tmp_path / "out"
    assert main(["turbine", str(spec), "--out", str(out), "--target-omega", "30",
                 "--quiet"]) == 0  # fmt: skip
    capsys.readouterr()
    frame = td.read_dataset(out)
    assert len(frame) == 4 and frame["ok"].all()
    expected = ap.size_turbine(
        [{"turbine.blades": b, "approach.air_speed": u} for b in (2, 3) for u in (70, 90)],
        target_omega=30.0,
        precision="float32",
    )
    np.testing.assert_allclose(frame["height_m"], expected["height_m"], rtol=1e-5)
    # heights in the file: those rotors are simulated, the target only times them
    spec.write_text('name = "rotors"\n[axes]\n"turbine.height" = {values = [0.05, 0.8]}\n')
    out = tmp_path / "simulated"
    assert main(["turbine", str(spec), "--out", str(out), "--target-omega", "30",
                 "--quiet"]) == 0  # fmt: skip
    capsys.readouterr()
    simulated = td.read_dataset(out)
    assert list(simulated["turbine.height"]) == [0.05, 0.8]
    assert list(simulated["reached_target"]) == [False, True]
    assert dataclasses.is_dataclass(td.Params())  # the pytree still builds with the new groups
