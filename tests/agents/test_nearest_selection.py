"""Stage 4's kept selections of the remembered reaches nearest a candidate
(``social_values._extend_nearest``): extended as reaches join, and for many candidates at
once in one pass over the distances of the reaches that may be near any of them
(``_extend_nearest_many``) — the same selections, ties broken by the order the reaches
joined."""

from __future__ import annotations

import numpy as np
import pytest

from socialpoint.agents.social_values import (
    _extend_nearest,
    _extend_nearest_many,
    _nearest_entry,
)


def _by_sorting(d: np.ndarray, cap: int) -> list[int]:
    """The ``cap`` nearest within 1 by a full stable sort (ties: the earlier reach)."""
    order = np.argsort(d, kind="stable")
    return [int(i) for i in order if d[i] <= 1.0][:cap]


@pytest.mark.parametrize("seed", range(6))
def test_many_columns_at_once_select_what_each_column_alone_selects(seed):
    rng = np.random.default_rng(seed)
    n, cols, cap = 300, 12, 9
    # distances on a coarse grid (many ties), some beyond 1 and some infinite
    d = np.round(rng.uniform(0.0, 1.6, size=(n, cols)), 1)
    d[rng.random((n, cols)) < 0.1] = np.inf
    one = [_nearest_entry() for _ in range(cols)]
    many = [_nearest_entry() for _ in range(cols)]
    # each entry has measured a different number of reaches already (some none)
    for j in range(cols):
        done = int(rng.integers(0, n // 2)) if j % 3 else 0
        for x in (one[j], many[j]):
            _extend_nearest(x, d[:done, j], done, cap)
    start = min(x[0] for x in many)
    for j, x in enumerate(one):
        _extend_nearest(x, d[x[0]:, j], n, cap)
    # only the reaches some entry may take (within 1 in some column), as the caller passes
    rows = np.flatnonzero((d[start:] <= 1.0).any(axis=1)) + start
    _extend_nearest_many(many, rows, d[rows], n, cap)
    assert many == one
    for j in range(cols):
        assert many[j][1] == _by_sorting(d[:, j], cap)
        assert many[j][0] == n


def test_reaches_none_of_which_may_be_near_leave_the_selections_and_count_as_measured():
    entries = [[3, [1, 2], [(0.2, 1), (0.5, 2)]], _nearest_entry()]
    _extend_nearest_many(entries, np.zeros(0, dtype=np.int64), np.zeros((0, 2)), 10, 4)
    assert entries == [[10, [1, 2], [(0.2, 1), (0.5, 2)]], [10, [], []]]
    # a reach the caller passed that is beyond 1 for both is not taken either
    _extend_nearest_many(entries, np.array([10]), np.array([[1.5, np.inf]]), 11, 4)
    assert entries == [[11, [1, 2], [(0.2, 1), (0.5, 2)]], [11, [], []]]
