"""The generated blocks of a design: scrambled Sobol and Latin-hypercube samples and Monte-Carlo
draws, each row computed from its index (:class:`_Generated`), so that no such block is held;
and the dotted names every block's keys are read as (:func:`dotted`).
"""

from __future__ import annotations

import hashlib
import math
import warnings
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
import pandas as pd

from touchdown.core.errors import InputError
from touchdown.core.params import REGISTRY
from touchdown.inputs.presets import check_name

#: the parameter groups (``tyre`` of ``tyre.inertia``): see :func:`dotted`
GROUPS = frozenset(name.split(".", 1)[0] for name in REGISTRY if "." in name)


#: the most rows a block held whole (an axis, a Latin hypercube, the cases) may have; the
#: design (the blocks' product) is never held, nor a Sobol sample or Monte-Carlo draws, whose
#: rows are computed from their indices (:class:`_Generated`)
MAX_BLOCK_ROWS = 10_000_000


#: the longest scrambled Sobol sequence (scipy's, 30 bits) and the most Monte-Carlo draws
MAX_SOBOL_ROWS = 2**30


MAX_DRAWS = 2**48


DISTRIBUTIONS = {
    "uniform": ("low", "high"),
    "normal": ("mean", "std"),
    "truncnormal": ("mean", "std", "low", "high"),
    "lognormal": ("median", "sigma"),
}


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
