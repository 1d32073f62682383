"""The training record stored by column reads like the list of dicts it replaces."""

from __future__ import annotations

import sys

import numpy as np
import pytest

from socialpoint.develop.timeline import Timeline


def _rows(n: int) -> list[dict]:
    return [{"step": i, "stage": 1 + i // 4, "schemas": 300 + 7 * i, "touched": i % 3 == 0,
             "choice": ("motor", "target", "stay")[i % 3], "value": i / 8} for i in range(n)]


def test_rows_come_back_as_they_went_in():
    rows = _rows(10)
    t = Timeline(rows)
    assert len(t) == 10
    assert list(t) == rows and t == rows and t == Timeline(rows)
    assert t[0] == rows[0] and t[-1] == rows[-1] and t[2:7:2] == rows[2:7:2]
    assert type(t[3]["touched"]) is bool and type(t[3]["schemas"]) is int
    t[1]["schemas"] = -1                          # a row read is a copy
    assert t[1] == rows[1]
    assert t != rows[:9] and t != _rows(10)[:9] + [dict(rows[9], choice="stay")]
    with pytest.raises(IndexError, match="out of range"):
        t[10]


def test_numpy_scalars_are_stored_as_python_values():
    t = Timeline([{"n": np.int64(3), "b": np.bool_(True), "x": np.float64(0.5)}])
    assert t[0] == {"n": 3, "b": True, "x": 0.5} and type(t[0]["n"]) is int


def test_a_row_that_does_not_fit_is_refused_whole():
    t = Timeline(_rows(2))
    with pytest.raises(ValueError, match="keys"):
        t.append({"step": 2})
    with pytest.raises(TypeError, match="'schemas' must be a int"):
        t.append(dict(_rows(3)[2], schemas=1.5))
    with pytest.raises(TypeError, match="'choice' must be a str"):
        t.append(dict(_rows(3)[2], choice=None))
    with pytest.raises(TypeError, match="bool, int, float or str"):
        Timeline([{"a": [1]}])
    assert len(t) == 2 and list(t) == _rows(2)    # nothing half-appended
    t.append({k: v for k, v in reversed(list(_rows(3)[2].items()))})   # any key order
    assert t[2] == _rows(3)[2]
    # a refused first row leaves an empty timeline that takes the next good one
    fresh = Timeline()
    with pytest.raises(TypeError, match="'b' must be a bool"):
        fresh.append({"a": 1, "b": None})
    fresh.append({"a": 2, "c": "x"})
    assert list(fresh) == [{"a": 2, "c": "x"}]


def test_it_is_far_smaller_than_a_list_of_dicts():
    rows = _rows(2000)
    as_dicts = sys.getsizeof(rows) + sum(sys.getsizeof(r) for r in rows)
    t = Timeline(rows)
    as_columns = sum(sys.getsizeof(c) for c in t._columns)
    assert as_columns * 5 < as_dicts


def test_the_teaching_figure_says_n_a_for_a_measure_its_control_does_not_take(monkeypatch):
    """A stage-4 run's control (others never lifted) measures giving only: its bars for
    pointing are labelled n/a, not drawn as a measured 0."""
    import matplotlib.axes

    from socialpoint.develop.report import teaching_png

    said = []
    text = matplotlib.axes.Axes.text
    monkeypatch.setattr(matplotlib.axes.Axes, "text",
                        lambda self, x, y, s, *a, **k: said.append(s) or text(self, x, y, s, *a, **k))
    report = {"seed": 1, "pointing_rate_far": 0.9, "pointing_rate_play": 0.3,
              "far_reach_value": 0.7, "far_reach_value_control": 0.2,
              "control": {"removes": "others never lifted"}}
    assert teaching_png(report)[:4] == b"\x89PNG"
    assert said == ["0.90", "0.30", "0.70", "n/a", "n/a", "0.20"]


def test_touched_is_what_the_robots_sensors_felt_not_its_reward(monkeypatch):
    """From stage 4 a reward may be a give without a touch: the timeline's ``touched``
    (and the populations' touch_rate_play) reads the touch sensors, not the reward."""
    import socialpoint.develop.training as training
    from socialpoint.develop import DevelopConfig

    monkeypatch.setattr(training, "success_of", lambda *a, **k: (lambda *x, **y: 1.0))
    result = training.train(DevelopConfig(seed=2, steps=40))
    touched = [row["touched"] for row in result.timeline]
    assert len(touched) == 40 and not all(touched)      # rewarded at every step all the same
