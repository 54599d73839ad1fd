"""Design-space sweeps: a TOML definition -> a design table -> a resumable parquet dataset.

A sweep file declares blocks of rows; the design is the cartesian product of the blocks present,
in this order (the last varies fastest):

- ``[axes.NAME]``: a grid axis, ``values = [...]`` or ``range = [start, stop, count]``
  (inclusive, evenly spaced); several axes form a full grid;
- ``[sample]``: space-filling samples, ``method = "sobol" | "lhs"``, ``count``, ``seed`` and
  ``[sample.bounds] NAME = [low, high]`` (scrambled Sobol or Latin hypercube, scipy.stats.qmc);
- ``[random]``: Monte-Carlo draws, ``count``, ``seed`` and ``[random.NAME]`` with
  ``dist = "uniform" (low, high) | "normal" (mean, std) | "truncnormal" (mean, std, low, high)
  | "lognormal" (median, sigma: the std of log)``;
- ``[[cases]]``: an explicit table of rows.

``[fixed]`` sets parameters and model options for every row (dotted names quoted or not:
:func:`dotted`; each name in one block only); ``name``, ``description``,
``precision`` and ``chunk_size`` are top-level keys. Every row is validated before anything runs.
The design holds only its own columns; every row's full parameter table is resolved a block of
:data:`TABLE_ROWS` rows at a time, so memory does not grow with the number of rows beyond that.

Output: ``DIR/part-NNNNN.parquet`` per chunk of ``chunk_size`` rows (chunk k holds case ids
[k C, (k + 1) C)), each written whole or not at all (DIR a path or a URI:
:mod:`touchdown.execution.store`), with provenance in the file metadata, and ``DIR/_manifest.json``
(plus ``DIR/_all.csv`` on request; the leading underscore keeps them out of parquet dataset
readers).
"""

from __future__ import annotations

import hashlib
import json
import math
import os
import sys
import time
import tomllib
import warnings
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any

import jax
import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq

from touchdown._version import __version__
from touchdown.core.errors import DamagedPartWarning, InputError, RefusedRowsWarning
from touchdown.core.params import REGISTRY
from touchdown.core.status import Status
from touchdown.execution._progress import progress_bar
from touchdown.execution.batch import (
    SimulateJob,
    axle_positions,
    axle_rows,
    bogie_axles,
    history_rows,
)
from touchdown.execution.engine import Chunk, check_engine, ray_chunks
from touchdown.execution.options import CHUNK_SIZE, RunOptions, run_options
from touchdown.execution.runtime import PRECISIONS, device_kind, use_precision
from touchdown.execution.store import Folder
from touchdown.inputs.aircraft import file_text as aircraft_file_text
from touchdown.inputs.presets import check_name
from touchdown.inputs.scenarios import build_table, unstable_rows

TOP_KEYS = {
    "name",
    "description",
    "precision",
    "chunk_size",
    "fixed",
    "axes",
    "sample",
    "random",
    "cases",
}
#: the parameter groups (``tyre`` of ``tyre.inertia``): see :func:`dotted`
GROUPS = frozenset(name.split(".", 1)[0] for name in REGISTRY if "." in name)
#: names beside the parts start with "_" so that pyarrow, pandas and DuckDB read DIR as a dataset
MANIFEST = "_manifest.json"
CSV_NAME = "_all.csv"
HISTORY_DIR = "_history"
PARTS = "part-*.parquet"
#: rows resolved into one parameter table at a time (whole chunks): bounds a sweep's memory
TABLE_ROWS = 65_536
#: designs up to this many rows have every row checked before any work (about 1 s a million);
#: a longer one has each of its blocks checked, and its combinations as its chunks are built
FULL_CHECK_ROWS = 4 * 2**20
#: the most rows a block held whole (an axis, a Latin hypercube, the cases) may have; the
#: design (the blocks' product) is never held, nor a Sobol sample or Monte-Carlo draws, whose
#: rows are computed from their indices (:class:`_Generated`)
MAX_BLOCK_ROWS = 10_000_000
#: the longest scrambled Sobol sequence (scipy's, 30 bits) and the most Monte-Carlo draws
MAX_SOBOL_ROWS = 2**30
MAX_DRAWS = 2**48
#: the longest run `--csv` writes whole (a CSV of more is a file no spreadsheet opens)
CSV_MAX_ROWS = 1_000_000
#: columns of [[cases]] carried into the output as labels, not parameters
LABELS = ("case",)
DISTRIBUTIONS = {
    "uniform": ("low", "high"),
    "normal": ("mean", "std"),
    "truncnormal": ("mean", "std", "low", "high"),
    "lognormal": ("median", "sigma"),
}


@dataclass(frozen=True)
class SweepSpec:
    """A parsed sweep definition."""

    name: str
    description: str
    text: str
    source: str
    fixed: dict[str, Any] = field(default_factory=dict)
    blocks: tuple[pd.DataFrame | _Generated, ...] = ()
    precision: str = "float32"
    chunk_size: int = CHUNK_SIZE

    @property
    def hash(self) -> str:
        return hashlib.sha256(self.text.encode()).hexdigest()

    @property
    def rows(self) -> int:
        """The number of rows of the design (the product of its blocks' lengths)."""
        return math.prod(len(block) for block in self.blocks)

    @property
    def columns(self) -> list[str]:
        """The design's columns (its blocks', in order)."""
        return [name for block in self.blocks for name in block.columns]

    def design_rows(self, start: int, stop: int) -> pd.DataFrame:
        """Rows ``start`` to ``stop - 1`` of the design (``design().iloc[start:stop]``, indexed
        from 0), each decoded from its case id by mixed radix over the blocks (the last varies
        fastest): a chunk's rows without the whole product, however long it is."""
        index = np.arange(start, stop, dtype=np.int64)
        parts = []
        for block in reversed(self.blocks):
            parts.append(_take(block, index % len(block)))
            index = index // len(block)
        return pd.concat(parts[::-1], axis=1)

    def design(self) -> pd.DataFrame:
        """The rows of the sweep (scenario columns only), case_id = row position; a long
        design's rows are :meth:`design_rows`, a chunk at a time."""
        design = pd.DataFrame([{}])
        for block in self.blocks:
            design = design.merge(_take(block, np.arange(len(block))), how="cross")
        return design.reset_index(drop=True)


def default_spec_path(name: str = "default") -> Path:
    """A shipped sweep file, ``sweeps/<name>.toml`` (in the wheel, or the source tree's)."""
    packaged = resources.files("touchdown") / "sweeps" / f"{name}.toml"
    if packaged.is_file():
        return Path(str(packaged))
    return Path(__file__).resolve().parents[2] / "sweeps" / f"{name}.toml"


