"""Where the command line keeps compiled kernels: the persistent compilation cache's folder.

Pure Python, so that the command line's help names it without loading JAX;
:func:`touchdown.execution.runtime.use_compilation_cache` turns the cache on.
"""

from __future__ import annotations

import os
from pathlib import Path

#: environment variable naming the compilation cache folder; empty or ``off`` disables it
CACHE_ENV = "TOUCHDOWN_CACHE_DIR"
def default_cache_dir(environ=os.environ) -> Path | None:
    """Where the command line keeps compiled kernels: ``$TOUCHDOWN_CACHE_DIR`` (empty or ``off``:
    no cache), else ``$XDG_CACHE_HOME/touchdown/jax`` (``~/.cache/touchdown/jax``)."""
    chosen = environ.get(CACHE_ENV)
    if chosen is not None:
        return None if chosen.strip().lower() in ("", "off") else Path(chosen).expanduser()
    base = environ.get("XDG_CACHE_HOME") or Path.home() / ".cache"
    return Path(base) / "touchdown" / "jax"
