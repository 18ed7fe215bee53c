"""Tests of hopslite.experiments.diagnostics: margins, their correlation, duplicates, effective dimension."""

import numpy as np
import pytest

from hopslite.experiments import diagnostics as D


def test_margins_sign_is_recall_at_1_with_tolerance():
    rng = np.random.default_rng(0)
    s = rng.standard_normal((30, 40)).astype(np.float32)
    for tol in (0, 2):
        m = D.margins(s, tol)
        hits = np.abs(np.argmax(s, axis=1) - np.arange(30)) <= tol
        assert np.array_equal(m > 0, hits)
    with pytest.raises(ValueError, match="leaves no wrong place"):
        D.margins(s[:3, :3], 5)
    with pytest.raises(ValueError, match="queries for"):
        D.margins(s.T, 0)


def test_margin_correlation_and_its_errors():
    x = np.random.default_rng(1).standard_normal((2, 500))
    assert D.margin_correlation(np.stack([x[0], x[0] * 2 + 1])) == pytest.approx(1.0)
    assert abs(D.margin_correlation(x)) < 0.15
    with pytest.raises(ValueError, match="shape"):
        D.margin_correlation(x[:1])
    with pytest.raises(ValueError, match="constant row"):
        D.margin_correlation(np.stack([x[0], np.ones(500)]))


def test_duplicate_level_and_participation_ratio():
    rng = np.random.default_rng(2)
    a, b = rng.standard_normal((2, 50, 20)).astype(np.float32)
    assert D.duplicate_level([a, a, b]) == pytest.approx(1.0)
    assert D.duplicate_level([a, b]) < 0.3
    with pytest.raises(ValueError, match=">= 2 sets"):
        D.duplicate_level([a])
    with pytest.raises(ValueError, match="reference_sets\\[1\\] has shape"):
        D.duplicate_level([a, b[:10]])
    iso = rng.standard_normal((4000, 10))
    assert D.participation_ratio(iso) == pytest.approx(10, rel=0.05)
    assert D.participation_ratio(np.outer(rng.standard_normal(30), np.ones(5))) == pytest.approx(
        1.0
    )
    with pytest.raises(ValueError, match="identical rows"):
        D.participation_ratio(np.ones((5, 3)))