def load_spec(path: str | Path | None = None) -> SweepSpec:
    """Parse and check a sweep file (None: the embedded default)."""
    path = Path(path) if path is not None else default_spec_path()
    try:
        text = path.read_text()
    except FileNotFoundError:
        raise InputError(f"sweep file {str(path)!r} does not exist") from None
    return _parse_spec(text, path)


def _parse_spec(text: str, path: Path, check: bool = True) -> SweepSpec:
    """A sweep file's text as a :class:`SweepSpec`; ``check``: every row validated too."""
    where = f"{path}: "
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as err:
        raise InputError(f"{where}not valid TOML: {err}") from None
    unknown = set(data) - TOP_KEYS
    if unknown:
        raise InputError(
            f"{where}unknown key {sorted(unknown)[0]!r}: "
            f"allowed keys are {', '.join(sorted(TOP_KEYS))}"
        )
    precision = data.get("precision", "float32")
    if precision not in PRECISIONS:
        raise InputError(
            f"{where}precision = {precision!r}: must be one of {', '.join(PRECISIONS)}"
        )
    chunk_size = data.get("chunk_size", CHUNK_SIZE)
    if not isinstance(chunk_size, int) or isinstance(chunk_size, bool) or chunk_size < 1:
        raise InputError(f"{where}chunk_size = {chunk_size!r}: must be an integer >= 1")
    fixed = dotted(_table(data, "fixed", where), f"{where}fixed: ") if "fixed" in data else {}
    for name in fixed:
        check_name(name, f"{where}fixed: ")
    blocks = []  # (where its columns are set, block)
    if "axes" in data:
        blocks += [(f"axes.{b.columns[0]}", b) for b in _axes(_table(data, "axes", where), where)]
    if "sample" in data:
        blocks.append(("sample.bounds", _sample(_table(data, "sample", where), where)))
    if "random" in data:
        blocks.append(("random", _random(_table(data, "random", where), where)))
    if "cases" in data:
        blocks.append(("cases", _cases(data["cases"], where)))
    if not blocks:
        raise InputError(f"{where}no rows: give [axes.*], [sample], [random] or [[cases]]")
    _set_once(fixed, blocks, where)
    spec = SweepSpec(
        name=str(data.get("name", path.stem)),
        description=str(data.get("description", "")),
        text=text,
        source=str(path),
        fixed=fixed,
        blocks=tuple(block for _, block in blocks),
        precision=precision,
        chunk_size=chunk_size,
    )
    if check:
        try:  # validate every row now (a long design: every block, the rest as it runs)
            _DesignTables(spec, chunk_size, overrides=fixed).check()
        except InputError as err:
            raise InputError(f"{where}{err}") from None
    return spec


def _table(data: Mapping[str, Any], key: str, where: str) -> dict[str, Any]:
    value = data[key]
    if not isinstance(value, Mapping):
        raise InputError(f"{where}{key} = {value!r}: must be a table ([{key}])")
    return dict(value)


def dotted(table: Mapping[str, Any], where: str, entry=lambda value: False) -> dict[str, Any]:
    """``table`` with each parameter group's sub-table spelled out as dotted names: TOML reads
    an unquoted ``tyre.inertia = 40`` or ``[axes.tyre.inertia]`` as a table ``tyre`` that
    holds ``inertia``. ``entry(mapping)`` is true where a group's mapping is one entry itself
    (an axis, a distribution), not such a table."""
    out: dict[str, Any] = {}
    for key, value in table.items():
        if key in GROUPS and isinstance(value, Mapping) and not entry(value):
            items = [(f"{key}.{sub}", inner) for sub, inner in value.items()]
        else:
            items = [(key, value)]
        for name, inner in items:
            if name in out:
                raise InputError(f"{where}{name} is given twice (quoted and unquoted)")
            out[name] = inner
    return out


def _set_once(fixed: Mapping[str, Any], blocks: list[tuple[str, pd.DataFrame]], where: str) -> None:
    """Each name is set by one block of rows: the cross product of two that both set it has no
    meaning (pandas would rename the pair), and a grid's, a sample's or a draw's column would
    hide the ``[fixed]`` value on every row. [[cases]] may refine ``[fixed]``: a case that does
    not name the parameter keeps the fixed value."""
    owner = {name: "fixed" for name in fixed}
    for label, block in blocks:
        for name in block.columns:
            if name in owner and (label, owner[name]) != ("cases", "fixed"):
                raise InputError(
                    f"{where}{name} is set in both [{owner[name]}] and [{label}]: set it in one"
                )
            owner[name] = label


def _axes(axes: Mapping[str, Any], where: str) -> list[pd.DataFrame]:
    out = []
    axes = dotted(axes, f"{where}axes: ", lambda axis: "values" in axis or "range" in axis)
    for name, axis in axes.items():
        check_name(name, f"{where}axes: ")
        key = f"{where}axes.{name}"
        if not isinstance(axis, Mapping) or set(axis) not in ({"values"}, {"range"}):
            raise InputError(
                f"{key} = {axis!r}: must be {{values = [...]}} or {{range = [a, b, n]}}"
            )
        if "values" in axis:
            values = axis["values"]
            if not isinstance(values, list) or not values:
                raise InputError(f"{key}.values = {values!r}: must be a non-empty list")
        else:
            bounds = axis["range"]
            if (
                not isinstance(bounds, list)
                or len(bounds) != 3
                or not all(isinstance(b, (int, float)) and not isinstance(b, bool) for b in bounds)
                or int(bounds[2]) != bounds[2]
                or bounds[2] < 1
            ):
                raise InputError(
                    f"{key}.range = {bounds!r}: must be [start, stop, count] with count >= 1"
                )
            start, stop, count = bounds
            if stop < start:
                raise InputError(f"{key}.range = {bounds!r}: stop < start (bound reversed)")
            if count == 1 and stop != start:  # linspace would drop the stop silently
                raise InputError(
                    f"{key}.range = {bounds!r}: one point cannot span [start, stop]: give "
                    "count >= 2, or values = [start]"
                )
            if count > MAX_BLOCK_ROWS:
                raise InputError(f"{key}.range = {bounds!r}: an axis is held whole, so it is "
                                 f"refused above {MAX_BLOCK_ROWS} values: give two axes")
            values = list(np.linspace(start, stop, int(count)))
        out.append(pd.DataFrame({name: values}))
    return out


