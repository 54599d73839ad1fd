"""Progress bars for the long commands (tqdm), on stderr and only on a terminal."""

from __future__ import annotations

from tqdm import tqdm


def progress_bar(total: int, unit: str, quiet: bool = False, *, initial: int = 0, desc=None):
    """A tqdm bar over ``total`` items of ``unit``: none when ``quiet`` or when stderr is not a
    terminal (a log file gets no carriage-return lines). Use it as a context manager."""
    return tqdm(
        total=total,
        initial=initial,
        unit=f" {unit}",
        desc=desc,
        disable=True if quiet else None,  # None: tqdm's own test of the terminal
        dynamic_ncols=True,
        leave=True,
    )
