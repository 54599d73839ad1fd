"""The minimum pre-spin solver against brute force on a dense grid of pre-spin."""

import numpy as np
import pytest

import touchdown as td
from touchdown.prespin import min_prespin

SMALL = {"numerics.n_theta": 64, "numerics.n_z": 12, "numerics.t_end": 0.12}
LANDINGS = [
    {"sink_rate": 2.5, "speed": 75.6},
    {"sink_rate": 4.0, "speed": 90.0},
    {"sink_rate": 1.5, "speed": 60.0, "spin_torque": 2000.0},  # drive torque kept on
]


def test_solver_agrees_with_a_dense_scan():
    t_crit, tolerance = 120.0, 1e-3
    solved = min_prespin(LANDINGS, t_crit=t_crit, tolerance=tolerance, overrides=SMALL)
    assert list(solved["status"]) == ["solved"] * 3
    assert solved["converged"].all()
    grid = np.linspace(0.0, 1.0, 401)  # 0.0025 apart
    for i, landing in enumerate(LANDINGS):
        rows = [{**landing, "prespin": p} for p in grid]
        peak = td.simulate(rows, overrides=SMALL)["peak_temp_c"].to_numpy()
        first_safe = grid[np.argmax(peak <= t_crit)]
        p = solved["min_prespin"][i]
        # the threshold lies in (first_safe - step, first_safe]; the solver's within tol above it
        assert first_safe - 0.0025 - tolerance <= p <= first_safe + tolerance, (i, p, first_safe)
        assert solved["peak_temp_at_min_c"][i] <= t_crit + 1e-9
        check = td.simulate([{**landing, "prespin": p - 2 * tolerance}], overrides=SMALL)
        assert check["peak_temp_c"][0] > t_crit  # and just below it the tread is too hot


def test_safe_and_unreachable_rows_are_reported():
    rows = [{"sink_rate": 0.5, "speed": 55.0}, {"sink_rate": 2.5, "speed": 75.6}]
    hot = min_prespin(rows[1:], t_crit=60.0, p_max=0.05, overrides=SMALL).iloc[0]
    assert hot["status"] == "unreachable"
    assert np.isnan(hot["min_prespin"]) and np.isnan(hot["omega0_at_min_rad_s"])  # no minimum
    assert not hot["converged"] and hot["peak_temp_at_min_c"] > 60  # the peak at p_max
    cool = min_prespin(rows[:1], t_crit=400.0, overrides=SMALL).iloc[0]
    assert cool["status"] == "safe_at_zero" and cool["min_prespin"] == 0.0 and cool["converged"]


def test_a_minimum_whose_tread_still_skids_at_t_end_is_not_settled_not_solved():
    """A light landing (0.5 m/s sink) is still skidding at SMALL's 0.12 s at its minimum: its
    peak may yet rise, so the answer is not trusted (it was `solved`). Run to 0.3 s it settles,
    and needs more pre-spin (0.054 against 0.045). On the shipped map at the default 0.2 s, 44
    of 451 solved rows were still skidding, their minima up to 0.098 low against t_end 0.3 s."""
    light = [{"sink_rate": 0.5, "speed": 95.0}]
    row = min_prespin(light, t_crit=150.0, overrides=SMALL).iloc[0]
    assert row["status"] == "not_settled" and not row["converged"] and not row["ok"]
    assert row["peak_temp_at_min_c"] <= 150.0  # safe up to t_end, and reported so
    at_min = td.simulate([{**light[0], "prespin": row["min_prespin"]}], overrides=SMALL)
    assert at_min["status"][0] == "not_settled"
    longer = min_prespin(light, t_crit=150.0, overrides={**SMALL, "numerics.t_end": 0.3}).iloc[0]
    assert longer["status"] == "solved" and longer["min_prespin"] > row["min_prespin"]


def test_the_default_range_reaches_over_spin():
    # MODEL.md section 12: p_max = 1.5 by default; a rim-only pre-spin can need more than 1
    rim_only = {**SMALL, "tyre.wheel_model": "ring", "tyre.prespin_mode": "rim_only"}
    peak = td.simulate([{"prespin": 1.0}, {"prespin": 1.5}], overrides=rim_only)["peak_temp_c"]
    t_crit = 0.5 * (peak[0] + peak[1])  # too hot at 1, safe at 1.5
    over = min_prespin([{}], t_crit=t_crit, overrides=rim_only).iloc[0]
    assert over["status"] == "solved" and 1.0 < over["min_prespin"] < 1.5
    assert over["peak_temp_at_min_c"] <= t_crit
    capped = min_prespin([{}], t_crit=t_crit, p_max=1.0, overrides=rim_only).iloc[0]
    assert capped["status"] == "unreachable" and np.isnan(capped["min_prespin"])
    assert capped["peak_temp_at_min_c"] == pytest.approx(peak[0], abs=1e-3)  # the peak at p_max