class _Generated:
    """A block whose rows are computed from their indices, never held: ``make(start, stop)``
    gives rows ``start`` to ``stop - 1`` (a scrambled Sobol sample skipped ahead, or
    Monte-Carlo draws from counter-based streams). ``corners``: rows spanning each column's
    support (its bounds, or its centre where unbounded), checked with the first rows when the
    design is too long to check row by row."""

    def __init__(self, columns: list[str], count: int,
                 make: Callable[[int, int], pd.DataFrame], corners: pd.DataFrame):  # fmt: skip
        self.columns = pd.Index(columns)
        self.count, self.make, self.corners = count, make, corners

    def __len__(self) -> int:
        return self.count

    def take(self, index: np.ndarray) -> pd.DataFrame:
        """The rows ``index``, computed run by run of consecutive indices (a chunk's are one or
        two runs per block: the mixed-radix digits count up and wrap)."""
        wanted = np.unique(index)
        breaks = np.flatnonzero(np.diff(wanted) != 1) + 1
        runs = [self.make(int(r[0]), int(r[-1]) + 1) for r in np.split(wanted, breaks)]
        rows = pd.concat(runs, ignore_index=True) if runs else self.make(0, 0)
        return rows.iloc[np.searchsorted(wanted, index)].reset_index(drop=True)


def _take(block: pd.DataFrame | _Generated, index: np.ndarray) -> pd.DataFrame:
    """A block's rows ``index``, indexed from 0."""
    if isinstance(block, _Generated):
        return block.take(index)
    return block.iloc[index].reset_index(drop=True)


def _count_seed(block: Mapping[str, Any], key: str, most: int = MAX_BLOCK_ROWS,
                why: str = "") -> tuple[int, int]:  # fmt: skip
    count, seed = block.get("count"), block.get("seed", 0)
    if not isinstance(count, int) or isinstance(count, bool) or count < 1:
        raise InputError(f"{key}.count = {count!r}: must be an integer >= 1")
    if count > most:
        raise InputError(f"{key}.count = {count}: {why or 'refused'} above {most} rows")
    if not isinstance(seed, int) or isinstance(seed, bool) or seed < 0:
        raise InputError(f"{key}.seed = {seed!r}: must be an integer >= 0")
    return count, seed


def _bounds(name: str, bounds: Any, key: str) -> tuple[float, float]:
    if (
        not isinstance(bounds, list)
        or len(bounds) != 2
        or not all(isinstance(b, (int, float)) and not isinstance(b, bool) for b in bounds)
    ):
        raise InputError(f"{key}.{name} = {bounds!r}: must be [low, high]")
    if not bounds[0] < bounds[1]:
        raise InputError(f"{key}.{name} = {bounds!r}: low must be < high (bound reversed)")
    return float(bounds[0]), float(bounds[1])


def _sample(block: Mapping[str, Any], where: str) -> pd.DataFrame | _Generated:
    from scipy.stats import qmc

    key = f"{where}sample"
    unknown = set(block) - {"method", "count", "seed", "bounds"}
    if unknown:
        raise InputError(f"{key}: unknown key {sorted(unknown)[0]!r}")
    method = block.get("method", "sobol")
    if method not in ("sobol", "lhs"):
        raise InputError(f"{key}.method = {method!r}: must be one of sobol, lhs")
    if method == "sobol":
        count, seed = _count_seed(block, key, MAX_SOBOL_ROWS, "scipy's Sobol sequence ends")
    else:
        count, seed = _count_seed(
            block, key, why="a Latin hypercube is held whole, so it is refused (a Sobol "
            "sample streams: method = 'sobol')")  # fmt: skip
    if method == "sobol" and count & (count - 1):  # scipy would only warn
        low = 1 << (count.bit_length() - 1)
        raise InputError(
            f"{key}.count = {count}: a Sobol sample is balanced only at a power of two "
            f"({low} or {2 * low}); method = 'lhs' takes any count"
        )
    bounds = block.get("bounds")
    if not isinstance(bounds, Mapping) or not bounds:
        raise InputError(f"{key}.bounds: must be a non-empty table NAME = [low, high]")
    bounds = dotted(bounds, f"{key}.bounds: ")
    names = list(bounds)
    for name in names:
        check_name(name, f"{key}.bounds: ")
    limits = np.array([_bounds(n, bounds[n], f"{key}.bounds") for n in names])
    if method == "lhs":
        unit = qmc.LatinHypercube(len(names), seed=seed).random(count)
        return pd.DataFrame(qmc.scale(unit, limits[:, 0], limits[:, 1]), columns=names)
    sobol = _SobolRows(names, seed, limits)
    return _Generated(names, count, sobol, pd.DataFrame(limits.T, columns=names))


@dataclass(frozen=True)
class _SobolRows:
    """Points of a scrambled Sobol sequence scaled to ``limits`` (a picklable callable)."""

    names: list[str]
    seed: int
    limits: np.ndarray

    def __call__(self, start: int, stop: int) -> pd.DataFrame:
        """Points ``start`` to ``stop - 1`` (the sequence skipped ahead to ``start``)."""
        from scipy.stats import qmc

        engine = qmc.Sobol(len(self.names), scramble=True, seed=self.seed)
        if start:  # scipy's fast_forward(0) overflows
            engine.fast_forward(start)
        with warnings.catch_warnings():  # a run of a balanced sample need not be a power of 2
            warnings.filterwarnings("ignore", "The balance properties", UserWarning)
            unit = engine.random(stop - start)
        values = qmc.scale(unit, self.limits[:, 0], self.limits[:, 1])
        return pd.DataFrame(values, columns=self.names)


