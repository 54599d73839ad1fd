"""Shared by the notebooks: TOUCHDOWN_SMALL=1 (CI) picks a coarse grid and few rows. Importing it
starts JAX as the command line does: one CPU device per core, XLA:CPU compiling the mechanical
sub-step loop whole and the persistent compilation cache (docs/sweeps.md, Devices and Start-up;
the device settings change nothing once JAX has started)."""

import os
from pathlib import Path

from touchdown.execution import runtime

runtime.start()

SMALL = os.environ.get("TOUCHDOWN_SMALL") == "1"
#: numerics overrides: coarse in CI, the default resolution otherwise
NUMERICS = {"numerics.n_theta": 64, "numerics.n_z": 12} if SMALL else {}
FIGURES = Path(os.environ.get("TOUCHDOWN_FIGURES", Path(__file__).resolve().parent / "figures"))