def test_both_prespin_modes_side_by_side_and_bad_input(capsys):
    ring = {**SMALL, "tyre.wheel_model": "ring"}
    out = min_prespin(
        LANDINGS[:1], t_crit=120.0, prespin_modes=("whole", "rim_only"), overrides=ring
    )
    whole, rim_only = out.iloc[0], out.iloc[1]
    assert (whole["tyre.prespin_mode"], rim_only["tyre.prespin_mode"]) == ("whole", "rim_only")
    # a rim that shares its momentum with a tread at rest needs more pre-spin
    assert rim_only["min_prespin"] > whole["min_prespin"]
    with pytest.raises(td.InputError, match="needs tyre.wheel_model = 'ring'"):
        min_prespin(LANDINGS[:1], prespin_modes=("rim_only",), overrides=SMALL)
    with pytest.raises(
        td.InputError, match=r"tolerance = 0.0 is not allowed: must be in \(0, 0.1\]"
    ):
        min_prespin(LANDINGS[:1], tolerance=0.0)
    # a mode that is not one was solved as `whole` and labelled with its own name
    with pytest.raises(td.InputError, match="tyre.prespin_mode = 'spin' is not allowed"):
        min_prespin(LANDINGS[:1], prespin_modes=("whole", "spin"), overrides=SMALL)
    from touchdown.cli import main

    assert main(["prespin", "--modes", "whole,spin"]) == 2
    assert "--modes: tyre.prespin_mode = 'spin' is not allowed" in capsys.readouterr().err
    assert main(["prespin", "--modes", "whole,rim_only,whole"]) == 2  # was solved twice
    assert "--modes = whole,rim_only,whole names whole twice" in capsys.readouterr().err


def test_prespin_sweep_writes_a_dataset_with_both_modes(tmp_path):
    from touchdown.cli import main
    from touchdown.sweep import read_dataset

    spec = tmp_path / "map.toml"
    spec.write_text(
        '[fixed]\n"numerics.n_theta" = 64\n"numerics.n_z" = 12\n"numerics.t_end" = 0.12\n'
        '"tyre.wheel_model" = "ring"\n[axes.sink_rate]\nvalues = [1.5, 3.0]\n'
    )
    out = tmp_path / "out"
    argv = ["prespin", str(spec), "--out", str(out), "--t-crit", "120", "--quiet"]
    assert main([*argv, "--modes", "whole,rim_only"]) == 0
    frame = read_dataset(out)
    assert len(frame) == 4 and sorted(frame["case_id"]) == [0, 0, 1, 1]
    assert set(frame["tyre.prespin_mode"]) == {"whole", "rim_only"}
    assert frame["ok"].all()
    bad = tmp_path / "with_prespin.toml"
    bad.write_text("[axes.prespin]\nvalues = [0.0, 0.5]\n")
    assert main(["prespin", str(bad), "--out", str(tmp_path / "bad")]) == 2


def test_robust_design_matches_the_quantile_of_per_row_minima():
    from touchdown.prespin import design_prespin

    rng = np.random.default_rng(5)
    draws = zip(rng.uniform(1, 4, 60), rng.uniform(60, 90, 60), strict=True)
    landings = [{"sink_rate": float(s), "speed": float(v)} for s, v in draws]
    population, fresh = landings[:40], landings[40:]
    target, t_crit = 0.1, 120.0  # 10 %: a 1 % target needs a population of thousands
    design = design_prespin(
        population, t_crit=t_crit, target=target, sharpness=0.5, check=fresh, overrides=SMALL
    )
    minima = min_prespin(population, t_crit=t_crit, overrides=SMALL)["min_prespin"].to_numpy()
    # where peak temperature falls monotonically with p, exceedance <= target at x means x is at
    # least the (1 - target) quantile of the per-row minima
    np.testing.assert_allclose(design["setting"], np.quantile(minima, 1 - target), atol=0.02)
    np.testing.assert_allclose(design["smooth_exceedance"], target, rtol=1e-6)
    assert abs(design["exceedance"] - target) <= 1 / 40 + 1e-12
    assert design["check_rows"] == 20 and 0.0 <= design["check_exceedance"] <= 0.3
    curve = design["curve"]["exceedance"].to_numpy()
    assert curve[0] == 1.0 and curve[-1] == 0.0 and np.all(np.diff(curve) <= 0)