def _random(block: Mapping[str, Any], where: str) -> _Generated:
    """Monte-Carlo draws: column ``NAME``'s draw of row ``i`` is its distribution's quantile at
    the uniform number ``i`` of a counter-based stream (numpy's Philox) keyed by the seed and
    the name, so any row range is computed alone and adding a column keeps the others' draws."""
    key = f"{where}random"
    count, seed = _count_seed(block, key, MAX_DRAWS)
    columns, centres = {}, {}
    draws = {name: dist for name, dist in block.items() if name not in ("count", "seed")}
    for name, dist in dotted(draws, f"{key}: ", lambda dist: "dist" in dist).items():
        check_name(name, f"{key}: ")
        sub = f"{key}.{name}"
        kind = dist.get("dist") if isinstance(dist, Mapping) else None
        if kind not in DISTRIBUTIONS:
            raise InputError(f"{sub}.dist = {kind!r}: must be one of {', '.join(DISTRIBUTIONS)}")
        needed = DISTRIBUTIONS[kind]
        given = set(dist) - {"dist"}
        if given != set(needed):
            raise InputError(
                f"{sub}: {kind} takes exactly {', '.join(needed)} (got {sorted(given)})"
            )
        a = {k: dist[k] for k in needed}
        for k, v in a.items():
            if not isinstance(v, (int, float)) or isinstance(v, bool) or not math.isfinite(v):
                raise InputError(f"{sub}.{k} = {v!r}: must be a finite number")
        if kind in ("uniform", "truncnormal"):
            _bounds("low/high", [a["low"], a["high"]], sub)
            centres[name] = [a["low"], a["high"]]
        if kind in ("normal", "truncnormal"):
            _positive(a["std"], f"{sub}.std")
            centres.setdefault(name, [a["mean"]] * 2)
        if kind == "lognormal":
            _positive(a["median"], f"{sub}.median")
            _positive(a["sigma"], f"{sub}.sigma")
            centres[name] = [a["median"]] * 2
        columns[name] = (kind, a)
    if not columns:
        raise InputError(f"{key}: no distributions: add [random.NAME] tables")
    return _Generated(list(columns), count, _DrawRows(seed, columns), pd.DataFrame(centres))


@dataclass(frozen=True)
class _DrawRows:
    """Monte-Carlo draws of ``columns`` (name -> (distribution, its arguments))."""

    seed: int
    columns: dict[str, tuple[str, dict[str, float]]]

    def __call__(self, start: int, stop: int) -> pd.DataFrame:
        """Rows ``start`` to ``stop - 1``."""
        return pd.DataFrame({
            name: _quantile(kind, a)(_uniforms(self.seed, name, start, stop - start))
            for name, (kind, a) in self.columns.items()
        })  # fmt: skip


def _quantile(kind: str, a: Mapping[str, float]) -> Callable[[np.ndarray], np.ndarray]:
    """A distribution's quantile function (inverse CDF) on uniform numbers in (0, 1)."""
    from scipy.special import ndtri
    from scipy.stats import truncnorm

    if kind == "uniform":
        return lambda u: a["low"] + (a["high"] - a["low"]) * u
    if kind == "normal":
        return lambda u: a["mean"] + a["std"] * ndtri(u)
    if kind == "lognormal":
        return lambda u: a["median"] * np.exp(a["sigma"] * ndtri(u))
    lo, hi = (a["low"] - a["mean"]) / a["std"], (a["high"] - a["mean"]) / a["std"]
    return truncnorm(lo, hi, loc=a["mean"], scale=a["std"]).ppf


