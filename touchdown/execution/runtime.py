"""How JAX runs the model: devices, CPU sub-batches, the XLA:CPU loop setting, precision and the
persistent compilation cache (docs/sweeps.md, Devices and Start-up).

Nothing here changes a number beyond rounding; everything here is a property of the process.
The library never flips global JAX state as a side effect of a computation: the command line
calls :func:`start` and :func:`use_precision` once, a notebook may do the same, and a library
function that must run in float64 scopes it with :func:`float64` for its own work.
"""

from __future__ import annotations

import contextlib
import functools
import os
from pathlib import Path

import jax
import jax.numpy as jnp
import numpy as np

from touchdown.core.errors import InputError
from touchdown.core.params import Config
from touchdown.execution.cache import CACHE_ENV, default_cache_dir  # noqa: F401 (re-exported)

PRECISIONS = ("float32", "float64")


# --- precision -----------------------------------------------------------------------------------


def use_precision(precision: str | None) -> None:
    """The run-level precision choice of an application (the command line, a notebook):
    ``float64`` turns on JAX's 64-bit mode for the process, ``float32`` and None leave it as it
    is. Call it before the first computation."""
    if precision is not None and precision not in PRECISIONS:
        raise InputError(
            f"precision = {precision!r} is not allowed: must be one of float32, float64"
        )
    if precision == "float64":
        jax.config.update("jax_enable_x64", True)


def resolve_dtype(precision: str | None):
    """The float dtype for ``precision``; None picks float64 when x64 is enabled, else float32.

    float64 needs JAX's 64-bit mode (:func:`use_precision`, or
    ``jax.config.update("jax_enable_x64", True)``): without it the request is refused, never
    silently run in float32.
    """
    x64 = jax.config.jax_enable_x64
    if precision is None:
        return jnp.float64 if x64 else jnp.float32
    if precision not in PRECISIONS:
        raise InputError(
            f"precision = {precision!r} is not allowed: must be one of float32, float64"
        )
    if precision == "float64" and not x64:
        raise InputError(
            "precision = 'float64' needs 64-bit JAX: call touchdown.runtime.use_precision("
            "'float64') (or jax.config.update('jax_enable_x64', True)) before simulating"
        )
    return jnp.dtype(precision)


@contextlib.contextmanager
def float64():
    """JAX's 64-bit mode inside the block only: for a library computation that must run in
    float64 (a fit) whatever the caller's setting."""
    scope = jax.enable_x64 if hasattr(jax, "enable_x64") else jax.experimental.enable_x64
    with scope(True):
        yield


# --- devices -------------------------------------------------------------------------------------


def cores() -> int:
    """CPU cores this process may run on."""
    if hasattr(os, "sched_getaffinity"):
        return len(os.sched_getaffinity(0))
    return os.cpu_count() or 1


def start(devices: int | None = None, *, cache_dir: str | Path | None | bool = None) -> None:
    """Set up JAX for a run, before it starts: one CPU device per core (or ``devices``, if more),
    so that a batch is split over every core; XLA:CPU compiling the mechanical sub-step loop whole
    (:func:`compile_small_loops_whole`); and the persistent compilation cache
    (:func:`use_compilation_cache` with ``cache_dir``). The device settings do nothing once JAX
    has started (e.g. under pytest)."""
    if devices is not None and (isinstance(devices, bool) or not isinstance(devices, int)
                                or devices < 1):  # fmt: skip
        raise InputError(f"--devices = {devices!r}: must be an integer >= 1")
    try:
        jax.config.update("jax_num_cpu_devices", max(devices or 1, cores()))
    except RuntimeError:  # JAX already started: keep its devices; `devices` is checked later
        pass
    else:
        compile_small_loops_whole()
    use_compilation_cache(cache_dir)


def local_devices(count: int | None = None) -> list:
    """The first ``count`` local devices of JAX's default backend (None: all of them).

    On a CPU, JAX shows one device unless told otherwise before it starts: :func:`start` does
    this (the command line's ``--devices``, default one per core).
    """
    devices = jax.local_devices()
    if count is None:
        return devices
    if isinstance(count, bool) or not isinstance(count, int) or not 1 <= count <= len(devices):
        raise InputError(
            f"devices = {count!r} is not allowed: must be an integer in [1, {len(devices)}] "
            f"(the local {devices[0].platform} devices; on a CPU set jax_num_cpu_devices before "
            "JAX starts for more)"
        )
    return devices[:count]


def device_kind(count: int | None = None) -> str:
    """E.g. ``2 x cpu``: how many local devices of which kind a run uses."""
    used = local_devices(count)
    return f"{len(used)} x {used[0].device_kind}"


def row_sharding(devices: list):
    """Split the leading (row) axis of every leaf evenly over ``devices``."""
    mesh = jax.sharding.Mesh(np.asarray(devices), ("rows",))
    return jax.sharding.NamedSharding(mesh, jax.sharding.PartitionSpec("rows"))


# --- CPU sub-batches ------------------------------------------------------------------------------

#: tread-field bytes of one device's sub-batch on a CPU whose core's L2 cache holds four of them
#: (the field, its update and a jvp's two): they stay there (a Xeon with 2 MiB of L2)
CPU_FIELD_BYTES_IN_L2 = 2**19
#: ... and on one whose L2 holds fewer: the fields live in L3 anyway, and larger sub-batches spread
#: each step's fixed costs over more rows (an AMD EPYC with 512 KiB of L2; benchmarks/README.md)
CPU_FIELD_BYTES_IN_L3 = 2**20


