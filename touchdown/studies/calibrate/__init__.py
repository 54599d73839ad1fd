"""Calibration and validation against reference results (``touchdown calibrate`` / ``validate``).

:mod:`.references` reads reference sets and puts model and reference side by side
(:func:`validate`); :mod:`.objective` is the loss through the simulator; :mod:`.fit` runs the fit
(optax L-BFGS), its covariance and the parameter file it writes.
"""

from touchdown.studies.calibrate.fit import calibrate, fit_uncertainty
from touchdown.studies.calibrate.objective import Objective, objective
from touchdown.studies.calibrate.references import (
    DEFAULT_METRICS,
    read_reference,
    reference_table,
    validate,
)

__all__ = [
    "DEFAULT_METRICS",
    "Objective",
    "calibrate",
    "fit_uncertainty",
    "objective",
    "read_reference",
    "reference_table",
    "validate",
]
