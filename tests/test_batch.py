"""Batches of scenarios (docs/model.md §14, docs/sweeps.md): the chunked, padded, device-split
kernel gives every row the numbers it gets alone; the run options object and its keywords."""

import logging

import jax
import jax.numpy as jnp
import numpy as np
import pandas as pd
import pytest

import touchdown as td
from touchdown.inputs.design import config_of


def _compilations(caplog, run):
    """The XLA compilations ``run()`` caused (JAX logs each under jax.log_compiles)."""
    caplog.clear()
    with jax.log_compiles(True), caplog.at_level(logging.WARNING, logger="jax"):
        run()
    return [r.getMessage() for r in caplog.records if "Compiling" in r.getMessage()]


def test_batch_equals_rows_one_by_one_and_does_not_recompile(small, caplog, shared_padding,
                                                            monkeypatch):  # fmt: skip
    """The package's own padding (powers of two, not the suite's shared minimum): a batch of
    two rows and each row alone (padded to two, one per device) give the same numbers, and new
    values recompile nothing."""
    monkeypatch.setattr("touchdown.execution.batch.padded_length", shared_padding)
    rows = [{"prespin": p, "sink_rate": s} for p, s in [(0.0, 2.5), (0.9, 4.0)]]
    batch = td.simulate(rows, overrides=small)
    single = [td.simulate([r], overrides=small).iloc[0] for r in rows]
    for i, one in enumerate(single):
        for metric in td.METRICS:
            np.testing.assert_allclose(batch[metric][i], one[metric], rtol=1e-12, atol=1e-12)
    # other values, same shapes and static options: the compiled kernel serves again
    again = [{**r, "mu": 0.6} for r in rows]
    assert _compilations(caplog, lambda: td.simulate(again, overrides=small)) == []
    # the check is not vacuous: a compilation shows
    assert _compilations(caplog, lambda: jax.jit(lambda x: x * 3.0)(jnp.ones(3)))


@pytest.mark.slow
def test_two_devices_give_the_numbers_of_one(small):
    """A chunk split over both virtual CPU devices (conftest) equals the same chunk on one."""
    assert len(jax.local_devices()) == 2
    rows = [{"prespin": p, "speed": v} for p in (0.0, 0.3, 0.7) for v in (60.0, 90.0)]
    one = td.simulate(rows, overrides=small, devices=1)
    both = td.simulate(rows, overrides=small, devices=2)
    pd.testing.assert_frame_equal(one, both, check_exact=False, rtol=1e-12, atol=1e-12)
    with pytest.raises(td.InputError, match=r"devices = 3 is not allowed: .* \[1, 2\]"):
        td.simulate(rows, overrides=small, devices=3)


@pytest.mark.slow
def test_sub_batches_give_the_numbers_of_one_vmap_and_one_vmap_has_no_row_loop(small):
    """Cache-sized sub-batches per device (lax.map) against the whole batch in one vmap."""
    rows = [{"prespin": p, "speed": v} for p in (0.0, 0.3, 0.7) for v in (60.0, 90.0)]
    table = td.build_table(rows, overrides=small)
    params = td.params_batch(table, jnp.float64)
    config = config_of(table)
    whole = td.batched_kernel(config, sub_batch=None)(params)[0]
    pieces = td.batched_kernel(config, sub_batch=2)(params)[0]
    for name in td.METRICS:
        np.testing.assert_allclose(whole[name], pieces[name], rtol=1e-12, atol=1e-12)

    # all at once is one vmap: its loops are one scenario's, with no loop over the rows
    # (lax.map(batch_size=None) would scan them one by one, the accelerators' default)
    def loop_lengths(function, *args):
        def walk(jaxpr):
            for eqn in jaxpr.eqns:
                if eqn.primitive.name == "scan":
                    yield eqn.params["length"]
                for value in eqn.params.values():  # inner jaxprs: loop bodies, branches, jit
                    for inner in value if isinstance(value, (tuple, list)) else (value,):
                        inner = getattr(inner, "jaxpr", inner)
                        if hasattr(inner, "eqns"):
                            yield from walk(inner)

        return sorted(walk(jax.make_jaxpr(function)(*args).jaxpr))

    first = jax.tree.map(lambda x: x[0], params)
    alone = loop_lengths(lambda p: td.simulate_scenario(p, config), first)
    assert loop_lengths(td.batched_kernel(config, devices=1, sub_batch=None), params) == alone
    assert 3 in loop_lengths(td.batched_kernel(config, devices=1, sub_batch=2), params)


@pytest.mark.slow
def test_run_options_are_one_object_or_its_keywords(small):
    """Every entry point takes a RunOptions or its fields as keywords, the same run either way;
    a resolved table is run as it is; a bad option is refused before any work."""
    rows = [{"prespin": 0.0}, {"prespin": 0.5}]
    options = td.RunOptions(overrides=small, precision="float64", chunk_size=8)
    by_object = td.simulate(rows, options=options)
    by_keywords = td.simulate(rows, overrides=small, precision="float64", chunk_size=8)
    pd.testing.assert_frame_equal(by_object, by_keywords)
    table = td.build_table(rows, overrides=small)
    pd.testing.assert_frame_equal(td.simulate(table, precision="float64"), by_object)
    # keywords replace the object's fields
    hotter = td.simulate(rows, options=options, overrides={**small, "mu": 0.8})
    assert hotter["mu"][0] == 0.8 and hotter["skid_time_s"][0] != by_object["skid_time_s"][0]
    for bad, words in [
        ({"chunk_size": 0}, "chunk_size = 0 is not allowed: must be an integer >= 1"),
        ({"precision": "float16"}, "precision = 'float16' is not allowed"),
        ({"devices": 1.5}, "devices = 1.5 is not allowed"),
        ({"full_chunks": "yes"}, "full_chunks = 'yes' is not allowed: must be True or False"),
    ]:
        with pytest.raises(td.InputError, match=words):
            td.RunOptions(**bad)
    with pytest.raises(TypeError, match="unexpected keyword argument 'chunksize'"):
        td.simulate(rows, chunksize=4)