@functools.cache  # sysfs is read once per process
def cpu_field_bytes(cache_dir: str | Path = "/sys/devices/system/cpu/cpu0/cache") -> int:
    """Tread-field bytes per CPU sub-batch for this machine, by its L2 cache as Linux reports it:
    :data:`CPU_FIELD_BYTES_IN_L2` where the L2 holds four such fields or where the size is not
    reported, else :data:`CPU_FIELD_BYTES_IN_L3`."""
    l2 = l2_bytes(Path(cache_dir))
    if l2 is None or l2 >= 4 * CPU_FIELD_BYTES_IN_L2:
        return CPU_FIELD_BYTES_IN_L2
    return CPU_FIELD_BYTES_IN_L3


def l2_bytes(cache_dir: Path) -> int | None:
    """One core's level-2 data cache [bytes] from sysfs (``index*/level``, ``type``, ``size`` as
    "2048K"), or None where it is not there."""
    for index in sorted(cache_dir.glob("index*")):
        try:
            if (index / "level").read_text().strip() != "2":
                continue
            if (index / "type").read_text().strip() == "Instruction":
                continue
            size = (index / "size").read_text().strip().upper()
        except OSError:
            continue
        digits, unit = (size[:-1], size[-1]) if size[-1:] in "KMG" else (size, "")
        if digits.isdigit():
            return int(digits) * {"K": 2**10, "M": 2**20, "G": 2**30, "": 1}[unit]
    return None


def cpu_sub_batch(config: Config, dtype, field_bytes: int | None = None) -> int:
    """Rows per sub-batch on a CPU device: the power of two, from 8 to 64, whose tread fields
    fill ``field_bytes`` (None: :func:`cpu_field_bytes`; with 512 KiB, 32 rows of the default
    256 x 16 grid in float32 and 16 in float64; with 1 MiB, 64 and 32). The cap keeps grids whose
    field costs nothing from taking thousands of rows, and the mechanical sub-step loop well
    inside :data:`SMALL_LOOP_BYTES`."""
    row_bytes = config.n_theta * config.n_z * jnp.dtype(dtype).itemsize
    rows = max((field_bytes or cpu_field_bytes()) // row_bytes, 1)
    return min(max(1 << (rows.bit_length() - 1), 8), 64)


#: XLA:CPU compiles a while loop whose buffers total fewer bytes than this into one kernel,
#: instead of dispatching each of its operations on every iteration (XLA's default is 1 KiB).
#: 1 MiB takes in the mechanical sub-steps of sub-batches up to 64 rows, primal and jvp; the loops
#: over the tread field are larger and hold a matmul kernel, which keeps them out
#: (benchmarks/README.md)
SMALL_LOOP_BYTES = 2**20
_SMALL_LOOP_OPTION = "xla_cpu_small_while_loop_byte_threshold"


def compile_small_loops_whole(environ=os.environ) -> bool:
    """Before JAX starts: raise XLA:CPU's small-loop size to :data:`SMALL_LOOP_BYTES` (through
    ``XLA_FLAGS``, which JAX reads once, when it starts). Returns whether it changed anything.

    A ``XLA_FLAGS`` that already sets ``--xla_backend_extra_options`` is left as it is: the user's
    options stand (``...=xla_cpu_small_while_loop_byte_threshold=1024`` restores XLA's default).
    It changes how the loops are compiled, not what they compute (results agree to rounding).
    """
    flags = environ.get("XLA_FLAGS", "")
    if "xla_backend_extra_options" in flags:
        return False
    option = f"--xla_backend_extra_options={_SMALL_LOOP_OPTION}={SMALL_LOOP_BYTES}"
    environ["XLA_FLAGS"] = f"{flags} {option}".strip()
    return True


# --- persistent compilation cache -----------------------------------------------------------------

#: compilations faster than this are not worth a cache entry [s] (JAX's own default is 1 s; the
#: pre-spin solver's and the turbine's smaller kernels take about that)
CACHE_MIN_COMPILE_S = 0.5


def use_compilation_cache(cache_dir: str | Path | None | bool = None) -> Path | None:
    """Turn on JAX's persistent compilation cache in ``cache_dir`` (None or True:
    :func:`default_cache_dir`; False: leave it off). A folder JAX was already given (its own
    ``JAX_COMPILATION_CACHE_DIR``) stands. Returns the folder in use, or None.

    A cached kernel is the same executable, so results do not change; a repeated run skips its
    compilations (docs/sweeps.md, Start-up).
    """
    if jax.config.jax_compilation_cache_dir:
        return Path(jax.config.jax_compilation_cache_dir)
    if cache_dir is False:
        return None
    folder = default_cache_dir() if cache_dir in (None, True) else Path(cache_dir).expanduser()
    if folder is None:
        return None
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError:  # a read-only home: run without a cache rather than fail
        return None
    jax.config.update("jax_compilation_cache_dir", str(folder))
    jax.config.update("jax_persistent_cache_min_compile_time_secs", CACHE_MIN_COMPILE_S)
    return folder
