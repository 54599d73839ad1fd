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
    assert hot["min_prespin"] == 0.05 and not hot["converged"] and hot["peak_temp_at_min_c"] > 60
    cool = min_prespin(rows[:1], t_crit=400.0, overrides=SMALL).iloc[0]
    assert cool["status"] == "safe_at_zero" and cool["min_prespin"] == 0.0 and cool["converged"]


def test_both_prespin_modes_side_by_side_and_bad_input():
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
