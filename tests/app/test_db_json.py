"""JSON columns go through orjson: same text semantics as the stdlib, and NaN refused on every backend."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from app.db import json_dumps


def test_floats_round_trip_exactly_and_keys_become_strings() -> None:
    values = np.random.default_rng(7).normal(0.0, 1e8, 1000).tolist() + [5e-324, 1.7976931348623157e308, -0.0]
    value = {"state": {"residue": values, 3: None}, "flags": [True, False]}
    text = json_dumps(value)
    assert json.loads(text) == json.loads(json.dumps(value))
    assert json.loads(text)["state"]["residue"] == values  # bit-exact floats (shortest round-trip repr)


@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf])
def test_non_finite_numbers_are_refused_not_written_as_null(bad: float) -> None:
    with pytest.raises(ValueError, match="NaN or infinity"):
        json_dumps({"a": [1.0, {"b": [bad]}]})
    assert json_dumps({"a": [1.0, None]}) == '{"a":[1.0,null]}'