def _uniforms(seed: int, name: str, start: int, count: int) -> np.ndarray:
    """Numbers ``start`` to ``start + count - 1`` of the uniform stream of (seed, name), in
    (0, 1): Philox4x64 keyed by the seed and a hash of the name, its counter advanced to the
    start (one counter step gives four 64-bit numbers, each one double)."""
    name_key = int.from_bytes(hashlib.sha256(name.encode()).digest()[:8], "little")
    generator = np.random.Generator(np.random.Philox(key=[seed, name_key]))
    generator.bit_generator.advance(start // 4)
    skip = start % 4
    # random() is k 2^-53 for k in [0, 2^53): half a step up keeps 0 (an infinite quantile) out
    return generator.random(skip + count)[skip:] + 2.0**-54


def _positive(value: float, key: str) -> None:
    if not value > 0:
        raise InputError(f"{key} = {value!r}: must be > 0")


def _cases(cases: Any, where: str) -> pd.DataFrame:
    if not isinstance(cases, list) or not cases or not all(isinstance(c, Mapping) for c in cases):
        raise InputError(f"{where}cases: must be a non-empty array of tables ([[cases]])")
    cases = [dotted(case, f"{where}cases: ") for case in cases]
    for case in cases:
        for name in case:
            if name != "case":
                check_name(name, f"{where}cases: ")
    names = list(dict.fromkeys(name for case in cases for name in case))
    # a name some cases leave out is pd.NA there, which the table resolves like a missing key:
    # the [fixed] value or the preset's (a NaN would be a value, and refused)
    columns = {
        name: [case[name] for case in cases]
        if all(name in case for case in cases)
        else pd.Series([case.get(name, pd.NA) for case in cases], dtype=object)
        for name in names
    }
    return pd.DataFrame(columns)


# --- running -------------------------------------------------------------------------------------


#: job-array schedulers whose array index and size ``--shard auto`` reads: (name, index,
#: first index, last index or None, count or None, step)
SCHEDULERS = (
    ("SLURM", "SLURM_ARRAY_TASK_ID", "SLURM_ARRAY_TASK_MIN", "SLURM_ARRAY_TASK_MAX",
     "SLURM_ARRAY_TASK_COUNT", "SLURM_ARRAY_TASK_STEP"),
    ("Grid Engine", "SGE_TASK_ID", "SGE_TASK_FIRST", "SGE_TASK_LAST", None, "SGE_TASK_STEPSIZE"),
)  # fmt: skip


def shard_from_environment(environ: Mapping[str, str] | None = None) -> tuple[int, int]:
    """``--shard auto``: (I, N) from the job array the process runs in (SLURM or Grid Engine),
    the array's first task being shard 0. Stepped and list arrays are refused: their tasks do
    not number the shards 0..N-1."""
    environ = os.environ if environ is None else environ
    for name, index, first, last, count, step in SCHEDULERS:
        value = environ.get(index)
        if value is None or value == "undefined":  # Grid Engine's outside an array job
            continue
        try:
            task, low = int(value), int(environ[first])
            high = int(environ[last]) if last in environ else None
            size = int(environ[count]) if count and count in environ else None
            stride = int(environ.get(step, "1"))
        except (KeyError, ValueError):
            raise InputError(f"--shard auto: {name}'s array variables ({index}, {first}, "
                             f"{last}) are incomplete or not integers") from None  # fmt: skip
        if stride != 1:
            raise InputError(f"--shard auto: a {name} array with step {stride} is not allowed: "
                             "its tasks must be consecutive (e.g. --array=0-7)")  # fmt: skip
        size = size if size is not None else high - low + 1
        if high is not None and high - low + 1 != size:
            raise InputError(f"--shard auto: a {name} list array ({size} tasks over "
                             f"{low}-{high}) is not allowed: give a range (e.g. --array=0-7)")
        return task - low, size
    names = ", ".join(f"{n} ({i})" for n, i, *_ in SCHEDULERS)
    raise InputError(f"--shard auto: no job array found: set by {names}; give --shard I/N")


def parse_shard(text: str | None) -> tuple[int, int]:
    """``"I/N"`` -> (I, N) with 0 <= I < N; ``"auto"`` -> :func:`shard_from_environment`;
    None -> (0, 1)."""
    if text is None:
        return 0, 1
    if text == "auto":
        return shard_from_environment()
    try:
        index, count = (int(x) for x in text.split("/"))
    except ValueError:
        raise InputError(f"--shard = {text!r}: must be I/N with integers 0 <= I < N") from None
    if not 0 <= index < count:
        raise InputError(f"--shard = {text!r}: must be I/N with integers 0 <= I < N")
    return index, count


def sweep_options(spec: SweepSpec, options: RunOptions | None = None, **run: Any) -> RunOptions:
    """The run options of a sweep: the caller's, with the spec's precision and chunk size where
    the caller left them None, and the spec's ``[fixed]`` values as the overrides (a sweep
    sets every row's values in its file)."""
    options = run_options(options, **run)
    if options.overrides:
        raise InputError("a sweep's fixed values belong in its [fixed] block, not in overrides")
    return options.replace(
        precision=options.precision or spec.precision,
        chunk_size=options.chunk_size or spec.chunk_size,
        overrides=spec.fixed,
    )


def run_sweep(
    spec: SweepSpec,
    out: str | Path,
    *,
    job: Callable[[pd.DataFrame, RunOptions], pd.DataFrame] | None = None,
    resume: bool = False,
    shard: tuple[int, int] = (0, 1),
    csv: bool = False,
    quiet: bool = False,
    history: tuple[int, ...] = (),
    engine: str = "local",
    address: str | None = None,
    options: RunOptions | None = None,
    **run: Any,
) -> dict[str, Any]:
    """Run a sweep into ``out``; returns the manifest (also written as ``_manifest.json``).

    Args:
        spec: the parsed sweep file (:func:`load_spec`).
        out: the dataset folder.
        job: what each chunk runs: ``job(table, options) -> DataFrame`` with a ``kind`` naming it
            in the run hash and metadata (default :class:`touchdown.execution.batch.SimulateJob`;
            the
            minimum pre-spin's :class:`touchdown.studies.prespin.MinPrespin`, the approach's
            :class:`touchdown.studies.approach.TurbineJob`). It may return several rows per case
            (one
            per pre-spin mode), in blocks of the chunk's rows.
        resume: run only the chunks whose part is missing (refused if ``out`` holds parts of
            another run).
        shard: (I, N): run the chunks k with k % N == I only.
        csv: also write ``out/_all.csv``.
        quiet: no progress bar (there is none when stderr is not a terminal).
        history: case ids whose time histories also go to ``out/_history/case-NNNNNN.parquet``
            (see :func:`read_history`).
        options: a :class:`~touchdown.RunOptions` (or its fields as keywords); its precision
            and chunk size default to the spec's, and the spec's ``[fixed]`` are its overrides.

    Each chunk is split over ``options.devices`` local devices; the split moves numbers by
    rounding alone, so it is not part of the run hash that ``resume`` checks. Rows past a
    stability limit are written with status ``unstable`` without running; rows that fail carry
    their status; the sweep always continues.
    """
    job = SimulateJob() if job is None else job
    check_engine(engine, address)
    options = sweep_options(spec, options, **run)
    chunk_size, precision = options.rows_per_chunk, options.precision
    dtype = options.dtype
    device = device_kind(options.devices)  # checks `devices` before any work
    n_rows = spec.rows
    if csv and n_rows > CSV_MAX_ROWS:
        raise InputError(f"--csv: the run has {n_rows} rows: a CSV is written up to "
                         f"{CSV_MAX_ROWS} (read the parquet dataset instead: "
                         "pandas.read_parquet(DIR))")  # fmt: skip
    tables = _DesignTables(spec, chunk_size, preset=options.preset, params=options.params,
                           overrides=spec.fixed, aircraft=options.aircraft)  # fmt: skip
    tables.check()
    for case in history:
        if isinstance(case, bool) or not isinstance(case, (int, np.integer)):
            raise InputError(f"--history: case id {case!r} is not an integer")
        if not 0 <= case < n_rows:
            raise InputError(
                f"--history: case id {case} is not in the sweep: must be in [0, {n_rows - 1}]"
            )
    planes = {options.aircraft, spec.fixed.get("aircraft", options.aircraft)}
    for block in spec.blocks:
        if "aircraft" in block.columns:
            planes |= set(pd.unique(block["aircraft"].dropna()))
    # each aircraft's file text: an edited user file cannot be resumed into the old run
    hardware = {key: aircraft_file_text(key) for key in sorted(planes)}
    settings = [spec.hash, precision, chunk_size, options.preset, _params_text(options.params),
                job.kind, hardware]  # fmt: skip
    run_hash = hashlib.sha256(json.dumps(settings, sort_keys=True).encode()).hexdigest()
    folder = Folder(out)
    folder.make()
    n_chunks = math.ceil(n_rows / chunk_size)
    mine = [k for k in range(n_chunks) if k % shard[1] == shard[0]]
    existing = {}
    for name in folder.names(PARTS):
        problem, meta = _inspect(folder, name)
        if problem is not None and resume:  # set aside, its rows run again
            warnings.warn(f"{name} in {folder!r} {problem}: moved to .{name}.damaged and its "
                          "rows run again", DamagedPartWarning, stacklevel=2)  # fmt: skip
            folder.move(name, f".{name}.damaged")
            continue
        existing[name] = meta.get(b"touchdown.run_hash", b"").decode()
    if existing and not resume:
        raise InputError(
            f"--out {folder!r} already holds parts: pass --resume to continue that run, or "
            "choose an empty directory"
        )
    stale = sorted(name for name, h in existing.items() if h != run_hash)
    if stale:
        raise InputError(
            f"--resume: {stale[0]} in {folder!r} was written by a different sweep definition "
            "or settings (spec hash differs): choose another directory or remove the old parts"
        )
    todo = [k for k in mine if f"part-{k:05d}.parquet" not in existing]
    base = {k: _json_safe(v) for k, v in tables.rows(slice(0, 1)).iloc[0].items()}
    meta = {
        "touchdown.version": __version__,
        "touchdown.spec_name": spec.name,
        "touchdown.spec_description": spec.description,
        "touchdown.spec_text": spec.text,
        "touchdown.spec_hash": spec.hash,
        "touchdown.run_hash": run_hash,
        "touchdown.kind": job.kind,
        "touchdown.core.params": json.dumps(base),
        "touchdown.preset": options.preset,
        "touchdown.inputs.aircraft": options.aircraft,
        "touchdown.precision": precision,
        "touchdown.chunk_size": str(chunk_size),
        "touchdown.jax_version": jax.__version__,
        "touchdown.device": device,
    }
    started = time.perf_counter()
    done_rows = sum(
        min(chunk_size, n_rows - k * chunk_size) for k in set(mine).difference(todo)
    )
    total_rows = sum(min(chunk_size, n_rows - k * chunk_size) for k in mine)
    ran = 0
    chunks = [Chunk(k, slice(k * chunk_size, min((k + 1) * chunk_size, n_rows)),
                    f"part-{k:05d}.parquet") for k in todo]  # fmt: skip
    state = _PartState(tables, job, options, meta, folder)
    with progress_bar(total_rows, "rows", quiet, initial=done_rows) as bar:

        def done(chunk: Chunk, rows: int) -> None:
            nonlocal ran
            ran += rows
            bar.update(rows)

        if engine == "ray":  # Ray tasks, each computing and writing its chunk's part
            ray_chunks(_worker_part, state, chunks, address, done)
        for chunk in chunks if engine == "local" else ():
            chunk_started = time.perf_counter()
            done(chunk, _make_part(state, chunk))
            if chunk is chunks[min(1, len(chunks) - 1)] and len(chunks) > 2 and not quiet:
                # the second chunk's rate: the first one's time is mostly compiling
                _announce(total_rows - done_rows, len(chunks), folder.size(chunk.part),
                          chunk.rows, time.perf_counter() - chunk_started)  # fmt: skip
    history_meta = ("touchdown.version", "touchdown.spec_hash", "touchdown.run_hash",
                    "touchdown.precision")  # fmt: skip
    histories = _write_histories(folder.sub(HISTORY_DIR), tables, history, dtype,
                                 {k: meta[k] for k in history_meta})  # fmt: skip
    wall = time.perf_counter() - started
    written, ok = _counts(folder)
    manifest = {
        "name": spec.name,
        "description": spec.description,
        "spec_hash": spec.hash,
        "run_hash": run_hash,
        "kind": job.kind,
        "rows": int(n_rows),
        "rows_written": written,
        "rows_ok": ok,
        "rows_failed": written - ok,
        "chunks": n_chunks,
        "chunk_size": chunk_size,
        "shard": f"{shard[0]}/{shard[1]}",
        "rows_run_now": int(ran),
        "wall_s": round(wall, 3),
        "rows_per_s": round(ran / wall, 1) if wall > 0 and ran else None,
        "precision": precision,
        "device": device,
        "histories": histories,
    }
    folder.write_text(MANIFEST, json.dumps(manifest, indent=2) + "\n")
    if csv:
        folder.write_text(CSV_NAME, read_dataset(folder).to_csv(index=False))
    return manifest


@dataclass(frozen=True)
class _PartState:
    """What every chunk of a run shares (a Ray task gets it once, from the object store)."""

    tables: _DesignTables
    job: Callable[[pd.DataFrame, RunOptions], pd.DataFrame]
    options: RunOptions
    meta: dict[str, str]
    folder: Folder


def _make_part(state: _PartState, chunk: Chunk) -> int:
    """Compute one chunk's rows and write its part; returns its case count. A part already
    whole and of this run (a Ray task retried after its worker wrote it) is kept."""
    folder = state.folder
    if folder.exists(chunk.part):
        problem, meta = _inspect(folder, chunk.part)
        if problem is None and meta.get(b"touchdown.run_hash") == \
                state.meta["touchdown.run_hash"].encode():  # fmt: skip
            return chunk.rows.stop - chunk.rows.start
    rows = chunk.rows
    table = state.tables.rows(rows)
    frame = state.job(table, state.options)
    # the chunk position of each row: a job's rows come in blocks (e.g. one per pre-spin mode)
    # of a bogie's axle rows (batch.axle_positions)
    each = axle_positions(table)
    positions = np.tile(each, len(frame) // each.size)
    if table.attrs["refused"]:
        _mark_refused(frame, table.attrs["refused"], state.tables.spec.design_rows(
            rows.start, rows.stop), rows, positions)  # fmt: skip
    part_meta = {**state.meta, "touchdown.case_id_range": f"{rows.start},{rows.stop}",
                 "touchdown.rows": str(len(frame))}  # fmt: skip
    _write_part(folder, chunk.part, frame, state.tables.labels(rows), rows.start + positions,
                positions, part_meta)  # fmt: skip
    return rows.stop - rows.start


def _worker_part(state: _PartState, chunk: Chunk) -> int:
    """:func:`_make_part` in a Ray worker: first the driver's precision (a worker process starts
    as JAX does, in 32-bit mode)."""
    use_precision(state.options.precision)
    return _make_part(state, chunk)


def _mark_refused(frame: pd.DataFrame, refused: dict[int, str], design: pd.DataFrame,
                  rows: slice, positions: np.ndarray) -> None:  # fmt: skip
    """Give a chunk's refused rows (chunk position -> message; ``positions``: each frame row's)
    their own inputs, status ``refused``, ok false and no results (NaN numbers, false flags, 0
    counts), in place."""
    bad = np.isin(positions, sorted(refused))
    at = frame.index[bad]
    for name in frame.columns:
        column = frame[name]
        if name in design.columns:
            frame.loc[at, name] = design[name].to_numpy()[positions[bad]]
        elif pd.api.types.is_bool_dtype(column):
            frame.loc[at, name] = False
        elif pd.api.types.is_float_dtype(column):
            frame.loc[at, name] = np.nan
        elif pd.api.types.is_integer_dtype(column) and name != "axle":
            frame.loc[at, name] = 0
    frame.loc[at, "status"] = Status.REFUSED.label
    warnings.warn(f"{len(refused)} rows of case ids {rows.start}-{rows.stop - 1} are refused and "
                  f"not run (status refused); the first: {refused[min(refused)]}",
                  RefusedRowsWarning, stacklevel=3)  # fmt: skip


def _announce(rows: int, parts: int, part_bytes: int, done: slice, seconds: float) -> None:
    """The size of a run, once its second chunk is written: rows, parts, disk and time."""
    per_row = part_bytes / (done.stop - done.start)
    rate = (done.stop - done.start) / max(seconds, 1e-9)
    hours = rows / rate / 3600
    left = f"{hours:.3g} h" if hours >= 1 else f"{60 * hours:.3g} min"
    print(f"touchdown: {rows} rows in {parts} parts to write, about {rows * per_row / 1e9:.3g} GB "
          f"on disk; at the second chunk's {rate:.0f} rows/s about {left}",
          file=sys.stderr)  # fmt: skip


def _counts(folder: Folder) -> tuple[int, int]:
    """Rows written and rows ok in a dataset folder, read from the parts' ok columns."""
    written = ok = 0
    for name in folder.names(PARTS):
        column = folder.read_table(name, columns=["ok"]).column("ok").to_numpy()
        written, ok = written + len(column), ok + int(column.sum())
    return written, ok


def _write_part(folder: Folder, name: str, frame: pd.DataFrame, labels: pd.DataFrame,
                case_ids: np.ndarray, positions: np.ndarray,
                meta: dict[str, str]) -> None:  # fmt: skip
    """One chunk's rows as a parquet part, with their case ids (each row's; ``positions`` its
    chunk position, for the labels) and the run's metadata, a case's rows together, written
    whole or not at all (:class:`~touchdown.execution.store.Folder`)."""
    frame.insert(0, "case_id", case_ids.astype(np.int64))
    for label in LABELS:
        if label in labels.columns:
            frame.insert(1, label, labels[label].to_numpy()[positions])
    order = np.argsort(case_ids, kind="stable")
    frame = frame.iloc[order].reset_index(drop=True)
    arrow = pa.Table.from_pandas(frame, preserve_index=False)
    arrow = arrow.replace_schema_metadata({**(arrow.schema.metadata or {}), **meta})
    folder.write_table(name, arrow)


class _DesignTables:
    """A design's resolved parameter table, built one block of whole chunks at a time from the
    spec's rows (:meth:`SweepSpec.design_rows`): a sweep holds one block (:data:`TABLE_ROWS`
    rows, about 800 bytes each), however long it is."""

    def __init__(self, spec: SweepSpec, chunk_size: int, **resolve: Any):
        self.spec = spec
        self.block_rows = chunk_size * max(1, TABLE_ROWS // chunk_size)
        self.resolve = resolve
        self._block: tuple[int, pd.DataFrame] | None = None
        self._placeholder: pd.DataFrame | None = None  # a valid resolved row

    def check(self) -> None:
        """Validate the rows; :class:`InputError` names the first bad one by its case id. Up to
        :data:`FULL_CHECK_ROWS` rows: every row. A longer design: each of its blocks on its own
        (every value of every axis, sample, draw and case) and the first table block; the
        combinations of the rest are checked as their chunks are built, and a refused row is
        written with status ``refused`` instead of run (:meth:`rows`' ``attrs["refused"]``)."""
        if self.spec.rows <= FULL_CHECK_ROWS:
            for start in range(0, self.spec.rows, self.block_rows):
                self._table(start)
            return
        for block in self.spec.blocks:
            if isinstance(block, _Generated):  # its support's corners and its first rows
                parts = [(block.corners, 0), (block.make(0, min(len(block), self.block_rows)), 0)]
            else:
                parts = [(block.iloc[start : start + self.block_rows], start)
                         for start in range(0, len(block), self.block_rows)]  # fmt: skip
            for rows, start in parts:
                try:
                    build_table(_parameters(rows), first_row=start, **self.resolve)
                except InputError as err:  # its row, not a case id: name the block
                    raise InputError(f"the block of {', '.join(block.columns)}: {err}") from None
        self._table(0)

    def rows(self, rows: slice) -> pd.DataFrame:
        """The table of case ids ``rows`` (within one block: a chunk or a part of one)."""
        start = rows.start - rows.start % self.block_rows
        table = self._table(start)
        offset, length = rows.start - start, rows.stop - rows.start
        chunk = table.iloc[offset : offset + length].reset_index(drop=True)
        refused = {p - offset: m for p, m in table.attrs["refused"].items()
                   if offset <= p < offset + length}  # fmt: skip
        chunk.attrs = {**table.attrs, "refused": refused}
        return chunk

    def labels(self, rows: slice) -> pd.DataFrame:
        """The label columns (a case's name) of case ids ``rows``."""
        names = [c for c in LABELS if c in self.spec.columns]
        return self.spec.design_rows(rows.start, rows.stop)[names]

    def _table(self, start: int) -> pd.DataFrame:
        if self._block is None or self._block[0] != start:
            stop = min(start + self.block_rows, self.spec.rows)
            rows = _parameters(self.spec.design_rows(start, stop))
            # a short design was checked whole before the run: a bad row there raises
            refused = {} if self.spec.rows > FULL_CHECK_ROWS else None
            table = build_table(rows, first_row=start, refused=refused, **self.resolve)
            good = np.setdiff1d(np.arange(len(table)), sorted(refused or ()))
            if self._placeholder is None and good.size:
                self._placeholder = table.iloc[[int(good[0])]]
            if refused:
                table = self._fill(table, sorted(refused), refused)
            table.attrs["refused"] = refused or {}
            self._block = (start, table)
        return self._block[1]

    def _fill(self, table: pd.DataFrame, positions: list[int], refused) -> pd.DataFrame:
        """``table`` with its refused rows replaced by a valid row, so that the chunk runs
        whole; their results are then replaced by the status ``refused``."""
        if self._placeholder is None:
            raise InputError(f"{refused[positions[0]]} (and every row before it is refused too: "
                             "nothing to run)")  # fmt: skip
        table = table.copy()
        index = table.index[positions]
        for name in table.columns:
            if name in self._placeholder.columns:
                table.loc[index, name] = self._placeholder[name].iloc[0]
        table.loc[index, "gear.axle"] = 1.0  # one row for a refused case, of a bogie or not
        return table


def _write_histories(folder: Folder, tables, cases, dtype, base_meta) -> dict[str, str]:
    """Write the time histories of ``cases`` into ``folder``; returns case id -> file name or
    why not."""
    written = {}
    for case in sorted(set(int(c) for c in cases)):
        table = tables.rows(slice(case, case + 1))
        if table.attrs["refused"]:
            written[str(case)] = f"not run: refused: {table.attrs['refused'][0]}"
            continue
        if unstable_rows(table)[0]:
            written[str(case)] = "not run: the thermal or mechanical step is unstable for this row"
            continue
        # a bogie's axles, front first, one after the other with their ``axle`` (1 for one)
        wheels = axle_rows(table)
        axles = history_rows(wheels, dtype=dtype)
        series = {name: np.concatenate([np.asarray(h[name]) for h in axles]) for name in axles[0]}
        own = np.where(bogie_axles(wheels) > 1, wheels["gear.axle"].to_numpy(), 1).astype(np.int64)
        series["axle"] = np.repeat(own, len(axles[0]["time_s"]))
        columns, meta = {}, {**base_meta, "touchdown.case_id": str(case)}
        for name, values in series.items():
            values = np.asarray(values)
            if values.ndim == 1:
                columns[name] = pa.array(values)
            else:  # a field per snapshot: a fixed-size list column, its shape in the metadata
                flat = pa.array(values.reshape(-1))
                columns[name] = pa.FixedSizeListArray.from_arrays(flat, values[0].size)
                meta[f"touchdown.shape.{name}"] = ",".join(map(str, values.shape[1:]))
        arrow = pa.table(columns).replace_schema_metadata(meta)
        folder.make()
        name = f"case-{case:06d}.parquet"
        folder.write_table(name, arrow)
        written[str(case)] = f"{HISTORY_DIR}/{name}"
    return written


def read_history(path: str | Path) -> dict[str, np.ndarray]:
    """A history file written by ``--history`` as arrays with a leading time axis (fields get back
    their ``(time, n_theta)`` or ``(time, n_theta, n_z)`` shape)."""
    arrow = pq.read_table(path)
    meta = {k.decode(): v.decode() for k, v in (arrow.schema.metadata or {}).items()}
    out = {}
    for name in arrow.column_names:
        column = arrow.column(name).combine_chunks()
        shape = meta.get(f"touchdown.shape.{name}")
        if shape is None:
            out[name] = column.to_numpy()
        else:
            dims = tuple(int(d) for d in shape.split(","))
            out[name] = column.flatten().to_numpy().reshape((len(column), *dims))
    return out


def damaged(path: str | Path) -> str | None:
    """What is wrong with a dataset part (a path or URI) that cannot be read whole, or None: a
    footer pyarrow cannot read (a truncated or corrupt file), or fewer rows than its case-id
    range holds."""
    location = str(path)
    return _inspect(Folder(os.path.dirname(location)), os.path.basename(location))[0]


def _inspect(folder: Folder, name: str) -> tuple[str | None, dict[bytes, bytes]]:
    """(:func:`damaged`'s answer, the part's metadata), from one read of its footer."""
    try:
        info = folder.read_metadata(name)
        meta = info.schema.to_arrow_schema().metadata or {}
    except (pa.ArrowException, OSError) as err:
        return f"is truncated or corrupt ({str(err).splitlines()[0]})", {}
    rows = meta.get(b"touchdown.rows", b"").decode()
    span = meta.get(b"touchdown.case_id_range", b"").decode()
    if rows:  # what the part was written with (a bogie's cases have a row per axle)
        if info.num_rows != int(rows):
            return f"holds {info.num_rows} rows where it was written with {rows}", meta
    elif span:
        start, stop = (int(x) for x in span.split(","))
        cases = stop - start
        if info.num_rows == 0 or info.num_rows % cases:
            return f"holds {info.num_rows} rows where its {cases} cases need a multiple", meta
    return None, meta


def read_dataset(out: str | Path | Folder) -> pd.DataFrame:
    """All parts of a sweep folder (a path or URI) as one DataFrame sorted by case_id;
    :class:`InputError` naming a part that cannot be read."""
    folder = out if isinstance(out, Folder) else Folder(out)
    parts = folder.names(PARTS)
    if not parts:
        return pd.DataFrame({"case_id": [], "ok": []}).astype({"ok": bool})
    frames = []
    for name in parts:
        problem = _inspect(folder, name)[0]
        if problem is not None:
            raise InputError(f"{folder.path(name)} {problem}: `--resume` with the run's command "
                             "runs its rows again")  # fmt: skip
        frames.append(folder.read_table(name).to_pandas())
    frame = pd.concat(frames, ignore_index=True)
    return frame.sort_values("case_id", kind="stable").reset_index(drop=True)


def merge_dataset(out: str | Path) -> dict[str, Any]:
    """The whole run's manifest of a directory that shards (or job-array tasks) wrote into:
    every chunk's part checked present and readable (:class:`InputError` listing the missing
    or damaged ones), the counts read from the parts' ``ok`` columns alone; writes and returns
    it."""
    folder = Folder(out)
    parts = folder.names(PARTS)
    if not parts:
        raise InputError(f"{folder!r} holds no {PARTS} files to merge")
    metas = {}
    for name in parts:
        problem, metas[name] = _inspect(folder, name)
        if problem is not None:
            raise InputError(f"{folder.path(name)} {problem}: rerun its shard with --resume, "
                             "then merge")  # fmt: skip
    first = next(iter(metas.values()))
    runs = {m.get(b"touchdown.run_hash") for m in metas.values()}
    if len(runs) > 1:
        raise InputError(f"{folder!r} holds parts of {len(runs)} different runs (their run "
                         "hashes differ): merge one run's parts")  # fmt: skip
    spec = _parse_spec(first[b"touchdown.spec_text"].decode(), Path("spec"), check=False)
    chunk_size = int(first[b"touchdown.chunk_size"])
    n_chunks = math.ceil(spec.rows / chunk_size)
    missing = sorted(set(range(n_chunks)) - {int(name[5:10]) for name in parts})
    if missing:
        shown = ", ".join(f"part-{k:05d}" for k in missing[:8])
        more = f" and {len(missing) - 8} more" if len(missing) > 8 else ""
        raise InputError(
            f"{len(missing)} of {n_chunks} chunks are missing in {folder!r}: {shown}{more} "
            "(chunk k is shard k % N's: rerun those shards, with --resume)"
        )
    written, ok = _counts(folder)
    histories = folder.sub(HISTORY_DIR).names("*.parquet")
    manifest = {
        "name": spec.name,
        "description": spec.description,
        "spec_hash": spec.hash,
        "run_hash": first[b"touchdown.run_hash"].decode(),
        "kind": first[b"touchdown.kind"].decode(),
        "rows": spec.rows,
        "rows_written": written,
        "rows_ok": ok,
        "rows_failed": written - ok,
        "chunks": n_chunks,
        "chunk_size": chunk_size,
        "shard": "merged",
        "precision": first[b"touchdown.precision"].decode(),
        "device": first[b"touchdown.device"].decode(),
        "histories": {name: f"{HISTORY_DIR}/{name}" for name in histories},
    }
    folder.write_text(MANIFEST, json.dumps(manifest, indent=2) + "\n")
    return manifest


def _parameters(design: pd.DataFrame) -> pd.DataFrame:
    return design.drop(columns=[c for c in LABELS if c in design.columns])


def _params_text(params: str | Path | None) -> str:
    return "" if params is None else Path(params).read_text()


def _json_safe(value: Any) -> Any:
    if isinstance(value, np.generic):
        value = value.item()
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


__all__ = ["SweepSpec", "load_spec", "merge_dataset", "read_dataset", "read_history", "run_sweep"]
