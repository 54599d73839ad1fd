"""Two sweep datasets of the same spec, compared row by row: did a change move any number?

    python benchmarks/compare_datasets.py BEFORE_DIR AFTER_DIR [--rtol R]

The rows are matched by ``case_id`` (and ``tyre.prespin_mode`` where a solver wrote one row per
mode); every column both datasets hold is compared: text and flags exactly, numbers to ``rtol``
relative (default 0: bit for bit; NaN equals NaN). Prints one line per column that differs, its
largest difference and the row, and the columns only one side has; exits 1 if any shared column
differs. Use it on a dataset written before a refactoring and one written after:

    touchdown sweep --preset b747-400-fe --precision float64 --out before
    ...change...
    touchdown sweep --preset b747-400-fe --precision float64 --out after
    python benchmarks/compare_datasets.py before after            # float64: bit for bit
    python benchmarks/compare_datasets.py before32 after32 --rtol 1e-6   # float32 rounding
"""

from __future__ import annotations

import argparse
import sys

import numpy as np
import pandas as pd


def compare(before: pd.DataFrame, after: pd.DataFrame, rtol: float = 0.0) -> list[str]:
    """Lines describing every difference; empty when the shared columns agree."""
    keys = [k for k in ("case_id", "tyre.prespin_mode") if k in before and k in after]
    before = before.sort_values(keys).reset_index(drop=True)
    after = after.sort_values(keys).reset_index(drop=True)
    if len(before) != len(after) or not before[keys].equals(after[keys]):
        return [f"the rows differ: {len(before)} against {len(after)} (keys {keys})"]
    lines = []
    for name in sorted(set(before) ^ set(after)):
        side = "before" if name in before else "after"
        lines.append(f"column {name}: only {side}")
    for name in [c for c in before.columns if c in after.columns]:
        a, b = before[name].to_numpy(), after[name].to_numpy()
        if a.dtype.kind in "fc" and b.dtype.kind in "fc":
            both_nan = np.isnan(a) & np.isnan(b)
            scale = np.maximum(np.abs(a), np.abs(b))
            with np.errstate(invalid="ignore"):
                diff = np.where(both_nan, 0.0, np.abs(a - b))
                bad = ~both_nan & ~(diff <= rtol * scale)
            if bad.any():
                i = int(np.argmax(np.where(bad, diff / np.where(scale > 0, scale, 1.0), -1.0)))
                lines.append(
                    f"{name}: {int(bad.sum())} rows differ, largest at case {before[keys[0]][i]}:"
                    f" {a[i]!r} against {b[i]!r} (relative {diff[i] / max(scale[i], 1e-300):.3g})"
                )
        elif not (pd.Series(a).astype(str) == pd.Series(b).astype(str)).all():
            lines.append(f"{name}: text or flags differ")
    return lines


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("before")
    parser.add_argument("after")
    parser.add_argument("--rtol", type=float, default=0.0, help="relative tolerance (0: exact)")
    args = parser.parse_args()
    from touchdown.execution.sweep import read_dataset

    before, after = read_dataset(args.before), read_dataset(args.after)
    lines = compare(before, after, args.rtol)
    shared = len(set(before) & set(after))
    print(f"{len(before)} rows, {shared} shared columns, rtol {args.rtol:g}:")
    print("\n".join(lines) if lines else "every shared column agrees")
    return 1 if any(not line.startswith("column ") for line in lines) else 0


if __name__ == "__main__":
    sys.exit(main())
