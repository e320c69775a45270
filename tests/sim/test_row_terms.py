"""The rows the stepping loop reads by their non-zero terms: the program's layout, and sums
over its terms bitwise the dense rows' (``kernel.row_terms``, ``kernel.guard_program``)."""

import numpy as np

from hydroservo.sim.kernel import guard_program, row_terms


def _rows(seed=3, shape=(3, 4, 11)):
    rng = np.random.default_rng(seed)
    rows = rng.normal(size=shape) * (rng.random(shape) < 0.3)
    rows[1, 2] = 0.0  # a row with no terms (a mode with fewer guards than the most)
    rows[2, :, 0] = -0.0  # signed zeros are not terms
    return rows


def _walk(code, coef, start, n):
    """Decode ``n`` rows from ``start`` as the layout says: a count, then its columns."""
    p, out = int(start), []
    for _ in range(n):
        count = int(code[p])
        cols = code[p + 1:p + 1 + count].astype(int)
        out.append((cols, coef[p + 1:p + 1 + count]))
        p += 1 + count
    return out, p


def test_each_row_is_its_non_zero_terms_in_column_order_one_after_another():
    rows = _rows()
    code, coef = row_terms(rows)
    assert code.dtype == np.uint64 and coef.dtype == np.float64
    ends = []
    for a in range(rows.shape[0]):
        walked, end = _walk(code, coef, code[a], rows.shape[1])
        ends.append(end)
        for b, (cols, values) in enumerate(walked):
            assert np.array_equal(cols, np.flatnonzero(rows[a, b]))
            assert np.array_equal(values, rows[a, b, cols])
    # the groups follow one another and fill the program
    assert [int(c) for c in code[1:rows.shape[0]]] == ends[:-1] and ends[-1] == len(code)
    assert int(code[0]) == rows.shape[0]  # the header: one start a group


def test_a_sum_over_the_terms_is_bitwise_the_dense_rows_sum():
    rows = _rows()
    code, coef = row_terms(rows)
    rng = np.random.default_rng(5)
    for z in (rng.normal(size=11) * 10.0 ** rng.integers(-8, 8, 11), np.zeros(11),
              -np.zeros(11)):
        for a in range(rows.shape[0]):
            for b, (cols, values) in enumerate(_walk(code, coef, code[a], rows.shape[1])[0]):
                dense = 0.0
                for c in range(11):
                    dense += rows[a, b, c] * z[c]
                sparse = 0.0
                for c, v in zip(cols, values, strict=True):
                    sparse += v * z[c]
                assert np.float64(sparse).tobytes() == np.float64(dense).tobytes()


def test_the_guards_program_is_each_guards_value_row_then_its_slope_row():
    G, GM = _rows(7), _rows(8)
    code, coef = guard_program(G, GM)
    for m in range(G.shape[0]):
        walked, _ = _walk(code, coef, code[m], 2 * G.shape[1])
        for k in range(G.shape[1]):
            for (cols, values), rows in zip(walked[2 * k:2 * k + 2], (G, GM), strict=True):
                assert np.array_equal(cols, np.flatnonzero(rows[m, k]))
                assert np.array_equal(values, rows[m, k, cols])
