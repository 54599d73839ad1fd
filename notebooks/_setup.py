"""Shared by the notebooks: TOUCHDOWN_SMALL=1 (CI) picks a coarse grid and few rows. Importing it
starts JAX as the command line does: one CPU device per core and XLA:CPU compiling the mechanical
sub-step loop whole (docs/sweeps.md, Devices; nothing changes once JAX has started)."""

import os
from pathlib import Path

from touchdown.cli import start_devices

start_devices(None)

SMALL = os.environ.get("TOUCHDOWN_SMALL") == "1"
#: numerics overrides: coarse in CI, the default resolution otherwise
NUMERICS = {"numerics.n_theta": 64, "numerics.n_z": 12} if SMALL else {}
FIGURES = Path(os.environ.get("TOUCHDOWN_FIGURES", Path(__file__).resolve().parent / "figures"))
