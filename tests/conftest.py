"""Test numerics: float64 available and strict dtype promotion, so that any silent mixing of
float32 and float64 inside the model fails loudly (the diffrax/equinox conftest habit). Two
virtual CPU devices, as the command line gives a 2-core machine, so that sharded runs are tested,
and XLA:CPU's small-loop size raised as the command line raises it."""

import jax
import pytest

from touchdown.batch import compile_small_loops_whole

compile_small_loops_whole()
jax.config.update("jax_num_cpu_devices", 2)
jax.config.update("jax_enable_x64", True)
jax.config.update("jax_numpy_dtype_promotion", "strict")


@pytest.fixture(scope="session")
def small():
    """A coarse but converged-enough configuration for tests that run many simulations."""
    return {
        "numerics.n_theta": 64,
        "numerics.n_z": 12,
        "numerics.t_end": 0.12,
    }


@pytest.fixture(autouse=True)
def physical_preset(monkeypatch, request):
    """Tests run on the physical-estimate preset whose numbers they quote (inertia 31.4 kg m^2,
    rigid wheel); tests of the calibrated preset ask for it by name or mark `calibrated`."""
    if request.node.get_closest_marker("calibrated") is None:
        from touchdown import scenarios

        monkeypatch.setitem(scenarios.PRESET_ALIASES, "default", "b747-400")
