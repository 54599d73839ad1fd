"""The parameter registry (touchdown.core.params): names, ranges, plausible envelopes, pytrees, and
the
docs' table of them."""

from pathlib import Path

import jax
import numpy as np

import touchdown as td
from touchdown.core.params import INPUT_NAMES, STATIC_NAMES, TRACED_NAMES

ROOT = Path(__file__).parents[1]


def test_every_parameter_has_a_unit_a_range_and_a_plausible_range_inside_it():
    assert set(TRACED_NAMES) | set(STATIC_NAMES) == set(td.REGISTRY)
    for name, (_, _, spec) in td.REGISTRY.items():
        assert spec.name == name and spec.doc
        assert spec.check(spec.default) is None, name  # the default is allowed
        if spec.plausible is not None:
            low, high = spec.plausible
            assert spec.check(low) is None and spec.check(high) is None, name
            assert low <= spec.default <= high, name
    speed = td.REGISTRY["speed"][2]
    assert speed.range_text() == "(0, 150] m/s" and speed.plausible_text() == "[30, 110] m/s"
    assert "is out of range: must be in (0, 150] m/s" in speed.check(0.0)


def test_params_round_trip_through_dotted_names():
    table = td.build_table([{"prespin": 0.3}, {"tyre.inertia": 50.0}])
    params = td.params_batch(table, np.float64)
    flat = td.params_to_flat(params)
    assert set(flat) == set(TRACED_NAMES)
    back = td.params_from_flat(flat)
    assert jax.tree.structure(back) == jax.tree.structure(params)
    for a, b in zip(jax.tree.leaves(back), jax.tree.leaves(params), strict=True):
        np.testing.assert_array_equal(a, b)
    assert float(params.landing.prespin[0]) == 0.3 and float(params.tyre.inertia[1]) == 50.0


def test_docs_list_every_parameter_and_input():
    text = (ROOT / "docs" / "model.md").read_text()
    missing = [name for name in (*td.REGISTRY, *INPUT_NAMES) if f"`{name}`" not in text]
    assert not missing
