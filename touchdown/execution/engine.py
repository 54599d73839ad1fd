"""Where a sweep's chunks run: in this process, or as Ray tasks on a cluster (docs/sweeps.md,
Engines). Either way a chunk's rows are computed from the spec and the chunk's index range, and
its part is written whole or not at all (:mod:`touchdown.execution.store`); the driver only
collects the
tasks' row counts.

Ray is an optional dependency (``pip install "touchdown[ray]"``), imported by ``ray`` runs only.
"""

from __future__ import annotations

import warnings
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

from touchdown.core.errors import InputError

#: the engines a sweep may run on
ENGINES = ("local", "ray")
#: Ray retries a task whose worker died this many times (a part is written whole or not at all,
#: and a retried chunk whose part is already whole keeps it)
RAY_RETRIES = 3


@dataclass(frozen=True)
class Chunk:
    """One chunk of a run: its number, its case ids and its part's file name."""

    index: int
    rows: slice
    part: str


def check_engine(engine: str, address: str | None) -> None:
    if engine not in ENGINES:
        raise InputError(f"engine = {engine!r} is not allowed: must be one of {', '.join(ENGINES)}")
    if address is not None and engine != "ray":
        raise InputError("--address joins a Ray cluster: it needs --engine ray")


def ray_chunks(
    make_part: Callable[[Any, Chunk], int],
    state: Any,
    chunks: Sequence[Chunk],
    address: str | None,
    on_done: Callable[[Chunk, int], None],
) -> None:
    """``make_part(state, chunk)`` for every chunk as a Ray task (``state`` is put in the object
    store once), calling ``on_done(chunk, rows)`` as each finishes. ``address``: an existing
    cluster (``auto``: the one ``RAY_ADDRESS`` names), or None for a local one. A task asks for
    a GPU where the cluster has them, one CPU otherwise; JAX's GPU memory preallocation is off,
    so that tasks sharing a machine's GPU do not starve each other."""
    try:
        import ray
    except ImportError:
        raise InputError('--engine ray needs Ray: pip install "touchdown[ray]"') from None
    if not ray.is_initialized():
        env = {"XLA_PYTHON_CLIENT_PREALLOCATE": "false"}
        with warnings.catch_warnings():  # Ray's fork is followed by exec: no JAX state is shared
            warnings.filterwarnings("ignore", "os.fork", RuntimeWarning)
            ray.init(address=address, include_dashboard=False, log_to_driver=False,
                     runtime_env={"env_vars": env})  # fmt: skip
    gpus = 1 if ray.cluster_resources().get("GPU", 0) > 0 else 0
    task = ray.remote(num_cpus=1, num_gpus=gpus, max_retries=RAY_RETRIES)(make_part)
    shared = ray.put(state)
    pending = {task.remote(shared, chunk): chunk for chunk in chunks}
    while pending:
        done, _ = ray.wait(list(pending), num_returns=1)
        chunk = pending.pop(done[0])
        on_done(chunk, ray.get(done[0]))


__all__ = ["ENGINES", "RAY_RETRIES", "Chunk", "check_engine", "ray_chunks"]
