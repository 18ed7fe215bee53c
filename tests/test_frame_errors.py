import numpy as np
import pandas as pd
import pytest

from hopslite import SingleReference, match_errors, recall_at_n
from hopslite.experiments.frame_errors import (
    ERROR_CLASSES,
    classify_errors,
    error_histogram,
    error_summary,
    error_transitions,
)


def test_classify_by_hand():
    assert classify_errors([0, 1, -2, 2, 3, -30], near=2).tolist() == [
        "exact",
        "near",
        "near",
        "near",
        "far",
        "far",
    ]
    assert classify_errors(np.array([0.0, 5.0]), near=5).tolist() == ["exact", "near"]


def test_transitions_by_hand():
    before = [0, 1, -1, 3, 9, -9, 0, 2]
    after = [0, 0, 0, 1, 0, 8, 4, 2]
    # near=3: before exact, near, near, near, far, far, exact, near
    #         after  exact, exact, exact, near, exact, far, far, near
    t = error_transitions(before, after, near=3, percent=False)
    expected = pd.DataFrame(
        [[1, 0, 1], [2, 2, 0], [1, 0, 1]],
        index=pd.Index(ERROR_CLASSES, name="before"),
        columns=pd.Index(ERROR_CLASSES, name="after"),
    )
    pd.testing.assert_frame_equal(t, expected)
    p = error_transitions(before, after, near=3)
    assert p.loc["near", "exact"] == 25.0 and np.isclose(p.to_numpy().sum(), 100.0)
    # the row sums are the class shares before, the column sums after
    assert p.sum(axis=1).tolist() == [25.0, 50.0, 25.0]
    assert p.sum(axis=0).tolist() == [50.0, 25.0, 25.0]


def test_summary_by_hand_and_recall_column():
    s = error_summary({"a": [0, 1, -4, 10], "b": [0, 0, 0, -1]}, near=4, tolerance=1)
    assert list(s.index) == ["a", "b"]
    assert s.loc["a"].tolist() == [25.0, 50.0, 25.0, 50.0, 2.5]
    assert s.loc["b", "exact (%)"] == 75.0 and s.loc["b", "within tolerance (%)"] == 100.0
    np.testing.assert_allclose(s[["exact (%)", "near (%)", "far (%)"]].sum(axis=1), 100.0)


def test_within_tolerance_is_recall_at_1(rng):
    m = 80
    refs = rng.standard_normal((m, 16))
    queries = refs + 1.2 * rng.standard_normal((m, 16))
    ranked = SingleReference(refs).rank(queries, k=1)
    e = match_errors(ranked, np.arange(m))
    s = error_summary({"single": e}, near=5, tolerance=2)
    assert s.loc["single", "within tolerance (%)"] == pytest.approx(
        100 * recall_at_n(ranked, np.arange(m), 1, tolerance=2)[1]
    )


def test_histogram():
    offsets, density, outside = error_histogram([0, 0, 1, -2, 7, -7], limit=2)
    assert offsets.tolist() == [-2, -1, 0, 1, 2]
    np.testing.assert_allclose(density, [1 / 6, 0, 2 / 6, 1 / 6, 0])
    assert outside == pytest.approx(2 / 6)
    assert density.sum() + outside == pytest.approx(1.0)


@pytest.mark.parametrize(
    "call, error, message",
    [
        (lambda: classify_errors([0, 1], near=0), ValueError, "near must be >= 1"),
        (lambda: classify_errors([[0, 1]], near=1), ValueError, "errors must be 1-D"),
        (lambda: classify_errors([0.5], near=1), TypeError, "errors must hold integers"),
        (lambda: classify_errors([], near=1), ValueError, "errors is empty"),
        (lambda: error_transitions([0, 1], [0], near=1), ValueError, "before has 2 errors"),
        (lambda: error_summary([0, 1], near=1), TypeError, "mapping"),
        (lambda: error_summary({"a": [0]}, near=1, tolerance=-1), ValueError, "tolerance"),
        (lambda: error_summary({"a": ["x"]}, near=1), TypeError, "errors['a']"),
        (lambda: error_histogram([0], limit=0), ValueError, "limit must be >= 1"),
    ],
)
def test_bad_inputs_name_the_problem(call, error, message):
    with pytest.raises(error, match=message.replace("[", r"\[").replace("]", r"\]")):
        call()
