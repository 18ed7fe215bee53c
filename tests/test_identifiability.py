"""Variants that keep single-reference results and change multi-reference ones."""

import numpy as np
import pytest

from hopslite import HOPS, cosine_similarity
from hopslite.experiments import identifiability as idf

SEASONS = ["fall", "spring", "summer", "winter"]  # the railway world's conditions (Nordland)


def toy_world(seed=0, places=40, dim=24):
    rng = np.random.default_rng(seed)
    place = rng.standard_normal((places, dim))
    return {
        c: (place + 1.2 * rng.standard_normal((places, dim)) + 0.5 * k).astype(np.float32)
        for k, c in enumerate(SEASONS)
    }


def test_standardized_pooling_ranks_like_its_scores_and_differs_from_pooling():
    sets = np.stack(list(toy_world().values()))
    q = sets[0] + 0.1
    sims = np.stack([cosine_similarity(q, r) for r in sets[1:]])
    scores = idf.StandardizedPooling.scores_from_similarities(sims)
    manual = ((sims - sims.mean(2, keepdims=True)) / sims.std(2, keepdims=True)).max(0)
    np.testing.assert_allclose(scores, manual, rtol=1e-5, atol=1e-6)
    ranked = idf.StandardizedPooling(sets[1:]).rank(q, k=1)[:, 0]  # Pooling's blocked path
    assert (ranked == scores.argmax(1)).mean() > 0.97  # float32 blocks vs float64 here: near ties
    shifted = sims + np.array([0.3, 0, 0])[:, None, None]  # set 0 runs higher for every query
    assert idf.source_shares(shifted)[0] == 1.0
    assert idf.source_shares(shifted, standardize=True)[0] < 1.0
    np.testing.assert_allclose(
        idf.StandardizedPooling.scores_from_similarities(shifted), scores, atol=1e-5
    )


def test_standardize_scores_keeps_every_row_order_and_handles_constant_rows():
    rng = np.random.default_rng(1)
    s = rng.random((3, 5, 9))
    z = idf.standardize_scores(s)
    assert (np.argsort(z, axis=2) == np.argsort(s, axis=2)).all()
    np.testing.assert_allclose(z.mean(2), 0, atol=1e-12)
    assert (idf.standardize_scores(np.ones((1, 2, 4))) == 0).all()
    with pytest.raises(ValueError, match=r"\(K, Q, M\) array; got shape \(2, 2\)"):
        idf.standardize_scores(np.ones((2, 2)))


def test_geometry_matches_explicit_perturbed_and_scaled_references():
    d = toy_world()
    geo = idf.ReferenceGeometry(d, seed=3)
    refs = ["spring", "summer"]
    for common in (False, True):
        sims, norms, sig = geo.references(
            "fall", refs, size=0.5, common=common, scales=[2.0, 0.5], draw=1
        )
        vectors = [d[c] + 0.5 * geo.noise(c, common, 1) for c in refs]
        for k, v in enumerate(vectors):
            np.testing.assert_allclose(sims[k], cosine_similarity(d["fall"], v), atol=1e-5)
        hops = HOPS.scores_from_similarities(sims, norms, sig)
        assert (
            hops.argmax(1) == HOPS([2.0 * vectors[0], 0.5 * vectors[1]]).rank(d["fall"])[:, 0]
        ).all()
    a, b = geo.noise("spring", True, 0), geo.noise("summer", True, 0)
    np.testing.assert_allclose(
        a / np.linalg.norm(a, axis=1, keepdims=True),
        b / np.linalg.norm(b, axis=1, keepdims=True),
        atol=1e-5,
    )  # one direction
    assert not np.allclose(
        geo.noise("spring", False, 0), geo.noise("spring", False, 1)
    )  # draws differ
    ratio = np.linalg.norm(geo.noise("spring", False), axis=1) / geo.norms["spring"]
    assert 0.8 < ratio.mean() < 1.2  # |g_i| ~ |r_i|


