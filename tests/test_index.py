"""hopslite.index: reference maps in a faiss index rank like the maps themselves."""

import numpy as np
import pytest

import hopslite as hl

faiss = pytest.importorskip("faiss")

from hopslite.index import INDEX_KINDS, IndexedMap, default_nlist, factory_string, map_vectors  # noqa: E402


def _model(n_places=2000, n_sets=3, dim=32, noise=0.8, seed=0):
    rng = np.random.default_rng(seed)
    places = rng.standard_normal((n_places, dim)).astype(np.float32)
    sets = places + noise * rng.standard_normal((n_sets, n_places, dim)).astype(np.float32)
    queries = places + noise * rng.standard_normal((n_places, dim)).astype(np.float32)
    return sets, queries


def _no_near_ties(reference_vectors, queries, k, rows_per_place=1, gap=1e-4):
    """Queries whose k+1 best place cosines are at least ``gap`` apart (exact search is
    then unambiguous whatever the arithmetic)."""
    sims = hl.cosine_similarity(queries, reference_vectors)
    if rows_per_place > 1:
        sims = sims.reshape(len(queries), -1, rows_per_place).max(axis=2)
    best = -np.sort(-sims, axis=1)[:, : k + 1]
    return np.all(np.diff(-best, axis=1) > gap, axis=1)


@pytest.mark.parametrize("method", ["single", "hops", "pooling"])
@pytest.mark.parametrize("k", [1, 5])
def test_exact_flat_search_ranks_like_the_map(method, k):
    sets, queries = _model()
    reference_map = hl.build_map(method, sets)
    vectors, per = map_vectors(reference_map)
    clear = _no_near_ties(vectors, queries, k, per)
    assert clear.mean() > 0.9  # the comparison covers most queries
    got = IndexedMap(reference_map, "flat").rank(queries, k=k)
    want = reference_map.rank(queries, k=k)
    assert got.shape == want.shape == (len(queries), k) and got.dtype == np.int64
    np.testing.assert_array_equal(got[clear], want[clear])
    # everywhere: the first result is one of the places tied (within float error) with the best
    sims = hl.cosine_similarity(queries, vectors)
    if per > 1:
        sims = sims.reshape(len(queries), -1, per).max(axis=2)
    chosen = sims[np.arange(len(queries)), got[:, 0]]
    assert np.all(chosen >= sims.max(axis=1) - 1e-5)


def test_exact_flat_search_equals_top_k_on_a_single_set():
    sets, queries = _model(n_places=500, dim=16)
    clear = _no_near_ties(sets[1], queries, 3)
    got = IndexedMap(hl.SingleReference(sets[1]), "flat").rank(queries, k=3)
    np.testing.assert_array_equal(got[clear], hl.top_k(queries, sets[1], 3)[0][clear])


def test_ties_go_to_the_lower_place_index_as_in_top_k():
    rng = np.random.default_rng(1)
    base = rng.standard_normal((5, 8)).astype(np.float32)
    refs = np.repeat(base, 4, axis=0)  # places 4j .. 4j+3 identical: exact ties
    queries = rng.standard_normal((30, 8)).astype(np.float32)  # 30 > faiss's BLAS threshold
    for q in (queries[:3], queries):
        got = IndexedMap(hl.SingleReference(refs), "flat").rank(q, k=6)
        np.testing.assert_array_equal(got, hl.top_k(q, refs, 6)[0])
        assert np.all(np.diff(got[:, :4], axis=1) == 1)  # the tied group in increasing order


def test_pooling_returns_distinct_places_mapped_from_rows():
    sets, queries = _model(n_places=300, n_sets=4)
    ranked = IndexedMap(hl.Pooling(sets), "flat").rank(queries, k=10)
    assert ranked.min() >= 0 and ranked.max() < 300
    assert all(len(set(row)) == 10 for row in ranked)


@pytest.mark.parametrize(
    "kind,params", [("ivf-flat", {}), ("ivf-pq", {"code_bytes": 8}), ("sq8", {}), ("hnsw", {})]
)
def test_approximate_indexes_keep_a_plausible_recall_on_an_easy_set(kind, params):
    sets, queries = _model(n_places=3000, noise=0.5)
    truth = np.arange(3000)
    hops = hl.HOPS(sets)
    exact = hl.recall_at_n(hops.rank(queries), truth, n=1)[1]
    assert exact > 0.99  # easy
    indexed = IndexedMap(hops, kind, **params)
    recall = hl.recall_at_n(indexed.rank(queries), truth, n=1)[1]
    assert recall > (0.6 if kind == "ivf-pq" else 0.9), (kind, recall)
    assert recall <= exact + 1e-9 or kind != "flat"


