"""Test numerics: float64 available and strict dtype promotion, so that any silent mixing of
float32 and float64 inside the model fails loudly (the diffrax/equinox conftest habit). Two
virtual CPU devices, as the command line gives a 2-core machine, so that sharded runs are tested,
and XLA:CPU's small-loop size raised as the command line raises it.

Tests run what users run: the default preset unless a test names another. Most share one coarse
resolution (:data:`helpers.SMALL`) and pad small batches alike (:data:`MIN_PADDED_ROWS`), so
that they share compiled kernels.

``TOUCHDOWN_COMPILE_REPORT=1`` prints, after the run, the XLA compilation seconds of the tests
that compiled most (the fast tier's budget goes to compilations: CONTRIBUTING.md).
"""

import os
from collections import defaultdict

import jax
import pytest
from helpers import SMALL

from touchdown.execution import batch
from touchdown.execution.runtime import compile_small_loops_whole

compile_small_loops_whole()
# the command line's persistent compilation cache stays off: every run of the suite compiles
# cold (the fast tier is timed so), and nothing is written to the user's cache folder
os.environ["TOUCHDOWN_CACHE_DIR"] = "off"
jax.config.update("jax_num_cpu_devices", 2)
jax.config.update("jax_enable_x64", True)
jax.config.update("jax_numpy_dtype_promotion", "strict")


#: small batches pad to at least this many rows, so that tests of 1 to 8 rows share one kernel
#: per configuration instead of one per power of two (padding repeats the last row: it never
#: changes a row's numbers, which test_batch checks with the package's own padding)
MIN_PADDED_ROWS = 8


@pytest.fixture(autouse=True, scope="session")
def shared_padding():
    mp = pytest.MonkeyPatch()
    real = batch.padded_length

    def padded_length(n, chunk_size, n_devices=1):
        return real(max(n, min(MIN_PADDED_ROWS, chunk_size)), chunk_size, n_devices)

    mp.setattr(batch, "padded_length", padded_length)
    yield real
    mp.undo()


@pytest.fixture(scope="session")
def s3():
    """A bucket on a local S3 emulator (moto's server on the loopback address); yields
    ``uri(name)``, the URI of a run folder in it, its credentials in the URI (a Ray worker
    started before the fixture has none in its environment)."""
    moto_server = pytest.importorskip("moto.server")
    import pyarrow.fs as pafs

    mp = pytest.MonkeyPatch()
    mp.setenv("AWS_EC2_METADATA_DISABLED", "true")
    server = moto_server.ThreadedMotoServer(ip_address="127.0.0.1", port=0, verbose=False)
    server.start()
    host, port = server.get_host_and_port()
    options = f"endpoint_override={host}:{port}&scheme=http&region=us-east-1"
    pafs.S3FileSystem(access_key="testing", secret_key="testing", region="us-east-1",
                      endpoint_override=f"{host}:{port}", scheme="http",
                      allow_bucket_creation=True).create_dir("runs")  # fmt: skip
    yield lambda name: f"s3://testing:testing@runs/{name}?{options}"
    server.stop()
    mp.undo()


@pytest.fixture(scope="session")
def small():
    """The coarse but converged-enough resolution most tests share (a copy: tests may add)."""
    return dict(SMALL)


# --- optional: where the compilation time goes ------------------------------------------------

_COMPILES: dict[str, list[float]] = defaultdict(lambda: [0, 0.0])
_CURRENT = {"test": "collection"}

if os.environ.get("TOUCHDOWN_COMPILE_REPORT") == "1":

    def _listen(event: str, seconds: float, **_) -> None:
        if event == "/jax/core/compile/backend_compile_duration":
            entry = _COMPILES[_CURRENT["test"]]
            entry[0] += 1
            entry[1] += seconds

    jax.monitoring.register_event_duration_secs_listener(_listen)

    @pytest.hookimpl(hookwrapper=True)
    def pytest_runtest_protocol(item, nextitem):
        _CURRENT["test"] = item.nodeid
        yield

    def pytest_terminal_summary(terminalreporter):
        total = sum(seconds for _, seconds in _COMPILES.values())
        count = sum(n for n, _ in _COMPILES.values())
        terminalreporter.write_line(f"XLA compilations: {count}, {total:.1f} s in all; most:")
        ranked = sorted(_COMPILES.items(), key=lambda kv: -kv[1][1])[:25]
        for test, (n, seconds) in ranked:
            terminalreporter.write_line(f"  {seconds:6.1f} s {n:4d}  {test}")