def test_score_and_norm_variants_leave_single_references_alone():
    d = toy_world()
    results = idf.study({"railway": (d, 0, SEASONS, SEASONS)}, size=0.3)
    single = [c for c in results if c.startswith("single ")]
    base = results[results.variant == "book's world"].set_index("query")
    for variant in ("norm scales", "affine scores", "standardised scores"):
        for _, rows in results[results.variant == variant].groupby("draw"):
            rows = rows.set_index("query")
            np.testing.assert_array_equal(rows[single].to_numpy(), base[single].to_numpy())
            assert (rows["single-reference RMSE"] == base["single-reference RMSE"].iloc[0]).all()
    scaled = results[results.variant == "norm scales"].set_index(["draw", "query"])
    assert (
        scaled["pooling"]
        .groupby("draw")
        .apply(lambda g: (g.droplevel(0) == base["pooling"]).all())
    ).all()
    standard = results[results.variant == "standardised scores"].set_index("query")
    assert (standard["pooling"] == base["standardised pooling"]).all()
    perturbed = results[results.variant == "common perturbation"]
    assert not np.array_equal(perturbed[single].to_numpy()[:4], base[single].to_numpy())
    table = idf.verdicts(results)
    assert table.loc[("railway", "book's world"), ("cases", "max")] == 4
    assert set(table.index.get_level_values("variant")) == set(idf.VARIANTS)


def test_rmse_rule_and_size_choice_use_single_references_only():
    assert idf.allowed_rmse({0: 6.0, 1: 5.0, 2: 6.5}) == (4.5, 7.5)
    with pytest.raises(ValueError, match="needs the book seed 0"):
        idf.allowed_rmse({1: 5.0, 2: 6.0})
    d = toy_world()
    base = idf.world_rmse(d, 0, "railway")
    size, tried = idf.choose_perturbation_size(
        {"railway": (d, 0)}, {"railway": (base - 1e-9, base + 1e-9)}, sizes=(0.5, 1.0)
    )
    assert size == 0.0 and set(tried) == {
        ("railway", 0.5, "independent"),
        ("railway", 0.5, "common"),
    }
    size, _ = idf.choose_perturbation_size(
        {"railway": (d, 0)}, {"railway": (0, 100)}, sizes=(0.5, 1.0)
    )
    assert size == 1.0
    with pytest.raises(ValueError, match="world must be one of"):
        idf.world_rmse(d, 0, "moon")


def test_identifiability_study_is_cached(tmp_path, monkeypatch):
    monkeypatch.setenv("HOPSLITE_CACHE", str(tmp_path))
    seeded = {s: {"railway": (toy_world(s), 0)} for s in (0, 1)}
    first = idf.identifiability_study(seeded, sizes=(0.1, 0.2))
    assert list((tmp_path / "identifiability").glob("*.json"))
    again = idf.identifiability_study(seeded, sizes=(0.1, 0.2))
    assert again.size == first.size and again.results.equals(first.results)
    assert list(first.rmse_by_seed.columns) == [0, 1]
    with pytest.raises(ValueError, match="seeded must map seeds to worlds"):
        idf.identifiability_study({0: {"moon": (toy_world(), 0)}})


def test_decisions_count_wins_and_flips():
    import pandas as pd

    rows = []
    for variant, draw, hops in [
        ("book's world", 0, [5, 5]),
        ("affine scores", 0, [1, 1]),
        ("affine scores", 1, [5, 1]),
    ]:
        rows += [
            {
                "world": "railway",
                "variant": variant,
                "draw": draw,
                "query": q,
                "hops": h,
                "pooling": 3,
                "dmat mean": 0,
                "best single": 0,
            }
            for q, h in zip("ab", hops)
        ]
    found = idf.decisions(pd.DataFrame(rows))
    assert found["cases"] == 2
    assert found["pooling"] == {"book": 2, "low": 0, "high": 2, "flips": ["railway"]}
    assert found["dmat mean"] == {"book": 2, "low": 2, "high": 2, "flips": []}