def test_memory_per_place_follows_the_code_size():
    sets, _ = _model(n_places=3000, dim=64)
    hops = hl.HOPS(sets)
    flat = IndexedMap(hops, "flat")
    sq8 = IndexedMap(hops, "sq8")
    pq8 = IndexedMap(hops, "ivf-pq", code_bytes=8)
    assert flat.bytes_per_place == pytest.approx(64 * 4, rel=0.01)
    assert sq8.bytes_per_place == pytest.approx(64, rel=0.05)
    assert 8 < pq8.bytes_per_place < flat.bytes_per_place / 4  # codes + ids + centroids
    assert (flat.code_bytes, sq8.code_bytes, pq8.code_bytes) == (256, 64, 8)
    assert IndexedMap(hops, "hnsw", hnsw_m=8).code_bytes == 256
    pooled = IndexedMap(hl.Pooling(sets), "flat")
    assert pooled.n_stored_vectors == 3 * 3000
    assert pooled.bytes_per_place == pytest.approx(3 * flat.bytes_per_place, rel=0.01)


def test_same_seed_same_index():
    sets, queries = _model(n_places=1000)
    a = IndexedMap(hl.HOPS(sets), "ivf-pq", code_bytes=4, seed=3).rank(queries, 5)
    b = IndexedMap(hl.HOPS(sets), "ivf-pq", code_bytes=4, seed=3).rank(queries, 5)
    np.testing.assert_array_equal(a, b)


def test_a_factory_string_builds_any_index():
    sets, queries = _model(n_places=500)
    indexed = IndexedMap(hl.HOPS(sets), factory="IVF8,SQ8", nprobe=8)
    assert indexed.factory == "IVF8,SQ8" and indexed.kind is None
    assert hl.recall_at_n(indexed.rank(queries), np.arange(500), n=1)[1] > 0.9


def test_named_kinds_and_their_factory_strings():
    assert set(INDEX_KINDS) == {"flat", "ivf-flat", "ivf-pq", "sq8", "hnsw"}
    assert factory_string("ivf-flat", 64, 10_000, nlist=50) == "IVF50,Flat"
    assert factory_string("sq8", 64, 10) == "SQ8"
    assert default_nlist(39 * 5) == 5 and default_nlist(1) == 1


def test_bad_input_errors_name_the_problem():
    sets, queries = _model(n_places=200, dim=16)
    hops = hl.HOPS(sets)
    indexed = IndexedMap(hops, "flat")
    with pytest.raises(ValueError, match="dimensions"):
        indexed.rank(queries[:, :8])
    bad = queries.copy()
    bad[3, 2] = np.nan
    with pytest.raises(ValueError, match="queries"):
        indexed.rank(bad)
    for k in (0, 201):
        with pytest.raises(ValueError, match="k"):
            indexed.rank(queries, k=k)
    with pytest.raises(ValueError, match="unknown index kind 'ivf'"):
        IndexedMap(hops, "ivf")
    with pytest.raises(ValueError, match="nlist=500 cells cannot be trained on 200 vectors"):
        IndexedMap(hops, "ivf-flat", nlist=500)
    with pytest.raises(ValueError, match="at least 256"):
        IndexedMap(hops, "ivf-pq", code_bytes=4, nlist=4)
    with pytest.raises(ValueError, match="code_bytes=5 must divide the dimension 16"):
        IndexedMap(hops, "ivf-pq", code_bytes=5)
    with pytest.raises(ValueError, match="factory string 'Nonsense12'"):
        IndexedMap(hops, factory="Nonsense12")
    with pytest.raises(TypeError, match="DistanceMatrixAggregation cannot be searched"):
        IndexedMap(hl.DistanceMatrixAggregation(sets), "flat")
    with pytest.raises(ValueError, match=r"could not train 'IVF500,Flat' on 200 vectors"):
        IndexedMap(hops, factory="IVF500,Flat")  # faiss's own check, reworded


def test_too_few_results_raise_instead_of_a_wrong_ranking():
    sets, queries = _model(n_places=2000)
    indexed = IndexedMap(
        hl.HOPS(sets), "ivf-flat", nlist=50, nprobe=1
    )  # about 40 vectors per cell
    with pytest.raises(RuntimeError, match="raise nprobe"):
        indexed.rank(queries, k=200)