def test_bracketed_search_on_an_analytic_function():
    """The shared search (touchdown._roots) on g(x) = c - x^2 per row: the safe end of a closed
    bracket within the tolerance above sqrt(c), and the three other statuses."""
    import jax.numpy as jnp

    from touchdown import _roots

    c = jnp.asarray([0.3, 0.0, 2.0, 0.7])  # solved, safe at the start, unreachable, solved
    grid = jnp.linspace(0.0, 1.0, 6)

    def g_and_slope(x):
        return c - x**2, -2.0 * x

    scanned = c[:, None] - grid[None, :] ** 2
    x, g, iterations, status = _roots.search(g_and_slope, grid, scanned, 1e-6, 30)
    solved, start, unreachable = _roots.SOLVED, _roots.SAFE_AT_START, _roots.UNREACHABLE
    assert status.tolist() == [solved, start, unreachable, solved]
    for i in (0, 3):
        root = float(jnp.sqrt(c[i]))
        assert root <= float(x[i]) <= root + 1e-6  # the safe end, within the tolerance
        assert float(g[i]) <= 0.0
    assert float(x[1]) == 0.0 and float(x[2]) == 1.0
    assert int(iterations.max()) < 30


def test_bracketed_search_returns_the_aux_value_of_its_answer():
    """The value carried beside g (the pre-spin solver's touchdown status) is the one computed at
    the returned x, for every status: here aux(x) = 10 x, so a value kept from an unsafe trial, or
    a scan point other than the answer, shows as a mismatch."""
    import jax.numpy as jnp

    from touchdown import _roots

    c = jnp.asarray([0.3, 0.0, 2.0, 0.7, 0.04])  # solved, at the start, unreachable, solved x 2
    grid = jnp.linspace(0.0, 1.0, 6)

    def g_slope_aux(x):
        return c - x**2, -2.0 * x, 10.0 * x

    scanned = c[:, None] - grid[None, :] ** 2
    aux_grid = jnp.broadcast_to(10.0 * grid, scanned.shape)
    x, g, _, status, aux = _roots.search(g_slope_aux, grid, scanned, 1e-6, 30, aux_grid)
    assert status.tolist()[:3] == [_roots.SOLVED, _roots.SAFE_AT_START, _roots.UNREACHABLE]
    np.testing.assert_array_equal(aux, 10.0 * x)
    bare = _roots.search(lambda x: g_slope_aux(x)[:2], grid, scanned, 1e-6, 30)
    for with_aux, without in zip((x, g, status), (bare[0], bare[1], bare[3]), strict=True):
        np.testing.assert_array_equal(with_aux, without)  # carrying aux changes nothing else


def test_bracketed_search_on_a_convex_function_with_roots_next_to_grid_points():
    """g(x) = exp(-5 x) - c, convex like the peak temperature in the pre-spin: Newton from the
    safe end overshoots past the bracket where the root lies just above a grid point. The chord
    through the scanned ends lands next to it; bisection fallbacks took 7-11 evaluations here."""
    import jax.numpy as jnp

    from touchdown import _roots

    roots = jnp.asarray([0.2003, 0.35, 0.6 + 1e-5, 0.9999])
    c = jnp.exp(-5.0 * roots)
    grid = jnp.linspace(0.0, 1.0, 6)

    def g_and_slope(x):
        return jnp.exp(-5.0 * x) - c, -5.0 * jnp.exp(-5.0 * x)

    scanned = jnp.exp(-5.0 * grid[None, :]) - c[:, None]
    x, g, iterations, status = _roots.search(g_and_slope, grid, scanned, 1e-6, 30)
    assert (status == _roots.SOLVED).all()
    assert (g <= 0.0).all()
    # the safe end within the tolerance above each root (float32: a few ulps of slack)
    assert ((x >= roots - 1e-7) & (x <= roots + 1e-6 + 1e-7)).all(), x
    assert int(iterations.max()) <= 5, iterations
