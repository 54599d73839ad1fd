"""How a call runs: one frozen object for the parameter set, the precision, the chunking and the
devices, accepted by every entry point (``options=``, or its fields as keywords).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from touchdown.core.errors import InputError
from touchdown.execution.runtime import PRECISIONS, resolve_dtype
from touchdown.inputs.aircraft import DEFAULT_AIRCRAFT
from touchdown.inputs.scenarios import build_table, is_resolved

#: rows per compiled call when none is given (bounds memory; docs/sweeps.md, Chunks)
CHUNK_SIZE = 1024


@dataclass(frozen=True)
class RunOptions:
    """The settings every entry point shares.

    Attributes:
        preset: name of a shipped parameter preset: the physics set (``default``;
            ``touchdown.preset_names()``).
        aircraft: the aircraft of rows that name none: its hardware (``b747-400``;
            ``touchdown.aircraft_names()``), or the path of an aircraft TOML file.
        params: a TOML parameter file, or a mapping of dotted names, on top of the preset.
        overrides: dotted name -> value for every row, on top of ``params`` (the CLI's ``--set``).
        precision: ``float32`` or ``float64`` (needs JAX's 64-bit mode:
            :func:`touchdown.runtime.use_precision`); None follows JAX's setting.
        chunk_size: rows per compiled call (None: 1024, a sweep's: its file's); a smaller batch is
            padded to the next power of two.
        devices: how many local devices share each chunk (None: all).
        full_chunks: pad every chunk to ``chunk_size`` rows, not to the next power of two: the
            chunks of one static configuration then share one compiled kernel (a sweep of several
            parts: its short last part is not traced and compiled again for its own size).

    A resolved table (:func:`touchdown.build_table`, a sweep's chunk) is taken as it is: its
    rows already hold the preset, parameter file and overrides they were resolved with.
    """

    preset: str = "default"
    aircraft: str = DEFAULT_AIRCRAFT
    params: str | Path | Mapping[str, Any] | None = None
    overrides: Mapping[str, Any] | None = None
    precision: str | None = None
    chunk_size: int | None = None
    devices: int | None = None
    full_chunks: bool = False

    def __post_init__(self):
        if not isinstance(self.preset, str):
            raise InputError(f"preset = {self.preset!r} is not allowed: must be a preset name")
        if not isinstance(self.aircraft, str):
            raise InputError(f"aircraft = {self.aircraft!r} is not allowed: must be an aircraft "
                             "name or file")  # fmt: skip
        if self.precision is not None and self.precision not in PRECISIONS:
            raise InputError(
                f"precision = {self.precision!r} is not allowed: must be one of "
                f"{', '.join(PRECISIONS)}"
            )
        size = self.chunk_size
        if size is not None and (
            isinstance(size, bool) or not isinstance(size, (int, np.integer)) or size < 1
        ):
            raise InputError(f"chunk_size = {size!r} is not allowed: must be an integer >= 1")
        count = self.devices
        if count is not None and (isinstance(count, bool) or not isinstance(count, int)):
            raise InputError(f"devices = {count!r} is not allowed: must be an integer or None")
        if not isinstance(self.full_chunks, bool):
            raise InputError(f"full_chunks = {self.full_chunks!r} is not allowed: must be True "
                             "or False")  # fmt: skip

    @property
    def rows_per_chunk(self) -> int:
        """``chunk_size``, or the default where it is None."""
        return CHUNK_SIZE if self.chunk_size is None else int(self.chunk_size)

    @property
    def dtype(self) -> np.dtype:
        """The float dtype of the run (refuses float64 without 64-bit JAX)."""
        return np.dtype(resolve_dtype(self.precision))

    def table(self, scenarios: Any = None) -> pd.DataFrame:
        """The resolved, validated table of ``scenarios`` under these options (a resolved table
        as it is)."""
        if is_resolved(scenarios):
            return scenarios
        return build_table(scenarios, preset=self.preset, params=self.params,
                           overrides=self.overrides, aircraft=self.aircraft)  # fmt: skip

    def replace(self, **changes: Any) -> RunOptions:
        return dataclasses.replace(self, **changes)


def run_options(options: RunOptions | None = None, **keywords: Any) -> RunOptions:
    """``options`` (default: all defaults) with the given fields replaced: how an entry point's
    ``preset=..., precision=...`` keywords become one :class:`RunOptions`."""
    base = RunOptions() if options is None else options
    if not isinstance(base, RunOptions):
        raise InputError(f"options = {base!r} is not allowed: must be a touchdown.RunOptions")
    unknown = sorted(set(keywords) - {f.name for f in dataclasses.fields(RunOptions)})
    if unknown:
        raise TypeError(f"unexpected keyword argument {unknown[0]!r}")
    return base.replace(**keywords) if keywords else base
