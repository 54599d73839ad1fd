"""Shared by the notebooks: TOUCHDOWN_SMALL=1 (CI) picks a coarse grid and few rows."""

import os
from pathlib import Path

SMALL = os.environ.get("TOUCHDOWN_SMALL") == "1"
#: numerics overrides: coarse in CI, the default resolution otherwise
NUMERICS = {"numerics.n_theta": 64, "numerics.n_z": 12} if SMALL else {}
FIGURES = Path(os.environ.get("TOUCHDOWN_FIGURES", Path(__file__).resolve().parent / "figures"))