def test_missing_faiss_names_the_extra(monkeypatch):
    import builtins

    real_import = builtins.__import__

    def block(name, *args, **kwargs):
        if name.split(".")[0] == "faiss":
            raise ModuleNotFoundError("No module named 'faiss'", name="faiss")
        return real_import(name, *args, **kwargs)

    monkeypatch.setattr(builtins, "__import__", block)
    monkeypatch.delitem(__import__("sys").modules, "faiss")
    sets, _ = _model(n_places=50)
    with pytest.raises(ModuleNotFoundError, match=r'pip install "hopslite\[index\]"'):
        IndexedMap(hl.HOPS(sets), "flat")


def test_pooled_references_are_place_major_and_read_only():
    sets, _ = _model(n_places=20, n_sets=3, dim=4)
    pooling = hl.Pooling(sets)
    pooled = pooling.pooled_references
    assert pooling.n_sets == 3 and pooled.shape == (60, 4)
    np.testing.assert_array_equal(pooled[7 * 3 + 2], sets[2, 7])  # row i * K + k: place i, set k
    with pytest.raises(ValueError):
        pooled[0, 0] = 1.0


# -- hopslite.experiments.index_recall -------------------------------------------------
from hopslite.experiments import index_recall  # noqa: E402


def _record(method, index, recall, nbytes):
    return {"method": method, "index": index, "recall": recall, "bytes_per_place": nbytes}


def test_margins_and_equal_memory_crossover_from_records():
    records = [
        _record("hops", "exact", 0.9, 512),
        _record("pooling", "exact", 0.8, 2048),
        _record("hops", "PQ 8", 0.7, 16),
        _record("pooling", "PQ 8", 0.65, 64),
        _record("hops", "PQ 2", 0.3, 10),
        _record("pooling", "PQ 2", 0.4, 16),
    ]
    margins = index_recall.margins_under_compression(records)
    assert margins == pytest.approx({"exact": 0.1, "PQ 8": 0.05, "PQ 2": -0.1})
    result = index_recall.equal_memory_crossover(records)
    by_index = {p["index"]: p for p in result["points"]}
    assert (
        by_index["PQ 2"]["best_worse_index"] is None and by_index["PQ 2"]["beats"]
    )  # nothing fits 10 B
    assert (
        by_index["PQ 8"]["best_worse_index"] == "PQ 2" and by_index["PQ 8"]["beats"]
    )  # 0.7 > 0.4 at 16 B
    assert by_index["exact"]["best_worse_index"] == "PQ 8" and by_index["exact"]["beats"]
    assert result["smallest_beating_bytes"] == 10
    records[0]["recall"] = 0.6  # HOPS exact below pooling's PQ 8 at 64 <= 512 bytes
    assert not {p["index"]: p for p in index_recall.equal_memory_crossover(records)["points"]}[
        "exact"
    ]["beats"]


def test_compare_indexes_measures_every_pair_and_caches_the_result():
    settings = [
        ("exact", "flat", {}),
        ("SQ8", "sq8", {}),
        ("IVF-PQ 8 B", "ivf-pq", {"code_bytes": 8}),
    ]
    sets, queries = _model(n_places=600, n_sets=3, dim=32, noise=0.6)
    first = index_recall.cached_comparison(sets, queries[:100], np.arange(100), settings=settings)
    assert {(r["method"], r["index"]) for r in first} == {
        (m, s[0]) for m in index_recall.METHODS for s in settings
    }
    exact = {r["method"]: r for r in first if r["index"] == "exact"}
    for method, r in exact.items():
        want = hl.recall_at_n(hl.build_map(method, sets).rank(queries[:100]), np.arange(100), n=1)[
            1
        ]
        assert r["recall"] == pytest.approx(want, abs=0.011)  # a near-tie may flip one query
    assert exact["single"]["memory_ratio"] == 1.0 and exact["pooling"][
        "memory_ratio"
    ] == pytest.approx(3, rel=0.01)
    again = index_recall.cached_comparison(sets, queries[:100], np.arange(100), settings=settings)
    assert again == first  # read back, times included
    with pytest.raises(ValueError, match="start with exact search"):
        index_recall.compare_indexes(sets, queries, np.arange(600), settings=settings[1:])
    with pytest.raises(ValueError, match="true_places"):
        index_recall.compare_indexes(sets, queries, np.arange(5), settings=settings)


def test_training_on_a_small_map_prints_nothing(capfd):
    sets, queries = _model(n_places=400, dim=32)
    IndexedMap(hl.HOPS(sets), "ivf-pq", code_bytes=8).rank(queries)
    out, err = capfd.readouterr()
    assert err == "" and out == ""
