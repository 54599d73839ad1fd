"""The one vocabulary of row outcomes, shared by the touchdown kernel, the solvers and the sizing.

A row's ``status`` column holds the lower-case name of one member; the kernels compute the int32
code. Codes are fixed once given (datasets store the names, tests and benchmarks may read the
codes), so new physics appends members at the end.
"""

from __future__ import annotations

import enum

import numpy as np


class Status(enum.IntEnum):
    """What happened to one row (docs/model.md §10)."""

    #: a touchdown, rig slide or spin-up that ran to its end with finite results
    OK = 0
    #: a time step beyond its explicit stability limit: the row was not run (or is not to be read)
    UNSTABLE = 1
    #: the state became non-finite
    NAN = 2
    #: the tread still slips at the end of the simulated time (the peak may still rise)
    NOT_SETTLED = 3
    #: a solver found the smallest safe value inside its range
    SOLVED = 4
    #: already safe at the start of the solver's range (no pre-spin, no rotor needed)
    SAFE_AT_ZERO = 5
    #: not safe anywhere in the solver's range
    UNREACHABLE = 6
    #: the iteration (or the step doubling) ran out before its tolerance
    NOT_CONVERGED = 7
    #: a chain's later stage that did not run because an earlier one has no answer
    NOT_SIZED = 8
    #: still slipping at the end with the runway's water carrying the whole load (full dynamic
    #: hydroplaning at the ground speed: the wheel may not spin up before the aircraft slows)
    HYDROPLANING = 9
    #: a long sweep's row whose values, each allowed alone, are refused together (not run)
    REFUSED = 10

    @property
    def label(self) -> str:
        """The name written in a row's ``status`` column, e.g. ``not_settled``."""
        return self.name.lower()


#: labels indexed by code
LABELS = np.asarray([s.label for s in Status], dtype=object)

#: the statuses whose row holds a usable answer (the ``ok`` column)
GOOD = (Status.OK, Status.SOLVED, Status.SAFE_AT_ZERO)


def labels(codes) -> np.ndarray:
    """Status labels of an array of codes (object array of strings)."""
    return LABELS[np.asarray(codes, dtype=np.int64)]


def good(codes) -> np.ndarray:
    """Boolean mask of the codes whose rows hold a usable answer."""
    return np.isin(np.asarray(codes), [int(s) for s in GOOD])
