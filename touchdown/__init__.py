"""touchdown: aircraft main-landing-gear touchdown, tread heating and wear, in JAX.

Public API (everything else may change):

- :func:`simulate` / :func:`simulate_history`: run scenarios, get a DataFrame / time histories.
- :func:`simulate_rig`: laboratory rig tests (constant load, sliding speed, held slip).
- :func:`min_prespin`: the smallest pre-spin keeping the peak tread temperature below t_crit.
- :func:`simulate_turbine`, :func:`size_turbine`, :func:`turbine_for_landing`: the approach
  phase, a Savonius rotor on the rim spinning the wheel up before touchdown (docs/approach.md).
- :func:`calibrate`, :func:`validate`, :func:`read_reference`: fit parameters to reference
  results and compare with them.
- :func:`build_table`: the resolved, validated design table behind a call.
- :func:`load_spec`, :func:`run_sweep`, :func:`read_dataset`, :func:`read_history`: sweeps from
  TOML definitions into parquet datasets, and reading them back.
- :func:`batched_kernel`, :func:`simulate_scenario`, :class:`Params`, :class:`Config`: the pure
  JAX functions and pytrees, for gradients and custom batching; :func:`params_batch` stacks a
  table's rows into a ``Params`` batch, :func:`params_from_flat` / :func:`params_to_flat` convert
  between ``Params`` and dotted parameter names.
- :func:`compile_small_loops_whole`: before the first computation, the XLA:CPU loop setting the
  command line uses (docs/sweeps.md, Devices).
- :data:`REGISTRY`, :data:`SURFACES`: parameter metadata (dotted names, units, ranges) and
  runway surfaces. :class:`InputError`: raised on bad input.
"""

from importlib.metadata import PackageNotFoundError, version

from touchdown.approach import simulate_turbine, size_turbine, turbine_for_landing
from touchdown.batch import (
    batched_kernel,
    compile_small_loops_whole,
    params_batch,
    simulate,
    simulate_history,
)
from touchdown.calibrate import calibrate, read_reference, validate
from touchdown.params import REGISTRY, Config, Params, params_from_flat, params_to_flat
from touchdown.prespin import min_prespin
from touchdown.rig import simulate_rig
from touchdown.scenarios import InputError, build_table, load_param_file, preset_names
from touchdown.simulate import EXTRA_METRICS, METRICS, STATUS_NAMES, simulate_scenario
from touchdown.surfaces import SURFACES
from touchdown.sweep import load_spec, read_dataset, read_history, run_sweep

try:
    __version__ = version("touchdown")
except PackageNotFoundError:  # running from a source tree
    __version__ = "0+unknown"

__all__ = [
    "EXTRA_METRICS",
    "METRICS",
    "REGISTRY",
    "STATUS_NAMES",
    "SURFACES",
    "Config",
    "InputError",
    "Params",
    "batched_kernel",
    "build_table",
    "calibrate",
    "compile_small_loops_whole",
    "load_param_file",
    "load_spec",
    "min_prespin",
    "params_batch",
    "params_from_flat",
    "params_to_flat",
    "preset_names",
    "read_dataset",
    "read_history",
    "read_reference",
    "run_sweep",
    "simulate",
    "simulate_history",
    "simulate_rig",
    "simulate_scenario",
    "simulate_turbine",
    "size_turbine",
    "turbine_for_landing",
    "validate",
]
