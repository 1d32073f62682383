"""Stage 4's kept selections of the remembered reaches nearest a candidate
(``social_values._extend_nearest``): extended as reaches join, and for many candidates at
once in one pass over their distances (``_extend_nearest_columns``) — the same selections,
ties broken by the order the reaches joined."""

from __future__ import annotations

import numpy as np
import pytest

from socialpoint.agents.social_values import (
    _extend_nearest,
    _extend_nearest_columns,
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
    _extend_nearest_columns(many, d[start:], start, n, cap)
    assert many == one
    for j in range(cols):
        assert many[j][1] == _by_sorting(d[:, j], cap)
        assert many[j][0] == n
