"""Distinct keys in the order they first appear, and each key's index among them: the one
grouping that a sweep's set-up does per setting, per parameter combination and per
distinct set-up value."""

from __future__ import annotations

from collections.abc import Hashable, Sequence

import numpy as np

__all__ = ["in_order_of_appearance"]


def in_order_of_appearance(keys: np.ndarray | Sequence[Hashable]
                           ) -> tuple[np.ndarray, np.ndarray]:
    """Group equal keys, the groups in the order their first key appears.

    Parameters
    ----------
    keys : np.ndarray or sequence of hashable
        An array of a fixed-width dtype (not ``object``): its entries (1-D) or its rows
        (2-D) are the keys, equal when their bits are (``0.0`` and ``-0.0`` are two keys,
        a NaN equals a NaN of the same bits). A sequence: Python objects, equal when
        ``==`` says so (as dict keys).

    Returns
    -------
    first : np.ndarray of int
        Per distinct key, the position of its first appearance (increasing).
    index : np.ndarray of int
        Per key, the index of its group in ``first``.

    Examples
    --------
    >>> first, index = in_order_of_appearance(["b", "a", "b", "c"])
    >>> first.tolist(), index.tolist()
    ([0, 1, 3], [0, 1, 0, 2])
    """
    if isinstance(keys, np.ndarray):
        if len(keys) == 0:
            return np.zeros(0, dtype=np.int64), np.zeros(0, dtype=np.int64)
        _, first, inverse = np.unique(_one_key(np.ascontiguousarray(keys).reshape(
            len(keys), -1)), return_index=True, return_inverse=True)
        order = np.argsort(first, kind="stable")
        rank = np.empty_like(order)
        rank[order] = np.arange(len(order))
        return first[order].astype(np.int64), rank[inverse.ravel()].astype(np.int64)
    seen: dict = {}
    first_of: list[int] = []
    index = np.empty(len(keys), dtype=np.int64)
    for i, key in enumerate(keys):
        k = seen.get(key)
        if k is None:
            k = seen[key] = len(first_of)
            first_of.append(i)
        index[i] = k
    return np.array(first_of, dtype=np.int64), index


def _one_key(rows: np.ndarray) -> np.ndarray:
    """Rows as one 1-D key each, equal where the rows' bits are: 8-byte columns by their
    bits as int64 and several combined by their codes (a sort of int64 is about five
    times quicker than one of the rows as bytes), else the rows' bytes."""
    if rows.dtype.itemsize != 8:
        return rows.view(np.dtype((np.void, rows.dtype.itemsize * rows.shape[1]))).ravel()
    columns = rows.view(np.int64).T
    if len(columns) == 1:
        return columns[0]
    key, size = np.zeros(len(rows), dtype=np.int64), 1
    for column in columns:
        values, codes = np.unique(column, return_inverse=True)
        size *= len(values)
        if size >= 2**62:  # the codes would not fit: the rows' bytes
            return _one_key(rows.view(np.uint8))
        key = key * len(values) + codes.ravel()
    return key
