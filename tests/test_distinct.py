"""Distinct keys in order of first appearance: arrays by their bits, objects as dict keys."""

from __future__ import annotations

import numpy as np
from hypothesis import given
from hypothesis import strategies as st

from hydroservo.distinct import in_order_of_appearance


def _by_loop(keys):
    seen: dict = {}
    return ([seen.setdefault(k, i) for i, k in enumerate(keys) if k not in seen],
            [list(seen).index(k) for k in keys])


@given(st.lists(st.integers(-3, 3), max_size=40))
def test_objects_group_as_a_loop_over_them_groups_them(keys):
    first, index = in_order_of_appearance(keys)
    want_first, want_index = _by_loop(keys)
    assert first.tolist() == want_first and index.tolist() == want_index


@given(st.lists(st.tuples(st.integers(0, 2), st.sampled_from([0.0, -0.0, 1.5, np.nan])),
                max_size=40))
def test_rows_of_an_array_group_by_their_bits(rows):
    keys = np.array([[a, np.float64(b).view(np.int64)] for a, b in rows], dtype=np.int64)
    first, index = in_order_of_appearance(keys.reshape(len(rows), 2))
    want_first, want_index = _by_loop([tuple(r) for r in keys.reshape(len(rows), 2)])
    assert first.tolist() == want_first and index.tolist() == want_index
    assert np.array_equal(first[index], [want_first[k] for k in want_index])


def test_zero_and_minus_zero_are_two_floats():
    first, index = in_order_of_appearance(np.array([0.0, -0.0, 0.0]))
    assert first.tolist() == [0, 1] and index.tolist() == [0, 1, 0]
    assert [len(a) for a in in_order_of_appearance(np.zeros(0))] == [0, 0]
